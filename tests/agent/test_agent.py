"""The agent's tick, goal control, views, determinism and snapshots (figures 3-1, 3-2)."""

from __future__ import annotations

import json
from typing import Any

import pytest

from app.agent.agent import Agent
from app.scenarios.loader import load_scenario
from app.scenarios.schema import ScenarioSpec

MAP = """
2 2 2 2 2 2 2 2
2 9 0 0 0 0 0 2
2 0 0 0 0 0 0 2
2 0 0 0 0 0 4 2
2 2 2 2 2 2 2 2
"""

SUGAR_TAG: dict[str, Any] = {
    "id": "sugar",
    "kind": "ingredient",
    "name": "Sugar",
    "goals": [{"name": "Sweeten", "condition": "Sweet", "motivation": 1.0}],
    "behaviours": [
        {
            "name": "Go to Sugar",
            "preconditions": ["Sugar Found"],
            "add": ["Near Sugar"],
            "action": {"type": "go_to", "target": "Sugar"},
        },
        {
            "name": "Pick up Sugar",
            "preconditions": ["Sugar Found", "Near Sugar", "Hand Empty"],
            "add": ["Have Sugar", "Hand Full"],
            "delete": ["Near Sugar", "Hand Empty"],
            "action": {"type": "pick_up", "target": "Sugar"},
        },
        {
            "name": "Add Sugar",
            "preconditions": ["Have Sugar", "Need Sugar"],
            "add": ["Sweet"],
            "delete": ["Need Sugar"],
            "action": {"type": "use", "target": "Sugar"},
        },
    ],
    "propositions": ["Need Sugar"],
}


def small_spec(tag: Any = SUGAR_TAG, **world: Any) -> ScenarioSpec:
    base = load_scenario("dbn-cake")
    return ScenarioSpec.model_validate(
        {
            "name": "small",
            "strategy": base.strategy,
            "params": base.params.model_dump(),
            "options": dict(base.options),
            "goals": [{"name": "Explore", "condition": "Explored", "motivation": 0.3}],
            "behaviours": [b.model_dump() for b in base.behaviours],
            "world": {
                "map": MAP,
                "objects": [{"id": "sugar", "name": "Sugar", "marker": "4", "tag": tag}],
                **world,
            },
        }
    )


def run_until(agent: Agent, predicate: Any, limit: int = 200) -> int:
    for _ in range(limit):
        agent.tick()
        if predicate(agent):
            return agent.tick_count
    raise AssertionError("condition not reached")


def test_from_scenario_when_scenario_has_no_world_then_value_error() -> None:
    with pytest.raises(ValueError, match="not a grid scenario"):
        Agent.from_scenario(load_scenario("bake-cake"), seed=0)


def test_tick_when_started_then_explores_and_result_is_json_ready() -> None:
    agent = Agent.from_scenario(load_scenario("dbn-cake"), seed=0)
    result = agent.tick().as_dict()
    assert result["tick"] == 1
    assert result["selected"] == "Move to Unexplored"
    assert set(result["energies"]) == {"Move to Unexplored"}
    assert result["state"] == ["Hand Empty", "Unexplored"]
    assert result["network_changed"] is True
    json.dumps(result, allow_nan=False)
    assert agent.tick().as_dict()["network_changed"] is False


def test_tick_when_tag_comes_in_range_then_learned_once_and_reported() -> None:
    agent = Agent.from_scenario(small_spec(), seed=0)
    learned_at = run_until(agent, lambda a: "Sweeten" in a.manager.goals)
    names = [g["name"] for g in agent.goals()]
    assert names == ["Explore", "Sweeten"]
    assert agent.goals()[1]["source"] == "sugar" and agent.goals()[1]["status"] == "active"
    assert "Need Sugar" in agent.state()
    later = agent.tick()
    assert later.learned == {"goals": [], "behaviours": []} and later.tags_read == ()
    assert learned_at < later.tick


def test_tick_when_goal_learned_then_robot_fetches_and_uses_the_object() -> None:
    agent = Agent.from_scenario(small_spec(), seed=0)
    run_until(agent, lambda a: a.manager.goals.get("Sweeten") is not None)
    done = run_until(agent, lambda a: a.objective_completed())
    goal = next(g for g in agent.goals() if g["name"] == "Sweeten")
    assert goal["status"] == "completed"
    assert "Sweet" in agent.state() and "Need Sugar" not in agent.state()
    assert done < 60


def test_tick_when_tag_is_broken_then_rejected_with_reason_and_robot_goes_on() -> None:
    agent = Agent.from_scenario(small_spec(tag='{"id": "sugar", "goals": ['), seed=0)
    rejected: list[dict[str, str]] = []
    for _ in range(80):
        rejected += agent.tick().tags_rejected
    assert len(rejected) == 1 and rejected[0]["object"] == "sugar"
    assert rejected[0]["reason"].startswith("tag is not valid JSON")
    sugar = next(o for o in agent.world()["objects"] if o["id"] == "sugar")
    assert sugar["tag_read"] is False and sugar["tag_rejected"] == rejected[0]["reason"]
    assert [g["name"] for g in agent.goals()] == ["Explore"]


def test_tick_when_behaviour_action_fails_then_failure_logged_and_lists_not_applied() -> None:
    spec = small_spec()
    doc = spec.model_dump(mode="json")
    doc["goals"].append({"name": "Fly", "condition": "Flown"})
    doc["behaviours"].append(
        {"name": "Fly Away", "add": ["Flown"], "action": {"type": "go_to", "target": "Moon"}}
    )
    agent = Agent.from_scenario(ScenarioSpec.model_validate(doc), seed=0)
    results = [agent.tick() for _ in range(3)]
    failed = [r for r in results if r.selected == "Fly Away"]
    assert failed and not failed[0].action_ok
    assert "no object called 'Moon'" in failed[0].message
    assert agent.failures >= 1
    assert "Flown" not in agent.state()


def test_goal_control_when_approval_required_then_new_goal_waits_for_a_person() -> None:
    agent = Agent.from_scenario(small_spec(), seed=0, require_approval=True)
    run_until(agent, lambda a: "Sweeten" in a.manager.goals)
    goal = next(g for g in agent.goals() if g["name"] == "Sweeten")
    assert goal["status"] == "new"
    assert not any(b["in_network"] for b in agent.behaviours() if b["source"] == "sugar")
    assert agent.approve("Sweeten")["status"] == "active"
    assert all(b["in_network"] for b in agent.behaviours() if b["source"] == "sugar")
    change = agent.tick().goal_changes[0]
    assert (change["goal"], change["change"], change["origin"]) == ("Sweeten", "approved", "user")
    with pytest.raises(ValueError):
        agent.set_motivation("Sweeten", 1.5)
    with pytest.raises(KeyError):
        agent.cancel("Nope")
    assert agent.cancel("Sweeten")["status"] == "cancelled"
    assert not any(b["in_network"] for b in agent.behaviours() if b["source"] == "sugar")
    assert agent.set_motivation("Sweeten", 0.5) == {
        "name": "Sweeten",
        "condition": "Sweet",
        "motivation": 0.5,
        "status": "active",
        "source": "sugar",
        "reason": None,
        "version": 5,
    }


def test_restart_when_goal_completed_then_initial_propositions_and_object_back() -> None:
    agent = Agent.from_scenario(small_spec(), seed=0)
    run_until(agent, lambda a: a.objective_completed())
    sugar_start = agent.sim.objects["sugar"].start
    info = agent.restart("Sweeten")
    assert info["status"] == "active"
    assert "Need Sugar" in agent.state() and "Sweet" not in agent.state()
    assert agent.sim.state().object("sugar").cell == sugar_start
    assert agent.tick().goal_changes[0]["change"] == "restarted"
    run_until(agent, lambda a: a.objective_completed())
    assert "Sweet" in agent.state()


def test_views_when_asked_then_json_ready_and_consistent() -> None:
    agent = Agent.from_scenario(small_spec(), seed=0)
    run_until(agent, lambda a: "Sweeten" in a.manager.goals)
    world = agent.world()
    assert (world["width"], world["height"]) == (8, 5)
    assert len(world["memory"]) == 5 and all(len(row) == 8 for row in world["memory"])
    robot_x, robot_y = world["robot"]
    assert world["memory"][robot_y][robot_x] == "9"
    assert [o["id"] for o in world["objects"]] == ["sugar"]
    network = agent.network()
    kinds = {n["kind"] for n in network["nodes"]}
    assert kinds == {"goal", "behaviour", "proposition"}
    assert all(
        {"type", "source", "target", "proposition", "goals"} <= set(link)
        for link in network["links"]
    )
    for view in (agent.goals(), agent.behaviours(), network, world, agent.state()):
        json.dumps(view, allow_nan=False)


def test_tag_raw_when_tag_is_data_then_compact_json_text_of_it() -> None:
    agent = Agent.from_scenario(small_spec(tag={"id": "sugar", "name": "Sücre"}), seed=0)
    assert agent.tag_raw("sugar") == '{"id":"sugar","name":"Sücre"}'
    agent = Agent.from_scenario(small_spec(), seed=0)
    text = agent.tag_raw("sugar")
    assert text is not None and json.loads(text) == SUGAR_TAG


def test_tag_raw_when_tag_is_text_then_the_text_as_written_even_broken() -> None:
    broken = '{"id": "sugar", "goals": ['
    agent = Agent.from_scenario(small_spec(tag=broken), seed=0)
    assert agent.tag_raw("sugar") == broken


def test_tag_raw_when_object_unknown_or_without_tag_then_none() -> None:
    agent = Agent.from_scenario(small_spec(tag=None), seed=0)
    assert agent.tag_raw("sugar") is None
    assert agent.tag_raw("no such object") is None


def test_tick_when_same_scenario_and_seed_then_identical_runs_tick_by_tick() -> None:
    spec = load_scenario("dbn-cake")
    a = Agent.from_scenario(spec, seed=3)
    b = Agent.from_scenario(spec, seed=3)
    for _ in range(220):
        assert a.tick().as_dict() == b.tick().as_dict()

    def placement(seed: int) -> dict[str, object]:
        return {o.id: o.cell for o in Agent.from_scenario(spec, seed=seed).sim.state().objects}

    assert placement(3) == placement(3) != placement(4)


def test_restore_when_snapshot_taken_mid_run_then_next_ticks_identical() -> None:
    spec = load_scenario("dbn-cake")
    original = Agent.from_scenario(spec, seed=1)
    run_until(original, lambda a: "Bake Cake" in a.manager.goals, limit=400)
    for _ in range(5):
        original.tick()
    snapshot = json.loads(json.dumps(original.snapshot()))
    copy = Agent.restore(spec, snapshot)
    assert copy.goals() == original.goals()
    assert copy.world() == original.world()
    assert copy.network() == original.network()
    for _ in range(80):
        assert copy.tick().as_dict() == original.tick().as_dict()


def test_user_interaction_when_bake_cake_motivation_lowered_then_robot_favours_exploring() -> None:
    window = 60
    changed = Agent.from_scenario(load_scenario("user-interaction"), seed=0)
    control = Agent.from_scenario(load_scenario("dbn-cake"), seed=0)
    change_tick = None
    while change_tick is None:
        result = changed.tick()
        control.tick()
        if any(c["change"] == "changed" for c in result.goal_changes):
            change_tick = result.tick
        assert changed.tick_count < 400
    goal = next(g for g in changed.goals() if g["name"] == "Bake Cake")
    assert goal["motivation"] == 0.1
    after = [changed.tick() for _ in range(window)]
    control_after = [control.tick() for _ in range(window)]
    explored = sum(r.selected == "Move to Unexplored" for r in after)
    control_explored = sum(r.selected == "Move to Unexplored" for r in control_after)
    assert all("Unexplored" in r.state for r in control_after)  # exploring was possible
    assert explored > window / 2
    assert explored >= control_explored + window / 3
    bake = [b["name"] for b in changed.behaviours() if b["source"] == "kitchen"]
    assert max(after[-1].energies.get(n, 0.0) for n in bake) < max(
        control_after[-1].energies.get(n, 0.0) for n in bake
    )


PUT_DOWN_TAG: dict[str, Any] = {
    "id": "sugar",
    "kind": "ingredient",
    "name": "Sugar",
    "goals": [{"name": "Move Sugar", "condition": "Sugar Moved", "motivation": 1.0}],
    "behaviours": [
        SUGAR_TAG["behaviours"][0],
        {
            "name": "Pick up Sugar",
            "preconditions": ["Sugar Found", "Near Sugar", "Hand Empty"],
            "add": ["Have Sugar", "Sugar Lifted"],
            "delete": ["Hand Empty"],
            "action": {"type": "pick_up", "target": "Sugar"},
        },
        {
            "name": "Put down Sugar",
            "preconditions": ["Have Sugar", "Sugar Lifted"],
            "add": ["Sugar Moved", "Hand Empty"],
            "delete": ["Have Sugar"],
            "action": {"type": "put_down", "target": "Sugar"},
        },
    ],
}


def test_tick_when_put_down_taught_by_tag_then_object_on_floor_remembered_and_hand_empty() -> None:
    agent = Agent.from_scenario(small_spec(PUT_DOWN_TAG), seed=0)
    start = agent.sim.state().object("sugar").cell
    run_until(
        agent,
        lambda a: (
            "Move Sugar" in a.manager.goals
            and a.manager.goals["Move Sugar"].status.value == "completed"
        ),
    )
    sim = agent.sim.state()
    cell = sim.object("sugar").cell
    assert sim.hand is None and cell is not None and cell != start
    assert dict(sim.known)["sugar"] == cell
    state = agent.state()
    assert "Hand Empty" in state and "Have Sugar" not in state and "Sugar Found" in state


def test_scenario_when_behaviour_action_unknown_then_validation_error_names_it() -> None:
    document = small_spec().model_dump()
    document["behaviours"][0]["action"] = {"type": "drop_it"}
    with pytest.raises(ValueError, match="unknown action type 'drop_it'"):
        ScenarioSpec.model_validate(document)
