"""OR preconditions and graded observations in the grid world (issue 12, items 1 and 2).

`vault-key-or-card`: the vault opens with the key or the key card (one OR entry). The
quick tests run one seed; the slow ones sweep 50 seeds, as the README's table measured
them (`dbn sweep vault-key-or-card --seeds 50 --json`, `python -m
app.experiments.alternatives vault-key-or-card --seeds 50`).
"""

from __future__ import annotations

import json

import pytest

from app.agent.agent import Agent
from app.experiments.alternatives import VAULT_OBJECTS, first_choice, nearer_rate
from app.experiments.grid_run import optimal_ticks, run_grid
from app.experiments.sweep import sweep
from app.scenarios.loader import builtin_names, load_scenario


def test_vault_when_loaded_then_or_entry_on_the_door_tag_and_graded_on() -> None:
    assert "vault-key-or-card" in builtin_names()
    spec = load_scenario("vault-key-or-card")
    assert spec.options.as_dict()["graded"] is True
    assert spec.world is not None
    door = next(o for o in spec.world["objects"] if o["id"] == "door")
    unlock = door["tag"]["behaviours"][0]
    assert {"any": ["Have Key", "Have Key Card"]} in unlock["preconditions"]


def test_vault_when_one_seed_then_opened_with_whichever_was_fetched() -> None:
    spec = load_scenario("vault-key-or-card")
    result = run_grid(spec, ticks=None, seed=1, stop="objective")
    assert result["summary"]["objective_completed"]
    selected = [t["selected"] for t in result["ticks"]]
    picked = [s for s in selected if s in ("Pick up Key", "Pick up Key Card")]
    assert len(picked) == 1  # one of the two ways, never both
    assert selected.index(picked[0]) < selected.index("Unlock Vault")
    assert optimal_ticks(spec, seed=1) is not None  # the omniscient planner reads OR entries


def test_vault_when_both_known_and_graded_then_nearer_one_fetched() -> None:
    # seed 3: key 25 steps away, key card 12 when the choice is made
    choice = first_choice(load_scenario("vault-key-or-card"), 3, VAULT_OBJECTS)
    assert choice.both_known and choice.walks == {"Key": 25, "Key Card": 12}
    assert choice.chosen == "Key Card" and choice.nearer


@pytest.mark.slow
def test_vault_when_50_seeds_then_always_opened_and_the_nearer_way_taken_in_most() -> None:
    spec = load_scenario("vault-key-or-card")
    result = sweep(spec, range(50), optimum=False)
    assert result["success_rate"] == 1.0
    rates = nearer_rate(spec, range(50), VAULT_OBJECTS)
    assert rates["both_known"] >= 40
    assert rates["nearer_rate"] is not None and rates["nearer_rate"] >= 0.9
    plain = nearer_rate(
        load_scenario("vault-key-or-card", ["options.graded=false"]), range(50), VAULT_OBJECTS
    )
    assert plain["nearer_rate"] is not None and plain["nearer_rate"] < rates["nearer_rate"]


@pytest.mark.slow
def test_dbn_cake_when_graded_then_still_every_cake_baked() -> None:
    result = sweep(load_scenario("dbn-cake", ["options.graded=true"]), range(50), optimum=False)
    assert result["success_rate"] == 1.0
    assert result["oscillations"] == 0


def test_vault_when_snapshot_restored_then_or_entry_kept_and_same_run() -> None:
    # the agent's snapshot is JSON (what the service stores): OR entries go as {"any": [...]}
    spec = load_scenario("vault-key-or-card")
    agent = Agent.from_scenario(spec, seed=1)
    while "Unlock Vault" not in agent.manager.behaviours:
        agent.tick()
    snapshot = json.loads(json.dumps(agent.snapshot()))
    again = Agent.restore(spec, snapshot)
    unlock = again.manager.behaviours["Unlock Vault"].behaviour
    assert unlock == agent.manager.behaviours["Unlock Vault"].behaviour
    assert unlock.alternatives
    for _ in range(30):
        assert again.tick().selected == agent.tick().selected
