"""An ontology for propositions (thesis §6.5.1, §7.3 item 1): synonyms and broader terms.

Links between behaviours exist only when propositions match exactly (§6.5.1), so tags
written by different makers ("Have Cup" on one, "Have Mug" on another) do not work
together. A scenario, and any tag, may carry

```json
"ontology": {"synonyms": [["Mug", "Cup"]], "is_a": {"Mug": "Container"}}
```

**Terms and matching.** A term is one to `MAX_TERM_WORDS` words. A term occurs in a
proposition as a run of whole words, compared as propositions are (case folded, white
space collapsed): "Cup" occurs in "Have Cup" and "Cup Full", not in "Cupboard Open" or
"Teacup Found". Scanning a proposition from its first word, the longest term starting
at each word is taken ("Coffee Cup" before "Cup"), so occurrences never overlap.

**Synonyms** (an equivalence): every term of a group is replaced by the group's
*canonical term* (`canonicalise`): with Mug ≡ Cup, "Have Cup" and "Have Mug" are the
same proposition, in preconditions, add and delete lists, goal conditions and the state.
**is_a** (term → broader term, transitive): a state holding a proposition also holds it
with the narrower term replaced by each broader one (`expand`): with Mug ⊑ Container,
"Have Mug" satisfies "Have Container", never the reverse. Add and delete lists are
expanded the same way, so the links follow: `Pick up Mug` (adds "Have Mug") is a
predecessor of `Fill Container` (needs "Have Container").

**Merging.** Groups sharing a term are one class (union); is_a edges are unioned. The
canonical term of a class is the one it first had: the scenario's first, then, for a
class made by a tag, the known term it joins (so a sensed proposition such as "Have
Mug", whose term names a world object, keeps its spelling), else the group's first term.

**Untrusted input (tags).** An ontology is bounded (`MAX_GROUPS` groups of at most
`MAX_GROUP_TERMS` terms, `MAX_IS_A` is_a entries, `MAX_TERMS` terms in a merged
ontology, `MAX_EXPANSION` broader propositions per proposition) and validated: no is_a
cycle (through synonyms too), no term broader than its own synonym. A tag's behaviours can
already make any *internal* proposition true, so what an ontology could add to a hostile
tag's power is changing what the robot *senses* or what other sources' goals and
behaviours mean. The policy (`merge` with `known` and `protected`):

- a tag's synonym group may hold known terms of one class only: a term is *known* when
  it occurs in a proposition the robot knew before reading the tag (its senses, e.g. "Have
  Mug" for an world object named Mug; the scenario; goals, behaviours and propositions of
  other tags) or is in the ontology. So a tag relates its own new words to known ones,
  never two known, different things ("Mug" ≡ "Cup" when both are world objects; "Near" ≡
  "Have"; another tag's "Sugar" ≡ a third's "Salt");
- a tag's is_a entry may not have a *protected* broader term: one the senses decide
  (object names, "Have", "Near", "Found", "Hand Empty", ...) or one in another source's
  goal condition. So no tag makes "Have Cup" true while the robot holds the mug, nor
  completes another maker's goal by declaration.

A refused entry is recorded with its reason; the tag's other entries still count. The
scenario's own ontology is trusted (validated for bounds and cycles only). Accepted
entries stay for the run (behaviours taught by other tags may rely on them).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from functools import partial
from typing import Annotated, Any, Final

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, model_validator

from app.engine.model import AnyOf, Behaviour, Precondition, normalise

MAX_TERM_WORDS: Final = 4
MAX_GROUPS: Final = 16
MAX_GROUP_TERMS: Final = 8
MAX_IS_A: Final = 32
MAX_TERMS: Final = 256
"""Terms a merged ontology may hold; entries beyond it are refused."""
MAX_EXPANSION: Final = 32
"""Broader propositions one proposition may expand to (more are dropped)."""


def _term(value: str) -> str:
    from app.agent.tags import clean_text  # tags imports this module

    text = clean_text(value, max_length=64)
    if len(text.split()) > MAX_TERM_WORDS:
        raise ValueError(f"has more than {MAX_TERM_WORDS} words")
    return text


Term = Annotated[str, Field(min_length=1, max_length=64), AfterValidator(_term)]
"""An ontology term: 1 to 4 words, 64 clean characters at most."""
_GROUP: Any = partial(Field, min_length=2, max_length=MAX_GROUP_TERMS)


class OntologySpec(BaseModel):
    """`ontology` of a scenario or a tag: synonym groups and is_a (term → broader term)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    synonyms: list[Annotated[list[Term], _GROUP()]] = Field(
        default_factory=list,
        max_length=MAX_GROUPS,
        description='groups of interchangeable terms, e.g. [["Mug", "Cup"]]',
    )
    is_a: dict[Term, Term] = Field(
        default_factory=dict,
        max_length=MAX_IS_A,
        description='term → broader term, e.g. {"Mug": "Container"}: "Have Mug" satisfies '
        '"Have Container", not the reverse',
    )

    @model_validator(mode="after")
    def _consistent(self) -> OntologySpec:
        """The document alone must be coherent (a merged ontology checks the rest)."""
        probe = Ontology()
        refused = probe.merge(self, source=None)
        if refused:
            raise ValueError("; ".join(refused))
        return self


def term_key(term: str) -> str:
    return normalise(term)


def word_runs(proposition: str, limit: int = MAX_TERM_WORDS) -> Iterable[str]:
    """Every run of 1 to `limit` whole words of a proposition, as keys."""
    words = normalise(proposition).split(" ")
    for i in range(len(words)):
        for j in range(i + 1, min(len(words), i + limit) + 1):
            yield " ".join(words[i:j])


@dataclass(frozen=True)
class Match:
    """A proposition as taught and what the ontology made of it (shown in the network view)."""

    taught: str
    canonical: str
    kind: str
    """'synonym' (taught ≡ canonical) or 'is_a' (taught ⊑ canonical)."""

    def text(self) -> str:
        sign = "≡" if self.kind == "synonym" else "⊑"
        return f"{self.taught} {sign} {self.canonical}"


@dataclass
class Ontology:
    """The run's merged ontology: synonym classes (union-find) and is_a edges."""

    _parent: dict[str, str] = field(default_factory=dict)
    _display: dict[str, str] = field(default_factory=dict)
    """Term key → its spelling."""
    _edges: list[tuple[str, str]] = field(default_factory=list)
    """is_a edges (narrower key, broader key) as given."""
    _entries: list[dict[str, Any]] = field(default_factory=list)
    """Accepted entries in order, with their source (snapshots rebuild from these)."""
    version: int = 0
    _cache: dict[str, str] = field(default_factory=dict)
    _broader_cache: dict[str, tuple[str, ...]] = field(default_factory=dict)

    # --- queries -----------------------------------------------------------------------

    def __bool__(self) -> bool:
        return bool(self._parent)

    def find(self, key: str) -> str:
        """The class root of a term key (the key itself when it is in no class)."""
        root = key
        while self._parent.get(root, root) != root:
            root = self._parent[root]
        return root

    def canonical_term(self, term: str) -> str:
        key = term_key(term)
        return self._display.get(self.find(key), term) if key in self._parent else term

    def synonyms_of(self, term: str) -> list[str]:
        """Every term in the class of `term` (itself included), by spelling."""
        root = self.find(term_key(term))
        return [self._display[k] for k in self._parent if self.find(k) == root]

    def canonicalise(self, proposition: str) -> str:
        """The proposition with every term occurrence replaced by its class' canonical term."""
        if not self._parent:
            return proposition
        hit = self._cache.get(proposition)
        if hit is not None:
            return hit
        words = proposition.split()
        keys = [w.casefold() for w in words]
        out: list[str] = []
        i = 0
        while i < len(words):
            for n in range(min(MAX_TERM_WORDS, len(words) - i), 0, -1):
                key = " ".join(keys[i : i + n])
                if key in self._parent:
                    out.append(self._display[self.find(key)])
                    i += n
                    break
            else:
                out.append(words[i])
                i += 1
        result = " ".join(out)
        self._cache[proposition] = result
        return result

    def broader(self, proposition: str) -> tuple[str, ...]:
        """Every proposition a state holding `proposition` also holds by is_a (transitively,
        each occurrence replaced independently), canonical, at most `MAX_EXPANSION`."""
        if not self._edges:
            return ()
        start = self.canonicalise(proposition)
        hit = self._broader_cache.get(start)
        if hit is not None:
            return hit
        up = self._up()
        found: dict[str, str] = {}
        frontier = [start]
        while frontier and len(found) < MAX_EXPANSION:
            current = frontier.pop(0)
            words = current.split()
            keys = [w.casefold() for w in words]
            i = 0
            while i < len(words):
                for n in range(min(MAX_TERM_WORDS, len(words) - i), 0, -1):
                    root = self.find(" ".join(keys[i : i + n]))
                    if root in up:
                        for parent in up[root]:
                            wider = " ".join([*words[:i], self._display[parent], *words[i + n :]])
                            key = normalise(wider)
                            if key not in found and key != normalise(start):
                                found[key] = wider
                                frontier.append(wider)
                        i += n
                        break
                    if " ".join(keys[i : i + n]) in self._parent:
                        i += n
                        break
                else:
                    i += 1
        result = tuple(list(found.values())[:MAX_EXPANSION])
        self._broader_cache[start] = result
        return result

    def expand(self, propositions: Iterable[str]) -> list[str]:
        """The propositions canonical, each followed by its broader ones (the state's view)."""
        out: list[str] = []
        for p in propositions:
            out.append(self.canonicalise(p))
            out.extend(self.broader(p))
        return out

    def behaviour(self, b: Behaviour, object_names: Iterable[str] = ()) -> Behaviour:
        """`b` as the network sees it: preconditions canonical; add and delete lists
        canonical and expanded by is_a; an action's target rewritten to the one world
        object of its synonym class when it names no object itself."""
        if not self:
            return b
        action = b.action
        target = action.get("target") if action is not None else None
        if isinstance(target, str):
            resolved = self.resolve_target(target, object_names)
            if resolved != target:
                action = {**dict(action or {}), "target": resolved}
        return Behaviour(
            b.name,
            tuple(self.canonical_entry(p) for p in b.preconditions),
            tuple(self.expand(b.add)),
            tuple(self.expand(b.delete)),
            action,
        )

    def canonical_entry(self, entry: Precondition) -> Precondition:
        """A precondition entry canonical: a proposition, or each alternative of an OR entry
        (alternatives that become one are kept once)."""
        if isinstance(entry, str):
            return self.canonicalise(entry)
        return AnyOf(tuple(dict.fromkeys(self.canonicalise(a) for a in entry.alternatives)))

    def resolve_target(self, target: str, object_names: Iterable[str]) -> str:
        """The object a target names through synonyms (the target itself when it names an
        object, or when its class holds no object or more than one)."""
        names = {term_key(n): n for n in object_names}
        key = term_key(target)
        if key in names or key not in self._parent:
            return target
        root = self.find(key)
        objects = [names[k] for k in self._parent if self.find(k) == root and k in names]
        return objects[0] if len(objects) == 1 else target

    def matches(self, taught: Iterable[str]) -> list[Match]:
        """How the ontology changed each taught proposition (nothing for unchanged ones)."""
        out: list[Match] = []
        seen: set[tuple[str, str]] = set()
        for p in taught:
            canonical = self.canonicalise(p)
            pairs = [(canonical, "synonym")] if normalise(canonical) != normalise(p) else []
            pairs += [(wider, "is_a") for wider in self.broader(p)]
            for target, kind in pairs:
                if (p, target) not in seen:
                    seen.add((p, target))
                    out.append(Match(" ".join(p.split()), target, kind))
        return out

    def _up(self) -> dict[str, list[str]]:
        up: dict[str, list[str]] = {}
        for narrow, broad in self._edges:
            a, b = self.find(narrow), self.find(broad)
            if b not in up.setdefault(a, []):
                up[a].append(b)
        return up

    def _reaches(self, start: str, goal: str, extra: tuple[str, str] | None = None) -> bool:
        up = self._up()
        if extra is not None:
            up.setdefault(self.find(extra[0]), []).append(self.find(extra[1]))
        stack, seen = [self.find(start)], set()
        target = self.find(goal)
        while stack:
            node = stack.pop()
            if node == target:
                return True
            if node not in seen:
                seen.add(node)
                stack.extend(up.get(node, ()))
        return False

    # --- merging -----------------------------------------------------------------------

    def merge(
        self,
        spec: OntologySpec,
        *,
        source: str | None,
        known: Callable[[str], bool] | None = None,
        protected: Callable[[str], bool] | None = None,
    ) -> list[str]:
        """Add a scenario's (`known` None: trusted) or a tag's ontology; the reasons of the
        entries refused (module docstring), the others merged in order. `known(key)`: the
        robot knows the term from another source; `protected(key)`: the term is sensed or
        in another source's goal condition (no is_a may make it broader)."""
        refused: list[str] = []
        for group in spec.synonyms:
            why = self._add_group(group, known)
            if why:
                refused.append(why)
            else:
                head = self.find(term_key(group[0]))
                self._entries.append({"synonyms": list(group), "head": head, "source": source})
        for narrow, broad in spec.is_a.items():
            why = self._add_is_a(narrow, broad, protected)
            if why:
                refused.append(why)
            else:
                self._entries.append({"is_a": [narrow, broad], "source": source})
        return refused

    def _room(self, terms: Iterable[str]) -> bool:
        new = {term_key(t) for t in terms} - self._parent.keys()
        return len(self._parent) + len(new) <= MAX_TERMS

    def _add_group(
        self, group: list[str], known: Callable[[str], bool] | None, head: str | None = None
    ) -> str:
        shown = ", ".join(group)
        keys = [term_key(t) for t in group]
        if len(set(keys)) != len(keys):
            return f"synonyms [{shown}] name a term twice"
        if not self._room(group):
            return f"synonyms [{shown}] refused: the ontology holds {MAX_TERMS} terms already"
        roots = list(dict.fromkeys(self.find(k) for k in keys))
        known_roots = [r for r in roots if _is_known(r, self, known)]
        if known is not None and len(known_roots) > 1:
            names = " and ".join(repr(self._spelling(r, group)) for r in known_roots[:2])
            return (
                f"synonyms [{shown}] would make {names}, which the robot already tells "
                "apart, the same; a tag may only relate its own new terms to known ones"
            )
        if any(self._reaches(a, b) for a in roots for b in roots if a != b):
            return f"synonyms [{shown}] would make a term its own broader term (is_a)"
        existing = [r for r in roots if r in self._parent]
        if head is not None:
            head = self.find(head) if head in self._parent else head
        elif known is not None and known_roots:
            head = known_roots[0]
        elif existing:
            head = existing[0]
        else:
            head = keys[0]
        for key, term in zip(keys, group, strict=True):
            if key not in self._parent:
                self._parent[key] = key
                self._display[key] = " ".join(term.split())
        for key in keys:
            root = self.find(key)
            if root != head:
                self._parent[root] = head
        self._changed()
        return ""

    def _add_is_a(self, narrow: str, broad: str, protected: Callable[[str], bool] | None) -> str:
        a, b = term_key(narrow), term_key(broad)
        if self.find(a) == self.find(b):
            return f"is_a {narrow} → {broad}: a term cannot be broader than itself or a synonym"
        if protected is not None and any(protected(k) for k in self._class_keys(b)):
            return (
                f"is_a {narrow} → {broad} refused: {broad!r} is sensed or names another "
                "source's goal, and a tag may not make such a proposition true by declaring it"
            )
        if self._reaches(b, a):
            return f"is_a {narrow} → {broad} would make a cycle"
        if not self._room((narrow, broad)):
            return f"is_a {narrow} → {broad} refused: the ontology holds {MAX_TERMS} terms already"
        for key, term in ((a, narrow), (b, broad)):
            if key not in self._parent:
                self._parent[key] = key
                self._display[key] = " ".join(term.split())
        self._edges.append((a, b))
        self._changed()
        return ""

    def _class_keys(self, key: str) -> list[str]:
        """Every term key of the class of `key` (itself when it is in none)."""
        if key not in self._parent:
            return [key]
        root = self.find(key)
        return [k for k in self._parent if self.find(k) == root]

    def _spelling(self, key: str, group: list[str]) -> str:
        if key in self._display:
            return self._display[key]
        return next((" ".join(t.split()) for t in group if term_key(t) == key), key)

    def _changed(self) -> None:
        self.version += 1
        self._cache.clear()
        self._broader_cache.clear()

    # --- snapshots -----------------------------------------------------------------------

    def to_data(self) -> list[dict[str, Any]]:
        return [dict(e) for e in self._entries]

    @classmethod
    def from_data(cls, entries: Iterable[Mapping[str, Any]]) -> Ontology:
        """The ontology rebuilt from its accepted entries, in order (trusted: they were
        checked when first merged)."""
        onto = cls()
        for entry in entries:
            if "synonyms" in entry:
                onto._add_group(list(entry["synonyms"]), None, entry.get("head"))
            else:
                narrow, broad = entry["is_a"]
                onto._add_is_a(str(narrow), str(broad), None)
            onto._entries.append(dict(entry))
        return onto


def _is_known(root: str, onto: Ontology, known: Callable[[str], bool] | None) -> bool:
    """Whether a term (by its class root) is known to the robot: in the ontology already,
    or one of the class' terms is `known` (False for trusted input, `known` None)."""
    if known is None:
        return False
    if root in onto._parent:
        return True
    return known(root)


def known_terms(propositions: Iterable[str]) -> frozenset[str]:
    """Every term (word run) occurring in these propositions, as keys."""
    out: set[str] = set()
    for p in propositions:
        out.update(word_runs(p))
    return frozenset(out)
