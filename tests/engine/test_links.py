"""Active links by the six definitions of §2.2.4.2 and their goal annotation (figure 4-4)."""

import random
from collections import Counter

from hypothesis import given, settings
from hypothesis import strategies as st

from app.engine.links import (
    LINK_KINDS,
    Link,
    PropositionIndex,
    acyclic_goal_counts,
    annotate_goals,
    build_link_table,
    build_links,
    explicit_links,
    goals_by_behaviour,
)
from app.engine.model import Behaviour, Goal, WorldState, normalise
from app.engine.vocabulary import GoalStatus, LinkType

PRE = LinkType.PREDECESSOR
SUC = LinkType.SUCCESSOR
CON = LinkType.CONFLICTOR
ENV = LinkType.ENVIRONMENT
GOAL = LinkType.GOAL
PROT = LinkType.PROTECTED_GOAL


def triples(links: tuple[Link, ...]) -> set[tuple[LinkType, str, str, str | None]]:
    return {(link.type, link.source, link.target, link.proposition) for link in links}


def of_type(links: tuple[Link, ...], link_type: LinkType) -> set[tuple[str, str, str | None]]:
    return {(k.source, k.target, k.proposition) for k in links if k.type is link_type}


# --- the six definitions, one network each -------------------------------------------


def test_build_links_when_precondition_false_and_other_adds_it_then_predecessor_link() -> None:
    # X false, X ∈ pre(A), X ∈ add(B): predecessor A → B (B can help A)
    a = Behaviour("A", preconditions=("X",))
    b = Behaviour("B", add=("X",))
    assert of_type(build_links([a, b], [], WorldState()), PRE) == {("A", "B", "X")}
    assert of_type(build_links([a, b], [], WorldState(["X"])), PRE) == set()


def test_build_links_when_executable_adds_false_precondition_of_other_then_successor_link() -> None:
    # X false, X ∈ add(A), X ∈ pre(B), A executable: successor A → B
    a = Behaviour("A", preconditions=("P",), add=("X",))
    b = Behaviour("B", preconditions=("X",))
    assert of_type(build_links([a, b], [], WorldState(["P"])), SUC) == {("A", "B", "X")}
    assert of_type(build_links([a, b], [], WorldState()), SUC) == set()  # A not executable
    assert of_type(build_links([a, b], [], WorldState(["P", "X"])), SUC) == set()  # X true


def test_build_links_when_true_precondition_deleted_by_other_then_conflictor_link() -> None:
    # X true, X ∈ pre(A), X ∈ del(B): conflictor A → B (B would undo A's condition)
    a = Behaviour("A", preconditions=("X",))
    b = Behaviour("B", delete=("X",))
    assert of_type(build_links([a, b], [], WorldState(["X"])), CON) == {("A", "B", "X")}
    assert of_type(build_links([a, b], [], WorldState()), CON) == set()


def test_build_links_when_precondition_true_then_environment_link_from_proposition() -> None:
    # X true, X ∈ pre(A): environment X → A
    a = Behaviour("A", preconditions=("X", "Y"))
    assert of_type(build_links([a], [], WorldState(["X"])), ENV) == {("X", "A", "X")}


def test_build_links_when_motivated_goal_false_and_added_then_goal_link() -> None:
    # goal Y with motivation > 0, Y false, Y ∈ add(A): goal Y → A
    a = Behaviour("A", add=("Y",))
    assert of_type(build_links([a], [Goal("Y")], WorldState()), GOAL) == {("Y", "A", "Y")}
    assert build_links([a], [Goal("Y", motivation=0.0)], WorldState()) == ()
    assert build_links([a], [Goal("Y", status=GoalStatus.NEW)], WorldState()) == ()


def test_build_links_when_motivated_goal_true_and_deleted_then_protected_goal_link() -> None:
    # goal Y with motivation > 0, Y true, Y ∈ del(A): protected goal Y → A
    a = Behaviour("A", delete=("Y",))
    b = Behaviour("B", add=("Y",))
    links = build_links([a, b], [Goal("Y")], WorldState(["Y"]))
    assert of_type(links, PROT) == {("Y", "A", "Y")}
    assert of_type(links, GOAL) == set()  # achieved: B no longer gets goal input


def test_build_links_when_goal_condition_differs_from_name_then_links_named_by_goal() -> None:
    a = Behaviour("Bake", add=("Cake Baked",))
    links = build_links([a], [Goal("Make cake", condition="cake  baked")], WorldState())
    assert triples(links) == {(GOAL, "Make cake", "Bake", "cake  baked")}


def test_build_links_when_behaviour_needs_and_supplies_or_deletes_itself_then_no_self_link() -> (
    None
):
    # A needs X and adds X (X false): no predecessor A → A; A needs Y (true) and deletes it
    # (it consumes Y): no conflictor A → A. B still gets both links from A.
    a = Behaviour("A", preconditions=("X", "Y"), add=("X",), delete=("Y",))
    b = Behaviour("B", add=("X",), delete=("Y",))
    links = build_links([a, b], [], WorldState(["Y"]))
    assert all(link.source != link.target for link in links)
    assert of_type(links, PRE) == {("A", "B", "X")}
    assert of_type(links, CON) == {("A", "B", "Y")}


def test_build_links_when_spellings_differ_then_propositions_match_after_normalising() -> None:
    # "Oven  on" in A's preconditions, "oven ON" in B's add list: one proposition. Each
    # link shows the spelling of the list that made it (A's for predecessor, B's for
    # successor: B has no preconditions, so it is executable).
    a = Behaviour("A", preconditions=("Oven  on",))
    b = Behaviour("B", add=("oven ON",))
    assert triples(build_links([a, b], [], WorldState())) == {
        (PRE, "A", "B", "Oven on"),
        (SUC, "B", "A", "oven ON"),
    }
    # and a true "OVEN ON" in the state makes it an environment link instead
    assert triples(build_links([a, b], [], WorldState(["OVEN ON"]))) == {
        (ENV, "Oven on", "A", "Oven on")
    }


def test_build_links_when_two_propositions_join_a_pair_then_one_link_per_proposition() -> None:
    a = Behaviour("A", preconditions=("X", "Y"))
    b = Behaviour("B", add=("X", "Y"))
    assert of_type(build_links([a, b], [], WorldState()), PRE) == {("A", "B", "X"), ("A", "B", "Y")}


# --- goal annotation (figure 4-4) ------------------------------------------------------

# G → B1 (B1 adds g), B1 needs p (B2 adds it), B2 needs q (B3 adds it), B3 needs r (B2
# adds it): B2 and B3 form a loop of predecessor links. G2 → B3 (B3 adds g2). B4 needs s
# (true) that B2 deletes: conflictor B4 → B2. B5 is executable and adds p: successor B5 → B1.
LOOP = [
    Behaviour("B1", preconditions=("p",), add=("g",)),
    Behaviour("B2", preconditions=("q",), add=("p", "r"), delete=("s",)),
    Behaviour("B3", preconditions=("r",), add=("q", "g2")),
    Behaviour("B4", preconditions=("s",)),
    Behaviour("B5", add=("p",)),
]
LOOP_GOALS = [Goal("G", condition="g"), Goal("G2", condition="g2")]
LOOP_STATE = WorldState(["s"])


def test_goals_by_behaviour_when_loop_then_every_goal_reaches_every_helper() -> None:
    # B1 serves G; B2 helps B1 (G) and B3 (G2); B3 helps B2, so it inherits G too.
    served = goals_by_behaviour(build_links(LOOP, LOOP_GOALS, LOOP_STATE))
    assert served == {
        "B1": frozenset({"G"}),
        "B2": frozenset({"G", "G2"}),
        "B3": frozenset({"G", "G2"}),
        "B5": frozenset({"G"}),  # B5 helps B1 (predecessor B1 → B5 via p)
    }


def test_build_links_when_loop_then_links_carry_goals_of_figure_4_4() -> None:
    links = {
        (k.type, k.source, k.target): k.goals for k in build_links(LOOP, LOOP_GOALS, LOOP_STATE)
    }
    g, both = frozenset({"G"}), frozenset({"G", "G2"})
    assert links[(GOAL, "G", "B1")] == g
    assert links[(GOAL, "G2", "B3")] == frozenset({"G2"})
    assert links[(PRE, "B1", "B2")] == g  # predecessor: its source's goals
    assert links[(PRE, "B2", "B3")] == both
    assert links[(PRE, "B3", "B2")] == both
    assert links[(CON, "B4", "B2")] == frozenset()  # conflictor: its source's goals (none)
    assert links[(ENV, "s", "B4")] == frozenset()  # environment: its target's goals
    assert links[(SUC, "B5", "B1")] == g  # successor: its target's goals


def test_acyclic_goal_counts_when_loop_then_goals_not_carried_around_it() -> None:
    # B1 → B2 leaves B1's component: G reaches B2. B2 ⇄ B3 is one component: neither
    # passes its goals to the other, so B3 keeps only G2 and B2 only G.
    counts = acyclic_goal_counts(build_links(LOOP, LOOP_GOALS, LOOP_STATE))
    assert counts == {"B1": 1, "B2": 1, "B3": 1, "B5": 1}


def test_explicit_links_when_given_then_annotated_like_built_links() -> None:
    links = explicit_links([(GOAL, "G", "A"), (PRE, "A", "B"), (PRE, "B", "C"), (CON, "C", "A")])
    assert [(k.type, k.source, k.target, k.proposition, k.goals) for k in links] == [
        (GOAL, "G", "A", None, frozenset({"G"})),
        (PRE, "A", "B", None, frozenset({"G"})),
        (PRE, "B", "C", None, frozenset({"G"})),
        (CON, "C", "A", None, frozenset({"G"})),
    ]


def test_build_links_when_state_changes_then_links_of_earlier_decision_unchanged() -> None:
    # The index shares link objects between states; annotation must never alter them.
    index = PropositionIndex.of(LOOP)
    first = build_links(LOOP, LOOP_GOALS, LOOP_STATE, index)
    before = [(k.type, k.source, k.target, k.goals) for k in first]
    build_links(LOOP, [Goal("G3", condition="q")], WorldState(["s", "p"]), index)
    build_links(LOOP, [], LOOP_STATE, index)
    assert [(k.type, k.source, k.target, k.goals) for k in first] == before


def test_proposition_index_shared_when_same_behaviour_objects_then_one_index() -> None:
    # a robot makes a new network every tick from its stored behaviours (§3.4)
    first = PropositionIndex.shared(LOOP)
    assert PropositionIndex.shared(tuple(LOOP)) is first
    copies = [Behaviour(b.name, b.preconditions, b.add, b.delete) for b in LOOP]
    assert PropositionIndex.shared(copies) is not first  # equal, but other objects
    assert PropositionIndex.shared(LOOP[:2]) is not first


# --- properties on random networks -----------------------------------------------------

SPELLINGS = ["a", "A", "b", "B ", "c", "d", "e e", "E  e"]
proposition = st.sampled_from(SPELLINGS)
props = st.lists(proposition, max_size=3)


@st.composite
def networks(draw: st.DrawFn) -> tuple[list[Behaviour], list[Goal], WorldState]:
    count = draw(st.integers(min_value=1, max_value=6))
    behaviours = [
        Behaviour(f"B{i}", tuple(draw(props)), tuple(draw(props)), tuple(draw(props)))
        for i in range(count)
    ]
    goals = [
        Goal(f"G{i}", condition=draw(proposition), motivation=draw(st.sampled_from([0.0, 1.0])))
        for i in range(draw(st.integers(min_value=0, max_value=3)))
    ]
    return behaviours, goals, WorldState(draw(st.lists(proposition, max_size=5)))


def by_definition(
    behaviours: list[Behaviour], goals: list[Goal], state: WorldState
) -> Counter[tuple[LinkType, str, str, str]]:
    """The six definitions of §2.2.4.2 read literally, over every pair (quadratic)."""
    true = state.keys
    out: Counter[tuple[LinkType, str, str, str]] = Counter()
    for a in behaviours:
        for x in a.pre_keys:
            if x in true:
                out[(ENV, x, a.name, x)] += 1
        for b in behaviours:
            if a is b:
                continue
            for x in a.pre_keys:
                if x not in true and x in b.add_keys:
                    out[(PRE, a.name, b.name, x)] += 1
                if x in true and x in b.delete_keys:
                    out[(CON, a.name, b.name, x)] += 1
            if a.pre_keys <= true:
                for x in a.add_keys:
                    if x not in true and x in b.pre_keys:
                        out[(SUC, a.name, b.name, x)] += 1
    for g in goals:
        if g.motivation > 0:
            for a in behaviours:
                if g.key not in true and g.key in a.add_keys:
                    out[(GOAL, g.name, a.name, g.key)] += 1
                if g.key in true and g.key in a.delete_keys:
                    out[(PROT, g.name, a.name, g.key)] += 1
    return out


def normalised(links: tuple[Link, ...]) -> Counter[tuple[LinkType, str, str, str]]:
    return Counter(
        (
            k.type,
            normalise(k.source) if k.type is ENV else k.source,
            k.target,
            normalise(k.proposition or ""),
        )
        for k in links
    )


@settings(max_examples=300)
@given(networks())
def test_build_links_when_random_network_then_exactly_the_links_of_the_definitions(
    network: tuple[list[Behaviour], list[Goal], WorldState],
) -> None:
    behaviours, goals, state = network
    assert normalised(build_links(behaviours, goals, state)) == by_definition(
        behaviours, goals, state
    )


@given(networks(), st.randoms(use_true_random=False))
def test_build_links_when_behaviours_reordered_then_same_links_up_to_order(
    network: tuple[list[Behaviour], list[Goal], WorldState], rng: random.Random
) -> None:
    behaviours, goals, state = network
    shuffled = behaviours[:]
    rng.shuffle(shuffled)
    first, second = build_links(behaviours, goals, state), build_links(shuffled, goals, state)
    assert Counter((k, k.goals) for k in first) == Counter((k, k.goals) for k in second)


@given(networks())
def test_build_links_when_random_network_then_goals_equal_annotate_goals(
    network: tuple[list[Behaviour], list[Goal], WorldState],
) -> None:
    links = build_links(*network)
    bare = tuple(Link(k.type, k.source, k.target, k.proposition) for k in links)
    assert [k.goals for k in annotate_goals(bare)] == [k.goals for k in links]


@given(networks(), st.lists(proposition, max_size=5))
def test_build_links_when_index_reused_for_another_state_then_same_as_fresh(
    network: tuple[list[Behaviour], list[Goal], WorldState], other: list[str]
) -> None:
    behaviours, goals, state = network
    index = PropositionIndex.of(behaviours)
    for s in (state, WorldState(other), state):
        reused, fresh = build_links(behaviours, goals, s, index), build_links(behaviours, goals, s)
        assert [(k, k.goals) for k in reused] == [(k, k.goals) for k in fresh]


def key(link: Link) -> tuple[LinkType, str, str]:
    source = normalise(link.source) if link.type is ENV else link.source
    return link.type, source, normalise(link.proposition or "")


@given(networks())
def test_build_link_table_when_random_network_then_rows_describe_the_links(
    network: tuple[list[Behaviour], list[Goal], WorldState],
) -> None:
    behaviours, goals, state = network
    links, table = build_link_table(behaviours, goals, state)
    names = [b.name for b in behaviours]
    # N counts the links of one type from one source for one proposition; environment
    # links from one proposition spelt differently by two behaviours are one source.
    fan = Counter(key(k) for k in links)
    t = table.inputs
    rows = [
        (LINK_KINDS[kind], link.source, names[target], n, link)
        for link, kind, target, n in zip(t.links, t.kind, t.target, t.fan, strict=True)
    ]
    t = table.spread
    rows += [
        (LINK_KINDS[kind], names[source], names[target], n, link)
        for link, kind, source, target, n in zip(
            t.links, t.kind, t.source, t.target, t.fan, strict=True
        )
    ]
    t = table.conflict
    rows += [
        (CON, names[source], names[target], n, link)
        for link, kind, source, target, n in zip(
            t.links, t.kind, t.source, t.target, t.fan, strict=True
        )
        if LINK_KINDS[kind] is CON
    ]
    assert Counter(row[4] for row in rows) == Counter(links)
    for link_type, source, target, n, link in rows:
        assert (link.type, link.source, link.target) == (link_type, source, target)
        assert n == fan[key(link)]  # N
    assert table.executable == {b.name for b in behaviours if b.is_executable(state)}
