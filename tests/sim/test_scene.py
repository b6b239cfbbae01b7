"""The kitchen scenes: the real Stretch 3 model compiles, steps cleanly and moves as driven."""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from stretch_pref.errors import InputError
from stretch_pref.sim.scene import (
    ACTUATORS,
    ARM_JOINTS,
    build_scene,
    build_spec,
    preset_names,
    scene_config,
    urdf_path,
)
from stretch_pref.sim.world import World


def test_the_model_is_the_real_stretch_3_urdf() -> None:
    path = urdf_path()
    assert path.name == "stretch_description_SE3_eoa_wrist_dw3_tool_sg3.urdf"
    model = build_scene("front").model
    names = {model.body(i).name for i in range(model.nbody)}
    assert {
        "link_mast",
        "link_lift",
        "link_arm_l0",
        "link_wrist_pitch",
        "link_gripper_finger_left",
        "link_head_tilt",
    } <= names
    meshes = {model.mesh(i).name for i in range(model.nmesh)}
    assert "base_link_collision" in meshes and "d435" not in meshes


@pytest.mark.parametrize("name", preset_names())
def test_every_preset_compiles_and_steps_without_warnings(name: str) -> None:
    world = World(name)
    for _ in range(100):  # 2 s of physics with the robot holding its stow pose
        world.step()
    assert world.warnings() == {}
    assert np.all(np.isfinite(world.data.qpos))
    # Objects rest on the counter where they were put.
    for obj in world.info.object_bodies:
        z = world.object_position(obj)[2]
        assert world.info.counter_height < z < world.info.counter_height + 0.1


def test_the_spec_compiles_with_no_warning_printed(capfd: pytest.CaptureFixture[str]) -> None:
    spec = build_spec(scene_config("left"))
    spec.compile()
    out = capfd.readouterr()
    assert "WARNING" not in out.out + out.err


def test_named_actuators_and_fixed_urdf_joints() -> None:
    model = build_scene("front").model
    assert [model.actuator(i).name for i in range(model.nu)] == list(ACTUATORS)
    for finger in ("joint_gripper_finger_left", "joint_gripper_finger_right"):
        lo, hi = model.jnt_range[model.joint(finger).id]
        assert lo == pytest.approx(-0.6) and hi == pytest.approx(0.6)
    slide, hinge = int(mujoco.mjtJoint.mjJNT_SLIDE), int(mujoco.mjtJoint.mjJNT_HINGE)
    planar = [int(model.joint(n).type[0]) for n in ("base_x", "base_y", "base_yaw")]
    assert planar == [slide, slide, hinge]
    assert "joint_left_wheel" not in {model.joint(i).name for i in range(model.njnt)}
    assert model.body_gravcomp[model.body("link_lift").id] == 1.0


@pytest.mark.parametrize("pose", ["stowed", "reaching"])
def test_no_servo_can_fall_into_a_bang_bang_cycle_when_its_force_clamps(pose: str) -> None:
    # With its force clamped a servo is integrated explicitly: its damping must then stay
    # below 2 I / dt, or it flips its velocity every step (it once did, at a runstop).
    world = World("front")
    m, d = world.model, world.data
    if pose == "reaching":
        for j in ARM_JOINTS:
            d.qpos[world.info.joint_qpos[j]] = 0.12
        d.qpos[world.info.joint_qpos["joint_wrist_yaw"]] = 0.0
        d.qpos[world.info.joint_qpos["joint_lift"]] = 0.9
        world.forward()
    mass = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, mass)
    for a in range(m.nu):
        if m.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_TENDON:
            jac = np.zeros(m.nv)
            for j in ARM_JOINTS:
                jac[world.info.joint_dof[j]] = 0.25
            inertia = jac @ mass @ jac
        else:
            dof = m.jnt_dofadr[m.actuator_trnid[a][0]]
            inertia = mass[dof, dof]
        kv = -m.actuator_biasprm[a][2]
        if m.actuator(a).name.startswith("base_"):
            kv = m.actuator_gainprm[a][0]  # velocity servos: the gain is the damping
        assert kv * m.opt.timestep / inertia < 2.0, m.actuator(a).name


def test_one_arm_actuator_drives_the_four_telescope_joints_together() -> None:
    world = World("front")
    world.set_target("arm", 0.32)
    world.set_target("lift", 0.8)
    for _ in range(150):
        world.step()
    segments = [world.joint(j) for j in ARM_JOINTS]
    assert world.arm_extension() == pytest.approx(0.32, abs=0.003)
    assert max(segments) - min(segments) < 0.002
    assert world.lift() == pytest.approx(0.8, abs=0.003)
    assert world.warnings() == {}


def test_planar_base_tracks_a_velocity_command() -> None:
    world = World("front")
    for _ in range(100):
        world.command_base(0.2, 0.0)
        world.step()
    assert world.base_speed() == pytest.approx(0.2, abs=0.002)
    x, y, yaw = world.base_pose()
    assert x == pytest.approx(0.2 * 2.0, abs=0.02) and abs(y) < 1e-3 and abs(yaw) < 1e-3
    for _ in range(100):
        world.command_base(0.0, 0.5)
        world.step()
    assert world.base_velocity()[2] == pytest.approx(0.5, abs=0.01)
    assert world.contacts() == []


def test_a_grasp_weld_carries_the_object_with_the_gripper() -> None:
    world = World("front")
    # Put the cup at the gripper (as if the robot had just closed on it), then weld it.
    adr = world.model.joint("cup_free").qposadr[0]
    world.data.qpos[adr : adr + 3] = world.grasp_point()
    mujoco.mj_forward(world.model, world.data)
    before = world.object_position("cup").copy()
    world.attach("cup")
    offset = world.object_position("cup") - world.grasp_point()
    world.set_target("lift", 0.9)
    for _ in range(100):
        world.step()
    after = world.object_position("cup")
    assert after[2] > before[2] + 0.2  # lifted with the arm
    assert np.allclose(after - world.grasp_point(), offset, atol=0.01)
    world.detach()
    assert world.attached is None


def test_a_scene_file_sets_the_users_pose(tmp_path: Path) -> None:
    path = tmp_path / "kitchen.yaml"
    path.write_text("user: {x: 3.2, y: -0.9, facing_deg: 135}\napproach: right\n")
    cfg = scene_config(path)
    assert cfg.user.facing_deg == 135 and cfg.approach == "right" and cfg.name == "kitchen"
    scene = build_scene(cfg)
    head = scene.model.geom("user_head").id
    data = mujoco.MjData(scene.model)
    mujoco.mj_kinematics(scene.model, data)
    # The head sits 0.1 m behind the seat centre, along the user's facing.
    expected = np.array([3.2, -0.9]) - 0.1 * np.array(
        [math.cos(math.radians(135)), math.sin(math.radians(135))]
    )
    assert np.allclose(data.geom_xpos[head][:2], expected, atol=1e-6)


@pytest.mark.parametrize(
    "text, message",
    [
        ("user: {x: 3, y: 0}\napproach: behind\n", "approach"),
        ("user: {x: 3}\napproach: left\n", "user.y"),
        ("- 1\n- 2\n", "must be an object"),
    ],
)
def test_bad_scene_files_are_input_errors(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(InputError, match=message):
        scene_config(path)


def test_an_unknown_scene_name_is_an_input_error() -> None:
    with pytest.raises(InputError, match="neither a preset"):
        scene_config("kitchen_on_mars")
