"""The behaviour network manager: goal life cycle and which behaviours take part (§3.4, §3.5)."""

from __future__ import annotations

import math

import pytest

from app.agent.network_manager import BehaviourNetworkManager, GoalChangeKind
from app.engine.model import Behaviour, WorldState
from app.engine.vocabulary import GoalStatus


def manager(require_approval: bool = False) -> BehaviourNetworkManager:
    m = BehaviourNetworkManager(require_approval=require_approval)
    m.add_goal("Explore", "Explored", 0.3, source=None, initial=True)
    m.add_behaviour(Behaviour("Move", ("Unexplored",), ("Explored",)), None)
    m.add_behaviour(Behaviour("Go to Water", ("Water Found",), ("Near Water",)), "water")
    m.add_behaviour(Behaviour("Pick up Water", ("Near Water",), ("Have Water",)), "water")
    m.add_behaviour(Behaviour("Water Plant", ("Have Water",), ("Plant Watered",)), "plant")
    m.add_behaviour(Behaviour("Shared", ("X",), ("Plant Watered", "Explored")), "plant")
    return m


def test_serves_when_chain_of_preconditions_then_closure_reaches_the_goal() -> None:
    m = manager()
    m.add_goal("Water", "Plant Watered", 1.0, source="plant")
    serves = m.serves()
    assert serves["Go to Water"] == {"Water"}
    assert serves["Shared"] == {"Water", "Explore"}
    assert serves["Move"] == {"Explore"}


def test_in_network_when_behaviour_serves_no_known_goal_then_it_waits() -> None:
    m = manager()
    assert not m.in_network("Go to Water")
    assert m.in_network("Move")


def test_add_goal_when_approval_required_then_new_until_approved() -> None:
    m = manager(require_approval=True)
    change = m.add_goal("Water", "Plant Watered", 1.0, source="plant")
    assert change is not None and change.change is GoalChangeKind.DISCOVERED
    assert m.goals["Water"].status is GoalStatus.NEW
    assert not m.in_network("Go to Water")
    assert m.approve("Water").change is GoalChangeKind.APPROVED
    assert m.in_network("Go to Water")
    with pytest.raises(ValueError, match="only new goals"):
        m.approve("Water")


def test_add_goal_when_no_approval_required_then_active_at_once_and_learned_once() -> None:
    m = manager()
    assert m.add_goal("Water", "Plant Watered", 1.0, source="plant") is not None
    assert m.goals["Water"].status is GoalStatus.ACTIVE
    assert m.add_goal("Water", "Other", 0.5, source="plant") is None


def test_set_motivation_when_zero_then_goal_and_only_its_behaviours_leave_then_return() -> None:
    m = manager()
    m.add_goal("Water", "Plant Watered", 1.0, source="plant")
    m.set_motivation("Water", 0.0)
    assert [g.name for g in m.network_goals(WorldState())] == ["Explore"]
    assert not m.in_network("Go to Water") and not m.in_network("Water Plant")
    assert m.in_network("Shared")  # it serves Explore as well
    m.set_motivation("Water", 0.4)
    assert m.in_network("Go to Water")


def test_cancel_when_motivation_given_again_then_active_again() -> None:
    m = manager()
    m.add_goal("Water", "Plant Watered", 1.0, source="plant")
    assert m.cancel("Water").status is GoalStatus.CANCELLED
    assert not m.in_network("Pick up Water")
    change = m.set_motivation("Water", 0.5)
    assert change.status is GoalStatus.ACTIVE and change.detail == {"previous": 1.0}
    assert m.in_network("Pick up Water")


@pytest.mark.parametrize("value", [-0.1, 1.5, math.nan, math.inf, True, "high"])
def test_set_motivation_when_invalid_then_value_error(value: object) -> None:
    with pytest.raises(ValueError, match="motivation"):
        manager().set_motivation("Explore", value)  # type: ignore[arg-type]


def test_goal_control_when_goal_unknown_then_key_error() -> None:
    m = manager()
    for call in (m.approve, m.cancel, m.restart):
        with pytest.raises(KeyError):
            call("Nope")
    with pytest.raises(KeyError):
        m.set_motivation("Nope", 0.5)


def test_complete_achieved_when_condition_true_then_completed_and_restart_reactivates() -> None:
    m = manager()
    m.add_goal("Water", "Plant Watered", 1.0, source="plant")
    changes = m.complete_achieved(WorldState(["Plant Watered"]))
    assert [(c.goal, c.change) for c in changes] == [("Water", GoalChangeKind.COMPLETED)]
    assert not m.in_network("Go to Water")  # a completed goal takes its behaviours out
    m.set_motivation("Water", 0.0)
    restarted = m.restart("Water")
    assert restarted.status is GoalStatus.ACTIVE and restarted.motivation == 1.0


def test_relevance_weights_when_goals_differ_then_relative_to_most_wanted_goal() -> None:
    m = manager()
    m.add_goal("Water", "Plant Watered", 0.6, source="plant")
    weights = m.relevance_weights()
    assert weights["Go to Water"] == pytest.approx(1.0)
    assert weights["Move"] == pytest.approx(0.3 / 0.6)
    assert weights["Shared"] == pytest.approx(1.0)


def test_network_goals_when_completion_bonus_then_motivation_raised_by_progress() -> None:
    m = BehaviourNetworkManager(completion_bonus=1.0)
    m.add_goal("Cake", "Baked", 0.5, source=None, initial=True)
    m.add_behaviour(Behaviour("Bake", ("Oven On", "Mix in Tin"), ("Baked",)), None)
    (goal,) = m.network_goals(WorldState(["Oven On"]), scale=2.0)
    assert goal.motivation == pytest.approx(0.5 * 2.0 * (1 + 0.5))


def test_lifecycle_when_status_does_not_allow_then_value_error_and_nothing_changes() -> None:
    m = manager(require_approval=True)
    m.add_goal("Water", "Plant Watered", 1.0, source="plant")
    with pytest.raises(ValueError, match="only completed, failed or cancelled"):
        m.restart("Water")  # new: approval is not bypassed
    assert m.goal("Water").status is GoalStatus.NEW
    m.approve("Water", 0.4)
    assert (m.goal("Water").status, m.goal("Water").motivation) == (GoalStatus.ACTIVE, 0.4)
    with pytest.raises(ValueError, match="only completed, failed or cancelled"):
        m.restart("Water")  # active
    m.complete_achieved(WorldState(["Plant Watered"]))
    with pytest.raises(ValueError, match="only new or active"):
        m.cancel("Water")
    assert m.goal("Water").status is GoalStatus.COMPLETED
    assert m.restart("Water").status is GoalStatus.ACTIVE


def test_fail_when_goal_fails_then_out_of_network_with_reason_and_retry_brings_it_back() -> None:
    m = manager()
    m.add_goal("Water", "Plant Watered", 1.0, source="plant")
    assert m.in_network("Water Plant")
    change = m.fail("Water", "no progress for 40 ticks (distance 3)")
    assert (change.change, change.status) == (GoalChangeKind.FAILED, GoalStatus.FAILED)
    assert change.as_dict()["reason"] == "no progress for 40 ticks (distance 3)"
    assert m.goal("Water").info()["reason"] == "no progress for 40 ticks (distance 3)"
    assert not m.in_network("Water Plant") and not m.in_network("Go to Water")
    assert m.in_network("Shared")  # it also serves Explore
    retried = m.retry("Water", "back-off of 40 ticks over")
    assert (retried.change, retried.as_dict()["retry"]) == (
        GoalChangeKind.RESTARTED,
        "back-off of 40 ticks over",
    )
    assert m.goal("Water").reason is None and m.in_network("Water Plant")
    m.fail("Water", "again")
    assert m.restart("Water").status is GoalStatus.ACTIVE  # a person's retry


def test_version_when_goal_changes_then_plus_one_each_time_and_kept_in_snapshot() -> None:
    m = manager()
    m.add_goal("Water", "Plant Watered", 1.0, source="plant")
    start = m.goal("Water").version
    m.set_motivation("Water", 0.5)
    m.cancel("Water")
    m.set_motivation("Water", 0.8)
    assert m.goal("Water").version == start + 3
    copy = BehaviourNetworkManager()
    copy.load_data(m.to_data())
    assert copy.goal("Water").version == start + 3
