"""The stretch_sim node's pure core: objects in order, and the real driver's services."""

from __future__ import annotations

from typing import Any

import pytest

from stretch_pref.sim.session import Session

FAST = {"movement_speed": "high", "standoff_distance": "low", "notification_frequency": "low"}


def fast(_state: dict[str, Any]) -> dict[str, str]:
    return FAST


def run_until(session: Session, done: Any, limit_s: float = 900.0) -> None:
    start = session.time
    while not done():
        session.step(fast)
        assert session.time - start < limit_s, "the session never got there"


@pytest.mark.slow
def test_objects_in_order_with_a_runstop_and_a_stow_on_the_way() -> None:
    s = Session("left", ["bowl", "cup"])
    task = lambda: s.runner.task  # noqa: E731 - the current object's controller
    run_until(s, lambda: task().phase == "transport_object" and s.world.base_speed() > 0.25)
    # Runstop while driving at speed: the base stops at once and holds.
    s.runstop(True)
    for _ in range(10):  # 0.2 s
        s.step(fast)
    assert s.world.base_speed() < 0.005 and s.stopped == "runstop"
    held = s.world.base_pose()
    for _ in range(100):
        s.step(fast)
    assert s.world.base_pose()[:2] == pytest.approx(held[:2], abs=1e-3)
    s.runstop(False)
    # Stow while reaching over the user's table, then carry on.
    run_until(s, lambda: task().phase == "place_object" and s.world.arm_extension() > 0.2)
    s.stow()
    run_until(s, lambda: s.world.arm_extension() < 0.005 and s.world.lift() < 0.31)
    s.runstop(False)
    run_until(s, lambda: s.done)
    assert s.failed is None
    assert [r.completed and r.object_placed for r in s.results] == [True, True]
    assert sum(r.collisions + r.robot_contacts for r in s.results) == 0
    # Both objects on the table: the second one did not knock the first.
    assert all(
        r.object_final[2] == pytest.approx(s.world.info.table_height, abs=0.06) for r in s.results
    )
    state = s.step(fast).state or s.runner.observe()
    assert state is not None


def test_home_starts_again_without_turning_the_clock_back() -> None:
    s = Session("front", ["plate"])
    for _ in range(500):  # 10 s: on the way to the counter
        s.step(fast)
    assert s.world.odometry().x > 0.3
    before = s.time
    s.home()
    assert s.time == pytest.approx(before)
    odom = s.world.odometry()
    assert (odom.x, odom.y) == pytest.approx((0.0, 0.0), abs=1e-6)
    assert s.runner.task.phase is None and not s.done
    s.step(fast)
    assert s.runner.task.phase == "navigate_to_counter"
    with pytest.raises(ValueError, match="spoon"):
        Session("front", ["spoon"])
