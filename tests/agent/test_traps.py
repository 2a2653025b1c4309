"""The dead-end guard (`app.agent.traps`): which steps it vetoes, and which it must not."""

from __future__ import annotations

from app.agent.symbolic import DEFAULT_NODE_BUDGET, IMAGINED, LEARN, SymbolicModel
from app.agent.traps import TrapGuard
from app.engine.model import Behaviour, normalise
from tests.agent.test_symbolic import go, pick


def keys(*props: str) -> frozenset[str]:
    return frozenset(normalise(p) for p in props)


def put(name: str) -> Behaviour:
    return Behaviour(
        f"Put down {name}",
        (f"Have {name}",),
        ("Hand Empty", f"{name} Found"),
        (f"Have {name}", "Hand Full"),
        {"type": "put_down", "target": name},
    )


CUP = [
    go("Cup"),
    Behaviour(
        "Put Tea Bag in Cup",
        ("Have Tea Bag", "Cup Empty", "Near Cup"),
        ("Tea Bag in Cup",),
        ("Cup Empty",),
        {"type": "use", "target": "Tea Bag"},
    ),
    Behaviour("Pour Water", ("Water Boiled", "Tea Bag in Cup", "Near Cup"), ("Water in Cup",), ()),
    Behaviour(
        "Add Milk",
        ("Have Milk", "Water in Cup", "Near Cup"),
        ("Tea Made",),
        (),
        {"type": "use", "target": "Milk"},
    ),
]
KETTLE = [
    go("Kettle"),
    Behaviour("Boil Water", ("Near Kettle",), ("Water Boiled",), ()),
]
OBJECTS = {"cup": "Cup", "kettle": "Kettle", "tea-bag": "Tea Bag", "milk": "Milk"}
TEA = [("Make Tea", "Tea Made", 1.0)]
SERVES = {
    b: frozenset({"Make Tea"})
    for b in ("Pick up Milk", "Go to Milk", "Add Milk", "Put down Milk", "Pour Water")
}


def tea_model(behaviours: list[Behaviour], seen: list[str]) -> SymbolicModel:
    untagged = [n for n in OBJECTS.values() if n not in seen]
    return SymbolicModel(behaviours, OBJECTS, never_findable=seen, imagine=untagged)


def vetoed(
    model: SymbolicModel,
    state: frozenset[str],
    candidates: list[str],
    *,
    goals: list[tuple[str, str, float]] = TEA,
    serves: dict[str, frozenset[str]] = SERVES,
    unmodelled: frozenset[str] = frozenset(),
) -> dict[str, tuple[str, ...]]:
    found = TrapGuard().vetoes(
        model, state, candidates, goals, serves=serves, unmodelled=unmodelled, signature=0
    )
    return {v.behaviour: v.goals for v in found}


NEAR_MILK = keys("Unexplored", "Cup Found", "Milk Found", "Near Milk", "Hand Empty", "Cup Empty")


def test_milk_first_with_one_hand_and_no_put_down_is_vetoed() -> None:
    """The tea bag was never seen (its pick-up is imagined) and the kettle's tag not read
    (Water Boiled is learnable): holding the milk, the tea bag can never be taken."""
    model = tea_model([*CUP, go("Milk"), pick("Milk")], seen=["Cup", "Milk"])
    assert f"{IMAGINED}Pick up Tea Bag" in {s.name for s in model.steps}
    assert normalise("Water Boiled") in model.learnable
    assert model.reachable(NEAR_MILK, ["Tea Made"]) is True
    assert vetoed(model, NEAR_MILK, ["Pick up Milk"]) == {"Pick up Milk": ("Make Tea",)}


def test_milk_with_put_down_known_is_not_vetoed() -> None:
    model = tea_model([*CUP, go("Milk"), pick("Milk"), put("Milk")], seen=["Cup", "Milk"])
    assert vetoed(model, NEAR_MILK, ["Pick up Milk"]) == {}


def test_milk_last_is_not_vetoed() -> None:
    """Water in the cup already: the milk is the last thing the tea needs."""
    model = tea_model([*CUP, *KETTLE, go("Milk"), pick("Milk")], seen=["Cup", "Milk", "Kettle"])
    state = keys("Cup Found", "Milk Found", "Near Milk", "Hand Empty", "Water in Cup")
    assert vetoed(model, state, ["Pick up Milk"]) == {}


def test_goal_unreachable_already_protects_nothing() -> None:
    """Explored everywhere and no way to boil water known: the tea cannot be made anyway,
    so nothing is vetoed for it (failing the goal is the progress tracker's job)."""
    model = tea_model([*CUP, go("Milk"), pick("Milk"), go("Tea Bag"), pick("Tea Bag")], seen=[])
    state = NEAR_MILK - keys("Unexplored") | keys("Tea Bag Found")
    assert model.reachable(state, ["Tea Made"]) is False
    assert vetoed(model, state, ["Pick up Milk"]) == {}


def test_learn_steps_only_while_unexplored_and_with_the_hand_empty() -> None:
    model = tea_model(CUP, seen=["Cup"])
    names = {n for n, _s, _c in model.successors(keys("Unexplored", "Hand Empty"))}
    assert f"{LEARN}{normalise('Water Boiled')}" in names
    assert not any(n.startswith(LEARN) for n, _s, _c in model.successors(keys("Hand Empty")))
    # how a tag not read yet makes it true is unknown: with the hand full, no learn step
    full = keys("Unexplored", "Hand Full", "Have Milk")
    assert not any(n.startswith(LEARN) for n, _s, _c in model.successors(full))


GATE = [
    go("Gate"),
    go("Sheep"),
    pick("Sheep"),
    Behaviour("Close Gate", ("Gate Open", "Near Gate"), ("Gate Closed",), ("Gate Open",)),
    Behaviour(
        "Lead Sheep In",
        ("Have Sheep", "Gate Open", "Near Gate"),
        ("Sheep in Pen",),
        (),
        {"type": "use", "target": "Sheep"},
    ),
    Behaviour("Secure Pen", ("Sheep in Pen", "Gate Closed", "Near Gate"), ("Sheep Safe",), ()),
]


def test_a_trap_through_a_delete_list_not_the_hand() -> None:
    """Closing the gate before the sheep is in: nothing opens it again."""
    model = SymbolicModel(GATE, {"gate": "Gate", "sheep": "Sheep"}, imagine=[])
    state = keys("Gate Found", "Near Gate", "Gate Open", "Sheep Found", "Hand Empty")
    serves = {"Close Gate": frozenset({"Pen Sheep"})}
    assert vetoed(
        model, state, ["Close Gate"], goals=[("Pen Sheep", "Sheep Safe", 1.0)], serves=serves
    ) == {"Close Gate": ("Pen Sheep",)}
    sheep_in = state | keys("Sheep in Pen")
    assert (
        vetoed(
            model, sheep_in, ["Close Gate"], goals=[("Pen Sheep", "Sheep Safe", 1.0)], serves=serves
        )
        == {}
    )


def test_a_step_for_a_more_wanted_goal_is_kept() -> None:
    """Closing the gate also keeps the wolf out (wanted more than the sheep): allowed."""
    model = SymbolicModel(
        [*GATE, Behaviour("Bar Wolf", ("Gate Closed",), ("Wolf Out",), ())],
        {"gate": "Gate", "sheep": "Sheep"},
        imagine=[],
    )
    state = keys("Gate Found", "Near Gate", "Gate Open", "Sheep Found", "Hand Empty")
    goals = [("Pen Sheep", "Sheep Safe", 0.5), ("Keep Wolf Out", "Wolf Out", 1.0)]
    serves = {"Close Gate": frozenset({"Pen Sheep", "Keep Wolf Out"})}
    assert vetoed(model, state, ["Close Gate"], goals=goals, serves=serves) == {}
    less = [("Pen Sheep", "Sheep Safe", 1.0), ("Keep Wolf Out", "Wolf Out", 0.5)]
    assert vetoed(model, state, ["Close Gate"], goals=less, serves=serves) == {
        "Close Gate": ("Pen Sheep",)
    }


def test_unmodelled_goal_and_walks_are_never_vetoed() -> None:
    model = SymbolicModel(GATE, {"gate": "Gate", "sheep": "Sheep"}, imagine=[])
    state = keys("Gate Found", "Near Gate", "Gate Open", "Sheep Found", "Hand Empty")
    goals = [("Pen Sheep", "Sheep Safe", 1.0)]
    serves = {"Close Gate": frozenset({"Pen Sheep"})}
    assert (
        vetoed(
            model,
            state,
            ["Close Gate"],
            goals=goals,
            serves=serves,
            unmodelled=frozenset({"Pen Sheep"}),
        )
        == {}
    )
    assert vetoed(model, state, ["Go to Sheep", "Go to Gate"], goals=goals, serves=serves) == {}


def test_budget_out_protects_nothing() -> None:
    model = tea_model([*CUP, go("Milk"), pick("Milk")], seen=["Cup", "Milk"])
    assert model.reachable(NEAR_MILK, ["Tea Made"], budget=1) is None
    guard = TrapGuard(budget=1)
    assert (
        guard.vetoes(
            model,
            NEAR_MILK,
            ["Pick up Milk"],
            TEA,
            serves=SERVES,
            unmodelled=frozenset(),
            signature=0,
        )
        == []
    )
    assert DEFAULT_NODE_BUDGET > 1


def test_a_trap_one_walk_away_is_vetoed_too() -> None:
    """Standing at the cup: Pick up Milk is not executable yet, but all it lacks is being
    next to the milk, so it is checked from there (and leaves the network, drawing no
    energy to Go to Milk)."""
    model = tea_model([*CUP, go("Milk"), pick("Milk")], seen=["Cup", "Milk"])
    at_cup = NEAR_MILK - keys("Near Milk") | keys("Near Cup")
    assert model.approach(model.step("Pick up Milk"), at_cup) == NEAR_MILK  # type: ignore[arg-type]
    assert vetoed(model, at_cup, ["Pick up Milk"]) == {"Pick up Milk": ("Make Tea",)}
    # lacking the empty hand as well, it is not one walk away: not checked
    full = at_cup - keys("Hand Empty") | keys("Hand Full", "Have Cup")
    assert model.approach(model.step("Pick up Milk"), full) is None  # type: ignore[arg-type]


def test_a_seen_object_whose_tag_was_not_read_is_still_imagined() -> None:
    """The tea bag was seen but its tag read failed (table 3-1): its pick-up is imagined
    all the same, so the milk first is still a dead end the guard can prove."""
    behaviours = [*CUP, go("Milk"), pick("Milk")]
    seen = ["Cup", "Milk", "Tea Bag"]
    model = SymbolicModel(behaviours, OBJECTS, never_findable=seen, imagine=["Tea Bag", "Kettle"])
    assert f"{IMAGINED}Pick up Tea Bag" in {s.name for s in model.steps}
    state = NEAR_MILK | keys("Tea Bag Found")
    assert vetoed(model, state, ["Pick up Milk"]) == {"Pick up Milk": ("Make Tea",)}
    read = SymbolicModel(behaviours, OBJECTS, never_findable=seen, imagine=["Kettle"])
    assert vetoed(read, state, ["Pick up Milk"]) == {}  # no known way to the tea bag at all


def test_use_of_an_object_the_senses_do_not_know_does_not_spend_the_hand() -> None:
    """Load Toner names a toner no sense knows: without imagining it is a plain step (it
    must not use the invoice up); imagined, the toner is an object to find and pick up,
    which filing the invoice first leaves the hand free for: no veto either way."""
    printer = [
        go("Printer"),
        Behaviour(
            "Load Toner",
            ("Have Toner", "Near Printer"),
            ("Toner Loaded",),
            (),
            {"type": "use", "target": "Toner"},
        ),
        Behaviour("Print", ("Toner Loaded", "Near Printer"), ("Report Printed",), ()),
        go("Cabinet"),
        Behaviour(
            "File",
            ("Have Invoice", "Near Cabinet"),
            ("Invoice Filed",),
            (),
            {"type": "use", "target": "Invoice"},
        ),
    ]
    names = {"printer": "Printer", "cabinet": "Cabinet", "invoice": "Invoice"}
    plain = SymbolicModel(printer, names)
    assert plain.step("Load Toner").kind == "wait"  # type: ignore[union-attr]
    model = SymbolicModel(printer, names, imagine=[])  # the toner: an imagined object
    assert model.step("Load Toner").kind == "use"  # type: ignore[union-attr]
    assert normalise("Have Toner") not in model.learnable
    state = keys("Printer Found", "Cabinet Found", "Have Invoice", "Hand Full", "Unexplored")
    goals = [("Print Report", "Report Printed", 1.0), ("File Invoice", "Invoice Filed", 1.0)]
    serves = {"File": frozenset({"File Invoice"})}
    assert vetoed(model, state, ["File"], goals=goals, serves=serves) == {}


def test_a_thing_needed_in_the_hand_that_no_sense_knows_takes_the_hand() -> None:
    """The parcel must be stamped before it is picked up (one hand): the stamp is no known
    object, so it is imagined, and picking up the parcel first is a dead end."""
    desk = [
        go("Desk"),
        go("Parcel"),
        pick("Parcel"),
        Behaviour(
            "Stamp Parcel",
            ("Have Stamp", "Near Desk"),
            ("Parcel Stamped",),
            (),
            {"type": "use", "target": "Stamp"},
        ),
        Behaviour(
            "Post Parcel",
            ("Parcel Stamped", "Have Parcel", "Near Desk"),
            ("Parcel Sent",),
            (),
            {"type": "use", "target": "Parcel"},
        ),
    ]
    model = SymbolicModel(desk, {"desk": "Desk", "parcel": "Parcel"}, imagine=[])
    assert "stamp" in model.findable
    state = keys("Desk Found", "Parcel Found", "Near Parcel", "Hand Empty", "Unexplored")
    goals = [("Send Parcel", "Parcel Sent", 1.0)]
    serves = {"Pick up Parcel": frozenset({"Send Parcel"})}
    assert vetoed(model, state, ["Pick up Parcel"], goals=goals, serves=serves) == {
        "Pick up Parcel": ("Send Parcel",)
    }
