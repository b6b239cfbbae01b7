"""ExecutorCore: only checked deployments run; the safe levels otherwise; restarts resume."""

from __future__ import annotations

from pathlib import Path

import pytest

from stretch_pref.contracts import Deployment, PolicySet, TaskState
from stretch_pref.defaults import default_vocabulary
from stretch_pref.policy.checker import NotDeployable, check
from stretch_pref.policy.executor import ExecutorCore
from tests.policy.trees import FULL_STATE, LOW, MED, SLOW_NEAR_USER, decision, tree_with

VOCAB = default_vocabulary()


def deployment(policy: dict, **over) -> Deployment:
    ps = PolicySet.model_validate(policy)
    fields = {
        "request_id": "r1",
        "candidate": 0,
        "policy_id": ps.policy_id(),
        "policy": ps,
        "vocabulary": VOCAB,
        "score": check(ps, VOCAB),
    }
    return Deployment(**{**fields, **over})


STATE = TaskState(stamp=1.5, seq=7, state=FULL_STATE)


def test_without_a_policy_it_answers_the_safe_levels() -> None:
    out = ExecutorCore().answer(STATE)
    assert out.source == "safe_fallback" and out.reason == "no policy deployed"
    assert out.levels == {
        "movement_speed": "low",
        "notification_frequency": "high",
        "standoff_distance": "high",
    }
    assert out.physical["base_speed_mps"] == pytest.approx(0.10)
    assert (out.stamp, out.seq) == (1.5, 7)


def test_a_checked_deployment_runs_with_paths_and_physical_values() -> None:
    core = ExecutorCore()
    core.deploy(deployment(SLOW_NEAR_USER))
    out = core.answer(STATE)
    assert out.source == "policy" and out.request_id == "r1"
    assert out.levels["movement_speed"] == "low" and out.levels["standoff_distance"] == "high"
    speed = next(d for d in out.decisions if d.parameter == "movement_speed")
    assert [s.variable for s in speed.path] == ["approaching_user", "distance_to_user_m"]
    assert out.physical["standoff_m"] == pytest.approx(0.90)


def test_faulty_or_tampered_deployments_are_refused_and_the_old_one_stays() -> None:
    core = ExecutorCore()
    core.deploy(deployment(SLOW_NEAR_USER))
    before = core.policy_id
    with pytest.raises(NotDeployable, match="unknown_variable"):
        core.deploy(deployment(tree_with(decision("robot_mood", "eq", True, LOW, MED))))
    with pytest.raises(NotDeployable, match="does not match"):
        core.deploy(deployment(SLOW_NEAR_USER, policy_id="0000000000000000"))
    assert core.policy_id == before


def test_a_restarted_core_resumes_the_saved_deployment(tmp_path: Path) -> None:
    store = tmp_path / "state" / "deployment.json"
    ExecutorCore(store).deploy(deployment(SLOW_NEAR_USER))
    resumed = ExecutorCore(store)
    assert resumed.restore() is not None
    assert resumed.answer(STATE).source == "policy"
    store.write_text("{not json")
    from stretch_pref.errors import InputError

    with pytest.raises(InputError, match="saved deployment"):
        ExecutorCore(store).restore()
