"""The engine's options as frozen, typed dataclasses, converted once from a mapping.

`BehaviourNetwork(options=...)` receives a plain mapping (a scenario's ``options``);
`SelectionOptions.of` and `MaesOptions.of` read it once, validate every value they know
and raise `ValueError` with the option's name on a bad one. The three Maes-family
strategies (maes, tyrrell, goal_division) take a `MaesOptions`; the energy-transfer
strategies still read their own keys (`spreading.transfer`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from enum import StrEnum
from typing import Any

from app.engine.vocabulary import Division, GoalCount, LinkType, ResetPolicy


class Backend(StrEnum):
    """How the Maes-family strategies compute an iteration (option ``backend``)."""

    NUMPY = "numpy"
    """Index arrays and coefficients made once per behaviour set, array arithmetic per
    decision (`app.engine.coefficients`); the default for networks built from lists."""
    PYTHON = "python"
    """The readable reference: link objects and per-link loops (`spreading.maes`)."""


class Negative(StrEnum):
    """What becomes of an activation that ends an iteration below zero (``negative_activation``)."""

    KEEP = "keep"
    """Kept as it is (the engine's reading; protected-goal input can drive it negative)."""
    CLAMP = "clamp"
    """Set to zero before normalising (Maes' reading: an activation level is never negative)."""


class ConflictLimit(StrEnum):
    """Where Maes' limit min(amount, a(y)) applies (option ``conflict_limit``)."""

    PAIR = "pair"
    """Once per (x, y) pair, to the amount summed over x's conflictor links to y."""
    LINK = "link"
    """Per conflictor link, each amount limited by a(y) on its own, then summed."""


class ConflictorFan(StrEnum):
    """What N counts for a conflictor link x → y for proposition p (option ``conflictor_n``)."""

    OTHERS = "others"
    """The links made: the behaviours other than x deleting p (no self-links)."""
    ALL = "all"
    """Every behaviour deleting p, x included when it deletes p itself (Maes' #U(p))."""


@dataclass(frozen=True)
class DivisionRule:
    """Which divisions by N and M apply to which link family (table 2-1, Tyrrell 1994).

    N is the number of links of a type leaving the source for one proposition, M the
    receiver's number of inputs of that type (see `spreading.maes`).
    """

    by_n: bool = True
    """Divide by N (Maes); Tyrrell and the thesis do not (table 2-1: no deficit)."""
    environment: Division = Division.ON
    """Successor and environment links (weights φ/γ and φ)."""
    goal: Division = Division.ON
    """Goal and protected-goal links (weights γ and δ)."""
    predecessor: Division = Division.ON
    """Predecessor and conflictor links (weights γ/γ = 1 and δ/γ)."""
    goal_count: GoalCount | None = None
    """If set, the predecessor family divides by MAX(M, G) instead of M, eq. (4)/(5)."""

    def family(self, link_type: LinkType) -> Division:
        """The division by M that applies to `link_type`."""
        if link_type in (LinkType.SUCCESSOR, LinkType.ENVIRONMENT):
            return self.environment
        if link_type in (LinkType.GOAL, LinkType.PROTECTED_GOAL):
            return self.goal
        return self.predecessor


MAES_RULE = DivisionRule()
"""Maes (1989): every input divided by N and by M."""

TYRRELL_RULE = DivisionRule(
    by_n=False, environment=Division.ON, goal=Division.OFF, predecessor=Division.AVERAGE
)
"""Tyrrell (1994), the variants table 2-1 finds without deficit: no division by N,
division by M for successor and environment links, none for goal and protected-goal
links, and the average of both for predecessor and conflictor links, eq. (2) and (3)."""

GOAL_DIVISION_RULE = replace(TYRRELL_RULE, goal_count=GoalCount.ACYCLIC)
"""The thesis (§4.1): Tyrrell's rule with MAX(M, G) for M, eq. (4) and (5)."""


@dataclass(frozen=True)
class MaesOptions:
    """Options of the Maes-family strategies (maes, tyrrell, goal_division).

    Defaults are the engine's readings, under which the thesis' tables are exact
    (tests/engine/test_thesis_tables.py); README "Strategies and options" says why.
    """

    rule: DivisionRule = MAES_RULE
    normalise: bool = True
    """Scale to mean π after each iteration (§2.2.4.2.3 step 3)."""
    maes_conflicts: bool = True
    """``conflict_rule``: "maes" (True) or "plain" (False), see `spreading.maes`."""
    environment_weights: tuple[tuple[str, float], ...] = ()
    """behaviour → factor on its environment input (§6.5.2, §7.3 item 2), sorted."""
    backend: Backend = Backend.NUMPY
    negative: Negative = Negative.KEEP
    conflict_limit: ConflictLimit = ConflictLimit.PAIR
    conflictor_fan: ConflictorFan = ConflictorFan.OTHERS

    @property
    def weights(self) -> dict[str, float]:
        return dict(self.environment_weights)

    @classmethod
    def of(cls, options: Mapping[str, Any], default_rule: DivisionRule) -> MaesOptions:
        """The options of `options` that these strategies read, validated."""
        return cls(
            rule=division_rule(options, default_rule),
            normalise=flag(options, "normalise", True),
            maes_conflicts=_choice(options, "conflict_rule", ("maes", "plain"), "maes") == "maes",
            environment_weights=tuple(sorted(environment_weights(options).items())),
            backend=Backend(_choice(options, "backend", tuple(Backend), Backend.NUMPY)),
            negative=Negative(
                _choice(options, "negative_activation", tuple(Negative), Negative.KEEP)
            ),
            conflict_limit=ConflictLimit(
                _choice(options, "conflict_limit", tuple(ConflictLimit), ConflictLimit.PAIR)
            ),
            conflictor_fan=ConflictorFan(
                _choice(options, "conflictor_n", tuple(ConflictorFan), ConflictorFan.OTHERS)
            ),
        )


@dataclass(frozen=True)
class SelectionOptions:
    """Options read by `BehaviourNetwork` itself around the spreading."""

    reset: ResetPolicy = ResetPolicy.ZERO
    """Reset policy after a selection (§2.2.4.5)."""
    commitment: float = 0.0
    """κ of the commitment bonus (`selection`), 0 = off."""
    executable: frozenset[str] | None = None
    """For explicitly given links only: which behaviours count as executable."""

    @classmethod
    def of(cls, options: Mapping[str, Any]) -> SelectionOptions:
        raw_reset = options.get("reset", ResetPolicy.ZERO)
        try:
            reset = ResetPolicy(raw_reset)
        except ValueError:
            choices = ", ".join(repr(p.value) for p in ResetPolicy)
            raise ValueError(f"options.reset must be one of {choices}, got {raw_reset!r}") from None
        raw = options.get("commitment", 0.0) or 0.0
        if isinstance(raw, bool) or not isinstance(raw, int | float) or raw < 0:
            raise ValueError(f"options.commitment must be a number >= 0, got {raw!r}")
        executable = options.get("executable")
        return cls(
            reset=reset,
            commitment=float(raw),
            executable=frozenset(executable) if executable is not None else None,
        )


def division_rule(options: Mapping[str, Any], default: DivisionRule) -> DivisionRule:
    """`default` with the division options (``divide_by_*``, ``goal_count``) applied."""
    rule = default
    if "divide_by_n" in options:
        rule = replace(rule, by_n=flag(options, "divide_by_n", rule.by_n))
    if "divide_by_m_environment" in options:
        mode = _division(options["divide_by_m_environment"], "divide_by_m_environment")
        rule = replace(rule, environment=mode)
    if "divide_by_m_goal" in options:
        rule = replace(rule, goal=_division(options["divide_by_m_goal"], "divide_by_m_goal"))
    if "divide_by_m_predecessor" in options:
        mode = _division(options["divide_by_m_predecessor"], "divide_by_m_predecessor")
        rule = replace(rule, predecessor=mode)
    if "goal_count" in options:
        raw = options["goal_count"]
        if raw is None or raw == "none":
            rule = replace(rule, goal_count=None)
        else:
            try:
                rule = replace(rule, goal_count=GoalCount(str(raw)))
            except ValueError:
                raise ValueError(
                    f"options.goal_count must be 'acyclic', 'full' or 'none', got {raw!r}"
                ) from None
    return rule


def environment_weights(options: Mapping[str, Any]) -> dict[str, float]:
    """Option ``environment_weights``: behaviour → factor on its environment input (≥ 0)."""
    raw = options.get("environment_weights")
    if raw is None:
        return {}
    if not isinstance(raw, Mapping):
        raise ValueError(f"options.environment_weights must map behaviours to numbers, got {raw!r}")
    weights: dict[str, float] = {}
    for name, value in raw.items():
        if isinstance(value, bool) or not isinstance(value, int | float) or not value >= 0:
            raise ValueError(f"options.environment_weights[{name!r}] must be a number >= 0")
        weights[str(name)] = float(value)
    return weights


def flag(options: Mapping[str, Any], key: str, default: bool) -> bool:
    """A true/false option (a bool, or the strings "true"/"false")."""
    raw = options.get(key, default)
    if isinstance(raw, bool):
        return raw
    if isinstance(raw, str) and raw.lower() in ("true", "false"):
        return raw.lower() == "true"
    raise ValueError(f"options.{key} must be true or false, got {raw!r}")


def _choice(options: Mapping[str, Any], key: str, choices: tuple[str, ...], default: str) -> str:
    raw = options.get(key, default)
    if raw not in choices:
        allowed = ", ".join(repr(str(c)) for c in choices)
        raise ValueError(f"options.{key} must be one of {allowed}, got {raw!r}")
    return str(raw)


def _division(raw: object, key: str) -> Division:
    if raw is True:
        return Division.ON
    if raw is False:
        return Division.OFF
    try:
        return Division(str(raw).lower())
    except ValueError:
        raise ValueError(f"options.{key} must be 'on', 'off' or 'average', got {raw!r}") from None
