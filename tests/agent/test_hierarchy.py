"""Hierarchical networks (`app.agent.hierarchy`, §3.4, §5.1.2): a high-level behaviour's
sub-network runs only while it is selected, acts through its low-level behaviours, and the
high-level behaviour succeeds when its sub-goals hold."""

from __future__ import annotations

import copy
import json
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

from app.agent.agent import Agent
from app.agent.hierarchy import advances, fallback
from app.agent.tags import WirelessTagManager
from app.engine.model import Behaviour, WorldState
from app.engine.network import Decision
from app.scenarios.loader import ScenarioError, load_scenario
from app.scenarios.schema import ScenarioSpec, json_schema
from app.scenarios.subnetworks import MAX_NETWORK_DEPTH

MAP = """
2 2 2 2 2 2 2
2 9 1 1 4 1 2
2 1 1 1 1 5 2
2 2 2 2 2 2 2
"""
"""Robot at (1, 1), teabag at (4, 1), kettle at (5, 2); every cell explored and in sight."""


def go(obj: str) -> dict[str, Any]:
    return {
        "name": f"Go to {obj}",
        "preconditions": [f"{obj} Found"],
        "add": [f"Near {obj}"],
        "action": {"type": "go_to", "target": obj},
    }


TEA: dict[str, Any] = {
    "goals": [{"name": "Tea", "condition": "Tea Made"}],
    "behaviours": [
        go("Teabag"),
        {
            "name": "Pick up Teabag",
            "preconditions": ["Near Teabag", "Hand Empty"],
            "add": ["Have Teabag"],
            "delete": ["Hand Empty"],
            "action": {"type": "pick_up", "target": "Teabag"},
        },
        go("Kettle"),
        {
            "name": "Brew Tea",
            "preconditions": ["Have Teabag", "Near Kettle"],
            "add": ["Tea Made"],
            "delete": ["Have Teabag"],
            "action": {"type": "use", "target": "Teabag"},
        },
    ],
}


def tea_spec(**options: Any) -> ScenarioSpec:
    """Boil Water (no action) first makes Water Hot, Make Tea's precondition; Make Tea's
    sub-network then walks, picks up the teabag, walks to the kettle and brews."""
    base = load_scenario("dbn-cake")
    return ScenarioSpec.model_validate(
        {
            "name": "tea",
            "strategy": base.strategy,
            "params": base.params.model_dump(),
            "options": {**base.options.as_dict(), **options},
            "state": ["Kettle Cold"],
            "goals": [{"name": "Breakfast", "condition": "Breakfast Made"}],
            "behaviours": [
                {
                    "name": "Boil Water",
                    "preconditions": ["Kettle Cold"],
                    "add": ["Water Hot"],
                    "delete": ["Kettle Cold"],
                },
                {
                    "name": "Make Tea",
                    "preconditions": ["Water Hot"],
                    "add": ["Breakfast Made"],
                    "network": TEA,
                },
            ],
            "world": {
                "map": MAP,
                "sense_radius": 5,
                "objects": [
                    {"id": "teabag", "name": "Teabag", "marker": "4"},
                    {"id": "kettle", "name": "Kettle", "marker": "5", "portable": False},
                ],
            },
        }
    )


def run(agent: Agent, ticks: int) -> list[Any]:
    return [agent.tick() for _ in range(ticks)]


def test_sub_network_when_parent_not_selected_then_it_does_not_run() -> None:
    agent = Agent(tea_spec(), seed=0)
    first = agent.tick()
    assert first.selected == "Boil Water"
    assert first.subnetworks == () and first.executed is None
    assert agent.hierarchy.levels == {}
    assert "subnetworks" not in first.as_dict()


def test_sub_network_when_parent_selected_then_its_low_level_choice_acts() -> None:
    ticks = run(Agent(tea_spec(), seed=0), 7)
    assert [t.selected for t in ticks] == ["Boil Water", *["Make Tea"] * 6]
    # two steps to the teabag, pick it up, two steps to the kettle, brew
    assert [t.executed for t in ticks[1:]] == [
        "Go to Teabag",
        "Go to Teabag",
        "Pick up Teabag",
        "Go to Kettle",
        "Go to Kettle",
        "Brew Tea",
    ]
    assert [t.position for t in ticks[1:]] == [(2, 1), (3, 1), (3, 1), (4, 1), (5, 1), (5, 1)]
    record = ticks[1].as_dict()["subnetworks"][0]
    assert record["behaviour"] == "Make Tea" and record["selected"] == "Go to Teabag"
    assert set(record["energies"]) == {"Go to Teabag", "Pick up Teabag", "Go to Kettle", "Brew Tea"}
    assert record["goals"] == ["Tea"]


def test_sub_network_commitment_when_walking_then_the_walk_is_committed() -> None:
    ticks = run(Agent(tea_spec(), seed=0), 7)
    # its own commitment: the walk under way (ticks 3 and 6), what the last step enabled
    assert ticks[2].subnetworks[0].committed == ("Go to Teabag",)
    assert ticks[3].subnetworks[0].committed == ("Pick up Teabag",)
    assert ticks[5].subnetworks[0].committed == ("Go to Kettle",)
    # the top level stays committed to the high-level behaviour while it is under way
    assert all(t.committed == ("Make Tea",) for t in ticks[2:])


def test_parent_when_sub_goal_holds_then_it_succeeds_and_its_add_list_applies() -> None:
    agent = Agent(tea_spec(), seed=0)
    ticks = run(agent, 7)
    assert all(t.succeeded == () for t in ticks[:6])
    assert all("Breakfast Made" not in t.state for t in ticks)
    assert ticks[6].succeeded == ("Make Tea",)
    assert "Breakfast Made" in agent.state() and "Tea Made" in agent.state()
    assert [c["change"] for c in ticks[6].goal_changes] == ["completed"]
    assert agent.objective_completed()
    assert (("Make Tea",)) not in agent.hierarchy.levels  # starts afresh next time


def test_high_level_when_add_list_empty_then_it_adds_its_sub_goals_conditions() -> None:
    spec = tea_spec()
    data = spec.model_dump(mode="json")
    data["behaviours"][1]["add"] = []
    agent = Agent(ScenarioSpec.model_validate(data), seed=0)
    assert agent.manager.behaviours["Make Tea"].behaviour.add == ("Tea Made",)


def test_high_level_when_its_sub_network_cannot_act_then_the_tick_goes_to_the_next() -> None:
    spec = tea_spec()
    data = spec.model_dump(mode="json")
    data["world"]["sense_radius"] = 1  # the kettle and the teabag are out of sight
    data["state"] = ["Water Hot"]
    data["goals"].append({"name": "Explore", "condition": "Explored", "motivation": 0.3})
    data["behaviours"][0] = {
        "name": "Move to Unexplored",
        "preconditions": ["Unexplored"],
        "add": ["Explored"],
        "delete": ["Unexplored"],
        "action": {"type": "explore"},
    }
    data["world"]["map"] = MAP.replace("1", "0")
    agent = Agent(ScenarioSpec.model_validate(data), seed=0)
    first = agent.tick()
    assert first.energies["Make Tea"] > first.energies["Move to Unexplored"]
    assert "Make Tea" in first.executable
    assert first.selected == "Move to Unexplored" and first.subnetworks == ()


def test_fallback_when_blocked_then_most_activated_executable_with_bonus() -> None:
    decision = Decision(
        selected="A",
        energies={"A": 5.0, "B": 3.0, "C": 4.0, "D": 9.0},
        executable=frozenset({"A", "B", "C"}),
    )
    assert fallback(decision, set(), "ABCD") == "A"
    assert fallback(decision, {"A"}, "ABCD") == "C"  # D is not executable
    committed = Decision(
        selected="A",
        energies=decision.energies,
        executable=decision.executable,
        committed=("B",),
        bonus=2.0,
    )
    assert fallback(committed, {"A"}, "ABCD") == "B"  # 3 + 2 = 5 > 4
    assert fallback(decision, {"A", "B", "C"}, "ABCD") is None
    inhibited = Decision(
        selected="A",
        energies={"A": 5.0, "B": -1.0, "C": 4.0},
        executable=frozenset({"A", "B", "C"}),
        committed=("B",),
        bonus=4.0,
    )
    # as in selection: max(−1, 0) + 4 = 4 ties with C, and the tie goes to committed B
    assert fallback(inhibited, {"A"}, "ABC") == "B"


def test_advances_when_add_list_already_true_then_false() -> None:
    go_kettle = Behaviour("Go to Kettle", ("Kettle Found",), ("Near Kettle",))
    assert advances(go_kettle, WorldState(["Kettle Found"]))
    assert not advances(go_kettle, WorldState(["Kettle Found", "Near Kettle"]))
    drop = Behaviour("Drop", (), (), ("Hand Full",))
    assert advances(drop, WorldState(["Hand Full"]))
    assert not advances(drop, WorldState([]))


@pytest.mark.parametrize(("mode", "kept"), [("keep", True), ("reset", False)])
def test_parent_when_it_loses_selection_then_activation_kept_or_reset(
    mode: str, kept: bool
) -> None:
    agent = Agent(tea_spec(subnetwork_activation=mode), seed=0)
    run(agent, 3)  # Boil Water, then Make Tea twice
    level = agent.hierarchy.levels[("Make Tea",)]
    activation = dict(level.activation)
    assert level.intention.behaviour == "Go to Teabag"
    agent.hierarchy.descend("Boil Water", agent.current_state(), agent.rng)
    if kept:
        after = agent.hierarchy.levels[("Make Tea",)]
        assert after.activation == activation
        assert after.intention.behaviour is None  # the broken-off walk is not committed
    else:
        assert ("Make Tea",) not in agent.hierarchy.levels


def test_snapshot_when_restored_mid_sub_network_then_the_run_continues_identically() -> None:
    spec = tea_spec()
    agent = Agent(spec, seed=0)
    run(agent, 3)
    snapshot = json.loads(json.dumps(agent.snapshot()))
    restored = Agent.restore(spec, snapshot)
    assert [t.as_dict() for t in run(restored, 4)] == [t.as_dict() for t in run(agent, 4)]


def test_network_view_when_high_level_then_node_carries_its_subnetwork() -> None:
    agent = Agent(tea_spec(), seed=0)
    run(agent, 2)
    node = next(n for n in agent.network()["nodes"] if n["id"] == "Make Tea")
    sub = node["subnetwork"]
    assert sub["running"] and sub["selected"] == "Go to Teabag"
    assert [n["id"] for n in sub["nodes"]] == [b["name"] for b in TEA["behaviours"]]
    assert sub["goals"] == [
        {"id": "Tea", "condition": "Tea Made", "motivation": 1.0, "holds": False}
    ]
    assert any(link["target"] == "Go to Teabag" for link in sub["links"])


def test_flatten_when_high_level_then_sub_goals_join_its_preconditions() -> None:
    agent = Agent(tea_spec(), seed=0)
    flat = {b.name: b for b in agent.hierarchy.flatten(agent.manager.network_behaviours())}
    assert flat["Make Tea"].preconditions == ("Water Hot", "Tea Made")
    assert flat["Make Tea"].add == ("Breakfast Made",) and flat["Make Tea"].action is None
    assert flat["Make Tea / Brew Tea"].add == ("Tea Made",)
    assert len(flat) == 1 + 1 + 4  # Boil Water, Make Tea', its four behaviours


# --- tags and scenario files: bounds and errors ---------------------------------------


def nested_tag(depth: int) -> dict[str, Any]:
    """A tag whose one behaviour has `depth` levels of sub-network."""
    leaf: dict[str, Any] = {"name": "Leaf", "add": ["Done 0"]}
    for level in range(depth):
        leaf = {
            "name": f"Level {level}",
            "network": {
                "goals": [{"name": f"G{level}", "condition": f"Done {level}"}],
                "behaviours": [leaf],
            },
        }
    return {"id": "box", "goals": [{"name": "Top"}], "behaviours": [leaf]}


def test_tag_when_networks_nest_within_bound_then_accepted() -> None:
    tag, reason = WirelessTagManager().parse("box", nested_tag(MAX_NETWORK_DEPTH))
    assert tag is not None, reason


def test_tag_when_networks_nest_too_deep_then_rejected_with_the_path() -> None:
    tag, reason = WirelessTagManager().parse("box", nested_tag(MAX_NETWORK_DEPTH + 1))
    assert tag is None
    path = "behaviours.0" + ".network.behaviours.0" * 3 + ".network"
    assert reason == (
        f"tag does not fit the tag format: {path}: sub-networks nest more than 3 levels "
        "deep under behaviours.0"
    )


def test_tag_when_network_behaviour_has_an_action_then_rejected() -> None:
    raw = nested_tag(1)
    raw["behaviours"][0]["action"] = {"type": "wait"}
    tag, reason = WirelessTagManager().parse("box", raw)
    assert tag is None
    assert "behaviours.0: Value error, a behaviour with a network acts through it" in reason


def test_tag_when_network_names_a_behaviour_twice_then_rejected() -> None:
    raw = nested_tag(1)
    network = raw["behaviours"][0]["network"]
    network["behaviours"].append(copy.deepcopy(network["behaviours"][0]))
    tag, reason = WirelessTagManager().parse("box", raw)
    assert tag is None and "the network names behaviours twice: Leaf" in reason


def write(tmp_path: Any, data: dict[str, Any]) -> str:
    path = tmp_path / "world.json"
    path.write_text(json.dumps(data))
    return str(path)


def test_scenario_when_network_lacks_goals_then_error_names_the_json_path(tmp_path: Any) -> None:
    data = tea_spec().model_dump(mode="json")
    del data["behaviours"][1]["network"]["goals"]
    data["behaviours"][1]["network"]["behaviours"][3]["add"] = "Tea Made"
    with pytest.raises(ScenarioError) as error:
        load_scenario(write(tmp_path, data))
    problems = dict(error.value.problems)
    assert problems["behaviours.1.network.goals"] == "Field required"
    assert problems["behaviours.1.network.behaviours.3.add"] == "Input should be a valid list"


def test_scenario_when_networks_nest_too_deep_then_error_names_the_path(tmp_path: Any) -> None:
    data = tea_spec().model_dump(mode="json")
    data["behaviours"] = nested_tag(4)["behaviours"]
    with pytest.raises(ScenarioError) as error:
        load_scenario(write(tmp_path, data))
    assert (
        "behaviours.0.network.behaviours.0.network.behaviours.0.network.behaviours.0.network: "
        "sub-networks nest more than 3 levels deep" in str(error.value)
    )


def test_scenario_when_tree_holds_too_many_behaviours_then_error(tmp_path: Any) -> None:
    data = tea_spec().model_dump(mode="json")
    many = [{"name": f"B{i}", "add": ["Tea Made"]} for i in range(33)]
    data["behaviours"][1]["network"] = {
        "goals": [{"name": "Tea", "condition": "Tea Made"}],
        "behaviours": [
            {
                "name": "Half 1",
                "network": {
                    "goals": [{"name": "Tea", "condition": "Tea Made"}],
                    "behaviours": many,
                },
            },
            {
                "name": "Half 2",
                "network": {
                    "goals": [{"name": "Tea", "condition": "Tea Made"}],
                    "behaviours": many,
                },
            },
        ],
    }
    with pytest.raises(ScenarioError) as error:
        load_scenario(write(tmp_path, data))
    assert "behaviours.1: its sub-networks hold more than 64 behaviours" in str(error.value)


def test_json_schema_when_printed_then_behaviours_describe_network() -> None:
    defs = json_schema()["$defs"]
    assert "sub-network" in defs["BehaviourSpec"]["properties"]["network"]["description"]
    assert "TagNetwork" in json.dumps(defs["TagBehaviour"]["properties"]["network"])
    assert defs["NetworkSpec"]["required"] == ["goals", "behaviours"]


def test_validate_when_a_nested_behaviour_targets_no_object_then_warned_at_its_path(
    tmp_path: Any,
) -> None:
    from app.validation import validate

    data = tea_spec().model_dump(mode="json")
    data["behaviours"][1]["network"]["behaviours"][2]["action"]["target"] = "Mug"
    report = validate(write(tmp_path, data))
    assert report.ok
    assert (
        "behaviours.1.network.behaviours.2.action: target 'Mug' is no object of this world"
        in report.warnings
    )
    assert not any("serves no goal" in w for w in report.warnings)


def test_tick_event_when_a_sub_network_ran_then_it_carries_the_levels() -> None:
    from app.web.convert import tick_event_data

    ticks = run(Agent(tea_spec(), seed=0), 2)
    plain, nested = (tick_event_data(t.as_dict()) for t in ticks)
    assert "subnetworks" not in plain
    assert nested["executed"] == "Go to Teabag" and nested["succeeded"] == []
    assert nested["subnetworks"][0]["path"] == ["Make Tea"]
    assert nested["subnetworks"][0]["selected"] == "Go to Teabag"


def _tree_stats(tree: Any) -> tuple[int, int]:
    """(levels of sub-network under `tree`, behaviours in them)."""
    if tree.network is None:
        return 0, 0
    depth, size = 0, len(tree.network.behaviours)
    for child in tree.network.behaviours:
        d, s = _tree_stats(child)
        depth, size = max(depth, d), size + s
    return depth + 1, size


@given(
    st.lists(
        st.recursive(st.none(), lambda kids: st.lists(kids, min_size=1, max_size=4), max_leaves=30),
        max_size=3,
    )
)
def test_network_problem_when_random_trees_then_none_exactly_within_both_bounds(trees: Any) -> None:
    from types import SimpleNamespace

    from app.scenarios.subnetworks import MAX_NETWORK_BEHAVIOURS, network_problem

    def build(shape: Any) -> Any:
        if shape is None:
            return SimpleNamespace(network=None)
        return SimpleNamespace(network=SimpleNamespace(behaviours=[build(s) for s in shape]))

    behaviours = [build(t) for t in trees]
    within = all(
        depth <= MAX_NETWORK_DEPTH and size <= MAX_NETWORK_BEHAVIOURS
        for depth, size in map(_tree_stats, behaviours)
    )
    assert (network_problem(behaviours) is None) == within


def test_low_level_action_when_it_keeps_failing_then_the_top_level_goal_fails() -> None:
    data = tea_spec().model_dump(mode="json")
    data["faults"]["action_failure_by_behaviour"] = {"Go to Teabag": 1.0}
    agent = Agent(ScenarioSpec.model_validate(data), seed=0)
    ticks = run(agent, 5)
    assert [t.executed for t in ticks[1:4]] == ["Go to Teabag"] * 3
    assert not any(t.action_ok for t in ticks[1:4])
    # ACTION_RETRIES (3) failures of the chain fail the goal the high-level behaviour serves
    assert ticks[3].goal_changes[0]["goal"] == "Breakfast"
    assert ticks[3].goal_changes[0]["reason"] == (
        "Make Tea failed 3 times in a row: injected fault: the action failed"
    )
    assert ticks[4].selected is None  # the goal left the network with its behaviours
