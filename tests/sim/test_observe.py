"""Every state variable computed from the physics, checked against poses set by hand."""

from __future__ import annotations

import math

import mujoco
import pytest

from stretch_pref.contracts.runtime import TaskState
from stretch_pref.defaults import default_state_variables
from stretch_pref.sim.observe import Observer
from stretch_pref.sim.scene import ARM_JOINTS
from stretch_pref.sim.world import World

# The "front" preset: the user sits at (3.6, -0.6) facing west (-x). Their feet, the part of
# user and wheelchair nearest a robot straight in front, end 0.53 m ahead of the seat centre.
USER_X, USER_Y = 3.6, -0.6
FEET_FRONT_X = USER_X - 0.53
FOOT_FRONT = 0.0585  # the base footprint reaches this far ahead of the wheel axle


@pytest.fixture(scope="module")
def world() -> World:
    return World("front")


def place(world: World, x: float, y: float, yaw: float, vx: float = 0.0, vy: float = 0.0) -> None:
    world.reset()
    q, v = world.info.joint_qpos, world.info.joint_dof
    world.data.qpos[q["base_x"]], world.data.qpos[q["base_y"]] = x, y
    world.data.qpos[q["base_yaw"]] = yaw
    world.data.qvel[v["base_x"]], world.data.qvel[v["base_y"]] = vx, vy
    world.forward()


def observe(world: World, phase: str = "approach_user", obj: str | None = "cup") -> TaskState:
    return Observer(world).observe(phase, obj)


def test_a_robot_facing_the_user_from_the_front(world: World) -> None:
    place(world, FEET_FRONT_X - 0.7 - FOOT_FRONT, USER_Y, 0.0)
    ts = observe(world)
    s = ts.state
    assert s["distance_to_user_m"] == pytest.approx(0.7, abs=1e-3)
    assert s["user_side"] == "front" and s["in_user_view"] is True
    assert s["approaching_user"] is False and s["base_moving"] is False
    assert s["arm_extended"] is False and s["carrying_object"] is False
    assert s["task_phase"] == "approach_user" and s["object_name"] == "cup"
    # Every variable of the vocabulary is there and in its domain.
    for var in default_state_variables():
        assert var.accepts(s[var.name]), var.name
    assert ts.measured["base_speed_mps"] == 0.0


@pytest.mark.parametrize(
    "dx, dy, side, in_view",
    [
        (-1.5, 0.0, "front", True),
        (-1.5, 1.2, "front", True),  # 39 degrees off the user's nose
        (-0.6, 1.5, "right", False),  # facing west, the user's right is north; 68 deg off
        (0.0, -1.6, "left", False),
        (1.6, 0.0, "behind", False),
    ],
)
def test_user_side_and_view_in_the_users_own_frame(
    world: World, dx: float, dy: float, side: str, in_view: bool
) -> None:
    # Offsets are from the user; place the footprint's centre there.
    place(world, USER_X + dx + 0.114, USER_Y + dy, 0.0)
    s = observe(world).state
    assert s["user_side"] == side
    assert s["in_user_view"] is in_view


def test_approaching_needs_motion_toward_the_user_within_two_metres(world: World) -> None:
    start = FEET_FRONT_X - 1.0 - FOOT_FRONT
    place(world, start, USER_Y, 0.0, vx=0.2)
    s = observe(world).state
    assert s["approaching_user"] is True and s["base_moving"] is True
    place(world, start, USER_Y, 0.0, vx=-0.2)
    assert observe(world).state["approaching_user"] is False
    place(world, FEET_FRONT_X - 2.5 - FOOT_FRONT, USER_Y, 0.0, vx=0.2)
    s = observe(world).state
    assert s["approaching_user"] is False and s["base_moving"] is True
    place(world, start, USER_Y, 0.0, vy=0.005)
    assert observe(world).state["base_moving"] is False


def test_arm_extended_means_more_than_ten_centimetres(world: World) -> None:
    for each, expected in ((0.02, False), (0.03, True)):
        world.reset()
        for j in ARM_JOINTS:
            world.data.qpos[world.info.joint_qpos[j]] = each
        world.forward()
        ts = observe(world)
        assert ts.state["arm_extended"] is expected
        assert ts.measured["arm_extension_m"] == pytest.approx(4 * each)


def test_carrying_means_an_object_held_at_the_grasp_centre(world: World) -> None:
    world.reset()
    assert observe(world).state["carrying_object"] is False
    adr = world.model.joint("bowl_free").qposadr[0]
    world.data.qpos[adr : adr + 3] = world.grasp_point()
    world.forward()
    world.attach("bowl")
    assert observe(world, obj="bowl").state["carrying_object"] is True
    world.detach()
    assert observe(world, obj="bowl").state["carrying_object"] is False


def test_turning_in_place_moves_the_base(world: World) -> None:
    place(world, 0.0, 0.0, 0.0)
    world.data.qvel[world.info.joint_dof["base_yaw"]] = 0.3
    world.forward()
    ts = observe(world)
    assert ts.state["base_moving"] is True
    assert ts.measured["wheel_speed_mps"] == pytest.approx(0.3 * 0.17035)


def test_joint_states_and_odometry_use_the_real_driver_names(world: World) -> None:
    place(world, 1.0, 0.5, math.pi / 2, vx=0.0, vy=0.1)
    js = world.joint_states()
    assert js.names[:5] == (
        "joint_lift",
        "joint_arm_l3",
        "joint_arm_l2",
        "joint_arm_l1",
        "joint_arm_l0",
    )
    assert "joint_head_pan" in js.names and js.names[-1] == "wrist_extension"
    odom = world.odometry()
    assert (odom.x, odom.y, odom.yaw) == pytest.approx((1.0, 0.5, math.pi / 2))
    assert odom.v_forward == pytest.approx(0.1) and abs(odom.v_lateral) < 1e-9
    mujoco.mj_resetData(world.model, world.data)
