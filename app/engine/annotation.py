"""Goal annotation of links (§4.1, figure 4-4) and the goal counts G of eq. (4)/(5).

goals(T) ∋ Y for each goal link Y → T; goals(B) ⊇ goals(A) for each active predecessor
link A → B (B helps A, so B serves A's goals). `annotate_goals` applies it to any links,
`annotate_active` to the active links `links.build_link_table` picks from a
`PropositionIndex`, `acyclic_goal_counts` counts G without carrying goals around loops.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import replace
from typing import TYPE_CHECKING, TypeVar

from app.engine.model import Link, new_link
from app.engine.vocabulary import LinkType

if TYPE_CHECKING:
    from app.engine.links import PropositionIndex

Node = TypeVar("Node", str, int)


def annotate_active(
    links: list[Link],
    starts: list[int],
    seeds: Mapping[str, tuple[int, ...]],
    *,
    index: PropositionIndex,
    true: frozenset[str],
    successor_runs: list[tuple[int, tuple[int, ...]]],
) -> None:
    """Replace in `links` every link that carries goals by a copy carrying them (fig. 4-4).

    goals(T) ∋ Y for each goal link Y → T; goals(B) ⊇ goals(A) for each active
    predecessor link A → B, i.e. for each other B adding a false precondition of A
    (an alternative of an OR entry only while no alternative is true).
    The links of behaviour A lie in links[starts[A]:starts[A + 1]]: environment,
    predecessor and conflictor links there carry goals(A); successor links (the runs in
    `successor_runs`) carry goals(target). A depth-first walk per goal that stops at
    behaviours already carrying it, so loops (§4.3) terminate. The index's own link
    objects are never changed; the copies are kept in `index.annotated`.
    """
    helpers = index.helpers
    reached: dict[int, set[str]] = {}
    for goal, seed_targets in seeds.items():
        frontier = list(seed_targets)
        while frontier:
            node = frontier.pop()
            carried = reached.get(node)
            if carried is None:
                carried = reached[node] = set()
            elif goal in carried:
                continue
            carried.add(goal)
            for x, achievers, entry in helpers[node]:
                if x not in true and (entry is None or entry.isdisjoint(true)):
                    frontier.extend(achievers)
    served: dict[int, frozenset[str]] = {}
    shared: dict[frozenset[str], frozenset[str]] = {}
    successor = LinkType.SUCCESSOR
    annotated, spans = index.annotated, index.annotated_spans
    if sum(len(copies) for copies in annotated.values()) > 4 * index.pool_size:
        annotated.clear()
    if sum(len(by_node) for by_node in spans.values()) > 4 * len(index.behaviours):
        spans.clear()
    for node, goal_names in reached.items():
        goal_set = frozenset(goal_names)
        goal_set = served[node] = shared.setdefault(goal_set, goal_set)
        by_node = spans.get(goal_set)
        if by_node is None:
            by_node = spans[goal_set] = {}
        begin, end = starts[node], starts[node + 1]
        pooled = links[begin:end]
        seen = by_node.get(node)
        if seen is not None and seen[0] == pooled:  # the same pooled links as last time
            links[begin:end] = seen[1]
            continue
        copies = [
            link
            if link.type is successor
            else new_link(link.type, link.source, link.target, link.proposition, goal_set)
            for link in pooled
        ]
        by_node[node] = (pooled, copies)
        links[begin:end] = copies
    for begin, targets in successor_runs:
        for k, target in enumerate(targets, begin):
            target_goals = served.get(target)
            if target_goals is not None:
                link = links[k]
                by_id = annotated.get(target_goals)
                if by_id is None:
                    by_id = annotated[target_goals] = {}
                links[k] = by_id.get(id(link)) or _remember_copy(by_id, link, target_goals)


def _remember_copy(copies: dict[int, Link], link: Link, goals: frozenset[str]) -> Link:
    """`link` with `goals`, kept in `copies` under the pooled link's id."""
    copy = copies[id(link)] = new_link(link.type, link.source, link.target, link.proposition, goals)
    return copy


def _served_goals(
    seeds: Mapping[str, Iterable[str]], helpers: Mapping[str, Sequence[str]]
) -> dict[str, frozenset[str]]:
    """goals(T) ∋ Y for every goal link Y → T; goals(B) ⊇ goals(A) for each predecessor A → B.

    `seeds` maps a goal to the targets of its goal links, `helpers` a behaviour to the
    targets of its predecessor links. A breadth-first walk per goal that stops at
    behaviours already carrying the goal, so loops (§4.3) terminate.
    """
    reached: dict[str, set[str]] = defaultdict(set)
    for goal, targets in seeds.items():
        frontier = list(targets)
        while frontier:
            node = frontier.pop()
            carried = reached[node]
            if goal in carried:
                continue
            carried.add(goal)
            frontier.extend(helpers.get(node, ()))
    return {node: frozenset(gs) for node, gs in reached.items()}


def goals_by_behaviour(links: Iterable[Link]) -> dict[str, frozenset[str]]:
    """The goals each behaviour can help achieve: figure 4-4's recursion in closed form.

    goals(T) ∋ Y for every goal link Y → T, and goals(B) ⊇ goals(A) for every
    predecessor link A → B (B helps A, so B serves A's goals). Computed by a
    breadth-first walk per goal that stops at behaviours already carrying the goal,
    so loops (§4.3) terminate.
    """
    successors: dict[str, list[str]] = defaultdict(list)
    seeds: dict[str, list[str]] = defaultdict(list)
    for link in links:
        if link.type is LinkType.PREDECESSOR:
            successors[link.source].append(link.target)
        elif link.type is LinkType.GOAL:
            seeds[link.source].append(link.target)
    return _served_goals(seeds, successors)


def annotate_goals(links: Iterable[Link]) -> tuple[Link, ...]:
    """Each link with the goals it contributes to (figure 4-4).

    goal / protected goal Y → A: {Y}; predecessor and conflictor A → B and
    environment X → A: goals(A); successor A → B: goals(B), since A helps B.
    The thesis' pseudocode walks predecessor and conflictor links alike; a conflictor's
    target does not serve the goal, so the walk recurses only along predecessor links
    and conflictor links are annotated with their source's goals.
    """
    links = list(links)
    served = goals_by_behaviour(links)
    empty: frozenset[str] = frozenset()
    out: list[Link] = []
    for link in links:
        if link.type in (LinkType.GOAL, LinkType.PROTECTED_GOAL):
            goals = frozenset((link.source,))
        elif link.type is LinkType.SUCCESSOR:
            goals = served.get(link.target, empty)
        elif link.type is LinkType.ENVIRONMENT:
            goals = served.get(link.target, empty)
        else:
            goals = served.get(link.source, empty)
        out.append(replace(link, goals=goals) if goals != link.goals else link)
    return tuple(out)


def acyclic_goal_counts(links: Iterable[Link]) -> dict[str, int]:
    """G of eq. (4)/(5): the number of goals a behaviour can achieve, not counted around loops.

    Like `goals_by_behaviour`, but goal membership is not carried along predecessor
    links inside a loop (a strongly connected component): energy circulating in a loop
    is no evidence that a node serves more goals. This is what the published numbers of
    tables 4-1 to 4-5 require (see shared/reference/thesis-tables.md: B8 must have G ≤ 1).
    """
    links = list(links)
    graph: dict[str, list[str]] = defaultdict(list)
    goals: dict[str, set[str]] = defaultdict(set)
    nodes: set[str] = set()
    for link in links:
        if link.type is LinkType.PREDECESSOR:
            graph[link.source].append(link.target)
            nodes.update((link.source, link.target))
        elif link.type is LinkType.GOAL:
            goals[link.target].add(link.source)
            nodes.add(link.target)
    component = strongly_connected_components(nodes, graph)
    # Components come out of Tarjan's algorithm in reverse topological order.
    order = sorted(nodes, key=lambda n: -component[n])
    for node in order:
        for nxt in graph.get(node, ()):
            if component[nxt] != component[node]:
                goals[nxt] |= goals[node]
    return {n: len(goals[n]) for n in nodes}


def strongly_connected_components(
    nodes: Iterable[Node], graph: Mapping[Node, Sequence[Node]]
) -> dict[Node, int]:
    """Tarjan's algorithm, iterative; returns node → component number.

    Components are numbered in reverse topological order of the condensation: an edge
    between components goes from a higher number to a lower one.
    """
    index: dict[Node, int] = {}
    low: dict[Node, int] = {}
    on_stack: set[Node] = set()
    stack: list[Node] = []
    component: dict[Node, int] = {}
    counter = 0
    components = 0
    for root in sorted(nodes):
        if root in index:
            continue
        work: list[tuple[Node, int]] = [(root, 0)]
        while work:
            node, i = work.pop()
            if i == 0:
                index[node] = low[node] = counter
                counter += 1
                stack.append(node)
                on_stack.add(node)
            edges = graph.get(node, ())
            if i < len(edges):
                work.append((node, i + 1))
                nxt = edges[i]
                if nxt not in index:
                    work.append((nxt, 0))
                elif nxt in on_stack:
                    low[node] = min(low[node], index[nxt])
                continue
            if work:
                parent = work[-1][0]
                low[parent] = min(low[parent], low[node])
            if low[node] == index[node]:
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component[member] = components
                    if member == node:
                        break
                components += 1
    return component
