"""The whole task on the simulated Stretch 3, measured from the physics.

The 27 combinations of levels run once (module fixture, two worker processes) and every
test below reads their measurements: completion from all three sides, no collision, speeds
within their level, stop distances at their standoff, notification counts by level.
"""

from __future__ import annotations

from typing import Any

import pytest

from stretch_pref.contracts.policy import PolicySet
from stretch_pref.defaults import default_vocabulary
from stretch_pref.policy.engine import CompiledPolicy
from stretch_pref.sim.envelope import physical_values
from stretch_pref.sim.runner import run_task
from stretch_pref.sim.task import PHASES
from tests.sim.grid import LEVELS, combo_id, combos, run_all

SPEED_TOL = 0.005  # m/s: servo tracking on top of the commanded limit
STOP_TOL = 0.05  # m: issue 4

pytestmark = pytest.mark.slow
COMBOS = combos()


@pytest.fixture(scope="module")
def grid() -> dict[str, dict[str, Any]]:
    return {combo_id(r["combo"]): r for r in run_all()}


def _run(grid: dict[str, dict[str, Any]], combo: dict[str, str]) -> dict[str, Any]:
    return grid[combo_id(combo)]


@pytest.mark.parametrize("combo", COMBOS, ids=combo_id)
def test_the_task_completes_without_any_collision(grid: dict, combo: dict[str, str]) -> None:
    run = _run(grid, combo)
    res = run["json"]
    assert run["failure"] is None
    assert res["completed"] and res["object_placed"]
    assert [p["phase"] for p in res["phases"]] == list(PHASES)
    assert res["collisions"] == 0  # the user and the wheelchair: never touched
    assert run["robot_contacts"] == 0  # nor the counter, the table, the walls
    assert run["object_contacts"] == 0  # and the carried object hit nothing on the way
    assert run["warnings"] == {}
    # The robot ends up where the user's side says it came from.
    assert run["place_state"]["user_side"] == combo["side"]


@pytest.mark.parametrize("combo", COMBOS, ids=combo_id)
def test_measured_speeds_stay_within_the_speed_level(grid: dict, combo: dict[str, str]) -> None:
    run = _run(grid, combo)
    phys = physical_values(combo)
    for phase in run["json"]["phases"]:
        assert phase["max_base_speed"] <= phys["base_speed_mps"] + SPEED_TOL, phase["phase"]
        assert phase["max_arm_speed"] <= phys["arm_speed_mps"] + SPEED_TOL, phase["phase"]
    # The envelope near the user, whatever the level.
    assert run["near_user"] <= phys["near_user_base_speed_mps"] + SPEED_TOL
    # And the level is what the robot actually does, not a bound it never reaches.
    transport = run["json"]["phases"][PHASES.index("transport_object")]
    assert transport["max_base_speed"] >= 0.95 * phys["base_speed_mps"]
    assert max(run["lift"], run["extension"]) >= 0.9 * phys["arm_speed_mps"]


@pytest.mark.parametrize("combo", COMBOS, ids=combo_id)
def test_the_robot_stops_at_the_standoff_distance(grid: dict, combo: dict[str, str]) -> None:
    run = _run(grid, combo)
    standoff = physical_values(combo)["standoff_m"]
    place = run["json"]["phases"][PHASES.index("place_object")]
    assert abs(place["min_distance_to_user"] - standoff) <= STOP_TOL
    assert run["place_state"]["distance_to_user_m"] == pytest.approx(standoff, abs=STOP_TOL)
    # Never closer than asked anywhere in the task (a centimetre for stopping error).
    for phase in run["json"]["phases"]:
        assert phase["min_distance_to_user"] >= standoff - 0.01, phase["phase"]


@pytest.mark.parametrize(
    "speed, standoff", [(s, d) for s in LEVELS for d in LEVELS], ids=lambda v: str(v)
)
def test_notification_counts_rise_from_low_to_medium_to_high(
    grid: dict, speed: str, standoff: str
) -> None:
    runs = {
        c["notification_frequency"]: _run(grid, c)
        for c in COMBOS
        if c["movement_speed"] == speed and c["standoff_distance"] == standoff
    }
    counts = {level: len(r["reasons"]) for level, r in runs.items()}
    assert runs["low"]["reasons"] == ["task_start", "task_end"]
    assert runs["medium"]["reasons"].count("phase_start") == len(PHASES)
    assert set(runs["medium"]["reasons"]) == {"task_start", "phase_start", "task_end"}
    assert {"before_motion", "periodic"} <= set(runs["high"]["reasons"])
    assert counts["low"] < counts["medium"] < counts["high"]
    texts = [t for p in runs["high"]["json"]["phases"] for t in p["notifications"]]
    assert len(texts) == counts["high"]


def _policy(trees: dict[str, Any]) -> CompiledPolicy:
    policy = PolicySet.model_validate(
        {"trees": [{"parameter": p, "root": r} for p, r in trees.items()]}
    )
    return CompiledPolicy(policy, default_vocabulary())


def test_the_envelope_holds_when_a_policy_asks_for_high_speed_near_the_user() -> None:
    near_fast = {
        "question": "Is the robot within 1.5 m of the user?",
        "variable": "distance_to_user_m",
        "op": "lt",
        "value": 1.5,
        "yes": {"level": "high"},
        "no": {"level": "low"},
    }
    policy = _policy(
        {
            "movement_speed": near_fast,
            "standoff_distance": {"level": "low"},
            "notification_frequency": {"level": "low"},
        }
    )
    result = run_task(policy, "front", object_name="cup")
    assert result.completed and result.collisions == 0
    near = max(p.max_base_speed_near_user for p in result.phases)
    assert 0.14 <= near <= 0.15 + SPEED_TOL  # high asked, the envelope's 0.15 m/s held
    far = result.phase("navigate_to_counter")  # far from the user: the low level
    assert far.max_base_speed <= 0.10 + SPEED_TOL
    assert result.phase("approach_user").levels["movement_speed"].get("high", 0) > 0


def test_levels_changing_mid_task_take_effect_at_once() -> None:
    # Keep far while coming up, then, once stopped to place, come close: the robot pulls its
    # arm in, moves to the new standoff and places from there.
    def policy(state: dict[str, Any]) -> dict[str, str]:
        placing = state["task_phase"] == "place_object"
        return {
            "movement_speed": "high" if state["task_phase"] == "transport_object" else "medium",
            "standoff_distance": "low" if placing else "high",
            "notification_frequency": "medium",
        }

    result = run_task(policy, "left", object_name="bowl")
    assert result.completed and result.object_placed and result.collisions == 0
    assert result.robot_contacts == 0
    assert result.phase("approach_user").min_distance_to_user == pytest.approx(0.90, abs=0.01)
    assert result.phase("place_object").min_distance_to_user == pytest.approx(0.35, abs=0.02)
    assert result.phase("transport_object").max_base_speed > 0.25
    assert result.phase("approach_user").max_base_speed <= 0.20 + SPEED_TOL


def test_a_standoff_that_flips_with_the_robots_own_motion_cannot_trap_it() -> None:
    def policy(state: dict[str, Any]) -> dict[str, str]:
        return {
            "movement_speed": "high",
            "standoff_distance": "medium" if state["arm_extended"] else "high",
            "notification_frequency": "low",
        }

    result = run_task(policy, "right", object_name="cup")
    assert result.completed and result.object_placed and result.collisions == 0
    assert result.phase("place_object").min_distance_to_user >= 0.60 - 0.01
