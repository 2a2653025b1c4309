"""Injected faults in whole runs: off is today's run, on is counted, survived and recovered."""

from __future__ import annotations

import hashlib
import json
from typing import Any

import pytest

from app.agent.agent import Agent
from app.agent.commitment import undoes as _undoes
from app.engine.model import Behaviour
from app.experiments.grid_run import run_grid
from app.scenarios.loader import ScenarioError, load_scenario
from app.scenarios.schema import ScenarioSpec
from tests.agent.test_agent import small_spec

BEFORE_FAULTS = {
    # sha256 of the tick records (the keys below) of `dbn run dbn-cake --seed 3` and
    # `dbn run dbn-multigoal --seed 1`, measured on the commit before faults existed.
    ("dbn-cake", 3): "d1edbe1cc13af274ea462591c93e891dba13c93027b4536826f8e41b4e2e3acd",
    ("dbn-multigoal", 1): "c7f954c47b0c9dce264989278158ff0cbd6bf8cefd4bbf64af428808ea5eedd2",
}
KEYS = (
    "tick",
    "selected",
    "energies",
    "state",
    "position",
    "path",
    "learned",
    "goal_changes",
    "committed",
    "action_ok",
)


def fingerprint(records: list[dict[str, Any]]) -> str:
    kept = [{k: r[k] for k in KEYS} for r in records]
    return hashlib.sha256(json.dumps(kept, sort_keys=True).encode()).hexdigest()


@pytest.mark.parametrize(("name", "seed"), list(BEFORE_FAULTS))
def test_run_when_no_faults_then_tick_for_tick_the_run_before_faults(name: str, seed: int) -> None:
    zero = [f"faults.{k}=0" for k in ("action_failure", "detection_failure", "tag_failure")]
    for overrides in ([], zero):
        result = run_grid(load_scenario(name, overrides), ticks=None, seed=seed)
        assert fingerprint(result["ticks"]) == BEFORE_FAULTS[(name, seed)]
        assert result["summary"]["faults"] == {
            "action_failure": 0,
            "detection_failure": 0,
            "tag_failure": 0,
        }
        assert all(r["faults"] == [] for r in result["ticks"])


def test_faults_when_set_on_the_command_line_then_validated_strictly() -> None:
    spec = load_scenario("dbn-cake", ["faults.action_failure=0.1", "faults.tag_failure=1"])
    assert spec.faults.action_failure == 0.1 and spec.faults.tag_failure == 1.0
    with pytest.raises(ScenarioError, match="faults.action_falure: Extra inputs"):
        load_scenario("dbn-cake", ["faults.action_falure=0.1"])
    with pytest.raises(ScenarioError, match="faults.detection_failure: .*less than or equal to 1"):
        load_scenario("dbn-cake", ["faults.detection_failure=1.5"])


def test_run_when_action_faults_then_counted_per_tick_and_in_summary_and_survived() -> None:
    spec = load_scenario("dbn-cake", ["faults.action_failure=0.1"])
    result = run_grid(spec, ticks=None, seed=0)
    summary = result["summary"]
    per_tick = [f for r in result["ticks"] for f in r["faults"]]
    assert summary["faults"]["action_failure"] == len(per_tick) > 10
    assert {f["type"] for f in per_tick} == {"action_failure"}
    failed_ticks = [r for r in result["ticks"] if r["faults"]]
    assert all(not r["action_ok"] for r in failed_ticks)
    assert summary["objective_completed"]


def test_run_when_behaviour_always_fails_then_goal_never_reached_but_no_crash() -> None:
    spec = small_spec().model_copy(
        update={
            "faults": small_spec().faults.model_copy(
                update={"action_failure_by_behaviour": {"Pick up Sugar": 1.0}}
            )
        }
    )
    agent = Agent.from_scenario(spec, seed=0)
    for _ in range(120):
        agent.tick()
    assert agent.sim.hand is None
    assert agent.sim.faults.counts["action_failure"] > 0
    assert "Sweet" not in agent.state()


def test_tick_when_tag_read_corrupt_then_rejected_with_reason_and_read_again_later() -> None:
    tags_rejected: list[dict[str, str]] = []
    doc = small_spec().model_dump(mode="json")
    doc["faults"] = {"tag_failure": 0.5}
    for seed in range(10):
        agent = Agent.from_scenario(ScenarioSpec.model_validate(doc), seed=seed)
        ticks = [agent.tick() for _ in range(60)]
        tags_rejected = [r for t in ticks for r in t.tags_rejected]
        if tags_rejected:
            break
    assert tags_rejected, "no corrupt read in 10 seeds at p = 0.5"
    corrupt_reasons = ("tag is not valid JSON", "tag is not UTF-8 text")
    assert all(r["reason"].startswith(corrupt_reasons) for r in tags_rejected)
    corrupt = [t.tick for t in ticks if any(f["type"] == "tag_failure" for f in t.faults)]
    learned = [t.tick for t in ticks if t.tags_read]
    assert len(corrupt) == len(tags_rejected) and learned and learned[0] > corrupt[0]
    assert [g["name"] for g in agent.goals()] == ["Explore", "Sweeten"]
    assert agent.tags.rejections == {}


def test_restore_when_faults_on_then_next_ticks_identical() -> None:
    spec = load_scenario("dbn-cake", ["faults.action_failure=0.2", "faults.detection_failure=0.2"])
    original = Agent.from_scenario(spec, seed=2)
    for _ in range(60):
        original.tick()
    copy = Agent.restore(spec, json.loads(json.dumps(original.snapshot())))
    for _ in range(60):
        assert copy.tick().as_dict() == original.tick().as_dict()


def test_undoes_when_put_down_after_pick_up_or_back_then_true_but_not_mix_after_add() -> None:
    pick = Behaviour("Pick up F", ("Near F",), ("Have F", "Hand Full"), ("Hand Empty",))
    put = Behaviour("Put down F", ("Have F",), ("Hand Empty", "F Found"), ("Have F", "Hand Full"))
    add = Behaviour("Add Sugar", ("Have Sugar",), ("Unmixed", "Sugar"), ("Mixed", "Need Sugar"))
    mix = Behaviour("Mix", ("Unmixed",), ("Mixed",), ("Unmixed",))
    assert _undoes(put, pick) and _undoes(pick, put)
    assert not _undoes(mix, add)
    assert not _undoes(add, pick)
