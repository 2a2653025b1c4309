"""The symbolic model of known behaviours: relaxed distance (hand-computed) and plans."""

from __future__ import annotations

from app.agent.symbolic import FIND, SymbolicModel
from app.engine.model import AnyOf, Behaviour, normalise


def keys(*props: str) -> frozenset[str]:
    return frozenset(normalise(p) for p in props)


def chain() -> SymbolicModel:
    behaviours = [
        Behaviour("A", (), ("P",), ()),
        Behaviour("B", ("P",), ("Q",), ()),
        Behaviour("C", ("P", "Q"), ("G",), ()),
    ]
    return SymbolicModel(behaviours, {})


def test_relaxed_distance_when_chain_then_h_add_by_hand() -> None:
    model = chain()
    # c(P) = 1, c(Q) = 1 + c(P) = 2, c(G) = 1 + c(P) + c(Q) = 4
    assert model.relaxed_distance(keys(), "G") == 4
    # with P true: c(Q) = 1, c(G) = 1 + 0 + 1 = 2
    assert model.relaxed_distance(keys("P"), "G") == 2
    assert model.relaxed_distance(keys("G"), "G") == 0
    assert model.relaxed_distance(keys(), "Never") == float("inf")


def test_plan_when_chain_then_shortest_order() -> None:
    plan = chain().plan(keys(), ["G"])
    assert plan is not None
    assert plan.steps == ("A", "B", "C")
    assert plan.cost == 3


def go(name: str) -> Behaviour:
    return Behaviour(
        f"Go to {name}",
        (f"{name} Found",),
        (f"Near {name}",),
        (),
        {"type": "go_to", "target": name},
    )


def pick(name: str) -> Behaviour:
    return Behaviour(
        f"Pick up {name}",
        (f"{name} Found", f"Near {name}", "Hand Empty"),
        (f"Have {name}", "Hand Full"),
        (f"Near {name}", "Hand Empty"),
        {"type": "pick_up", "target": name},
    )


GARDEN = [
    Behaviour(
        "Plant Seedling",
        ("Have Seedling", "Soil in Pot", "Near Pot"),
        ("Seedling Planted",),
        (),
        {"type": "use", "target": "Seedling"},
    ),
    Behaviour(
        "Fill Pot",
        ("Have Soil", "Pot Empty", "Near Pot"),
        ("Soil in Pot",),
        ("Pot Empty",),
        {"type": "use", "target": "Soil"},
    ),
    go("Pot"),
    go("Seedling"),
    pick("Seedling"),
    go("Soil"),
    pick("Soil"),
]
OBJECTS = {"pot": "Pot", "seedling": "Seedling", "soil": "Soil"}


def test_plan_when_one_hand_ordering_trap_then_soil_before_seedling() -> None:
    model = SymbolicModel(GARDEN, OBJECTS)
    start = keys(
        "Pot Found", "Seedling Found", "Soil Found", "Near Seedling", "Hand Empty", "Pot Empty"
    )
    plan = model.plan(start, ["Seedling Planted"])
    assert plan is not None
    steps = list(plan.steps)
    # picking up the seedling (next to the robot, feeding the goal's behaviour) first
    # would leave no hand for the soil
    assert steps.index("Fill Pot") < steps.index("Pick up Seedling")
    assert steps[-1] == "Plant Seedling"


def test_distance_when_trapped_with_seedling_in_hand_then_unreachable() -> None:
    model = SymbolicModel(GARDEN, OBJECTS)
    trapped = keys("Pot Found", "Soil Found", "Have Seedling", "Hand Full", "Pot Empty")
    assert model.relaxed_distance(trapped, "Seedling Planted") == float("inf")
    assert model.plan(trapped, ["Seedling Planted"]) is None


def test_plan_when_object_never_seen_then_find_step_while_unexplored() -> None:
    model = SymbolicModel(GARDEN, OBJECTS, never_findable=["Pot", "Seedling"])
    start = keys("Pot Found", "Seedling Found", "Hand Empty", "Pot Empty", "Unexplored")
    plan = model.plan(start, ["Seedling Planted"])
    assert plan is not None
    assert plan.steps[0] == FIND + "Soil"
    # no exploring left: the soil cannot be found
    assert model.plan(start - keys("Unexplored"), ["Seedling Planted"]) is None


def test_plan_when_budget_exhausted_then_none() -> None:
    model = SymbolicModel(GARDEN, OBJECTS)
    start = keys("Pot Found", "Seedling Found", "Soil Found", "Hand Empty", "Pot Empty")
    assert model.plan(start, ["Seedling Planted"], budget=1) is None
    assert model.plan(start, ["Seedling Planted"]) is not None


def test_relaxed_distance_when_or_entry_then_cheapest_alternative() -> None:
    # A adds P; B needs P, adds Q; C needs (Q ∨ P) and adds G.
    # c(P) = 1, c(Q) = 2, c(G) = 1 + min(c(Q), c(P)) = 2 (h_add); with the plain (Q, P): 4
    behaviours = [
        Behaviour("A", (), ("P",), ()),
        Behaviour("B", ("P",), ("Q",), ()),
        Behaviour("C", (AnyOf(("Q", "P")),), ("G",), ()),
    ]
    model = SymbolicModel(behaviours, {})
    assert model.relaxed_distance(keys(), "G") == 2
    plan = model.plan(keys(), ["G"])
    assert plan is not None and plan.steps == ("A", "C")
    assert model.relaxed_distance(keys(), "G", additive=False) == 2
    assert model.apply(model.steps[2], keys()) is None  # neither alternative holds
    assert model.apply(model.steps[2], keys("Q")) == keys("Q", "G")
