"""G of eq. (4)/(5) on arrays (`arrays._goal_counts`, scipy's graph routines) against
the link-object reference (`annotation.acyclic_goal_counts`, `annotation.goals_by_behaviour`).

Random directed graphs of predecessor links with loops, self-contained components and
several goals: both count the same goals per behaviour, in both modes.
"""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from app.engine.annotation import acyclic_goal_counts, goals_by_behaviour
from app.engine.arrays import _goal_counts
from app.engine.model import Link
from app.engine.vocabulary import GoalCount, LinkType


@st.composite
def graphs(draw: st.DrawFn) -> tuple[int, list[tuple[int, int]], list[list[int]]]:
    count = draw(st.integers(min_value=1, max_value=25))
    node = st.integers(min_value=0, max_value=count - 1)
    edges = draw(st.lists(st.tuples(node, node).filter(lambda e: e[0] != e[1]), max_size=60))
    seeds = draw(st.lists(st.lists(node, min_size=1, max_size=4, unique=True), max_size=5))
    return count, edges, seeds


def _links(edges: list[tuple[int, int]], seeds: list[list[int]]) -> list[Link]:
    links = [Link(LinkType.PREDECESSOR, f"b{s}", f"b{t}", "p") for s, t in edges]
    for k, receivers in enumerate(seeds):
        links += [Link(LinkType.GOAL, f"g{k}", f"b{r}", f"g{k}") for r in receivers]
    return links


@settings(max_examples=300, deadline=None)
@given(graph=graphs())
def test_goal_counts_when_random_graph_then_as_the_link_reference(
    graph: tuple[int, list[tuple[int, int]], list[list[int]]],
) -> None:
    count, edges, seeds = graph
    source = np.array([s for s, _ in edges], np.int64)
    target = np.array([t for _, t in edges], np.int64)
    seed_arrays = [np.array(r, np.int64) for r in seeds]
    links = _links(edges, seeds)
    acyclic = acyclic_goal_counts(links)
    full = goals_by_behaviour(links)
    expected_acyclic = [acyclic.get(f"b{i}", 0) for i in range(count)]
    expected_full = [len(full.get(f"b{i}", frozenset())) for i in range(count)]
    got_acyclic = _goal_counts(count, source, target, seed_arrays, GoalCount.ACYCLIC)
    got_full = _goal_counts(count, source, target, seed_arrays, GoalCount.FULL)
    assert got_acyclic.tolist() == expected_acyclic
    assert got_full.tolist() == expected_full


def test_goal_counts_when_loop_then_goal_not_carried_around_it() -> None:
    """b0 → b1 → b2 → b1 (b1, b2 a loop), goal at b0: acyclic G is 1 for every node
    reached; in the loop each node keeps only what entered it from outside."""
    source, target = np.array([0, 1, 2]), np.array([1, 2, 1])
    seeds = [np.array([0]), np.array([2])]
    assert _goal_counts(3, source, target, seeds, GoalCount.ACYCLIC).tolist() == [1, 1, 1]
    assert _goal_counts(3, source, target, seeds, GoalCount.FULL).tolist() == [1, 2, 2]
