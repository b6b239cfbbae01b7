"""The physics of one kitchen: MjData, the robot's actuators and what they measure.

A pure step loop in the manner of dm_control's ``rl/control.py``: commands go in, ``step``
advances the physics by one control period, and measurements come out of MjData. No I/O,
no clocks, no threads: the runner (``stretch_pref.sim.runner``) and the stretch_sim node
decide when to observe and how fast to run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from stretch_pref.sim.geometry import Array, transform
from stretch_pref.sim.scene import ARM_JOINTS, Scene, SceneConfig, build_scene

#: The real Stretch driver's joint names (/stretch/joint_states), in its order.
DRIVER_JOINTS = (
    "joint_lift",
    "joint_arm_l3",
    "joint_arm_l2",
    "joint_arm_l1",
    "joint_arm_l0",
    "joint_wrist_yaw",
    "joint_wrist_pitch",
    "joint_wrist_roll",
    "joint_gripper_finger_left",
    "joint_gripper_finger_right",
    "joint_head_pan",
    "joint_head_tilt",
)

#: The stow pose: lift low, arm in, gripper folded back over the base.
STOW = {
    "lift": 0.30,
    "arm": 0.0,
    "wrist_yaw": math.pi,
    "wrist_pitch": -0.4,
    "wrist_roll": 0.0,
    "gripper": 0.0,
    "head_pan": 0.0,
    "head_tilt": -0.6,
}


@dataclass(frozen=True)
class JointStates:
    """Positions and velocities by the real driver's joint names (plus wrist_extension)."""

    names: tuple[str, ...]
    position: tuple[float, ...]
    velocity: tuple[float, ...]


@dataclass(frozen=True)
class Odometry:
    """Base pose in the odom frame (the pose it started in) and its body-frame twist."""

    x: float
    y: float
    yaw: float
    v_forward: float
    v_lateral: float
    yaw_rate: float


class World:
    """One simulated Stretch 3 in one kitchen, stepped in control periods."""

    def __init__(self, scene: Scene | SceneConfig | str | None = None, *, control_hz: float = 50.0):
        self.scene = scene if isinstance(scene, Scene) else build_scene(scene)
        self.model = self.scene.model
        self.info = self.scene.info
        self.data = mujoco.MjData(self.model)
        self.substeps = max(1, round(1.0 / (control_hz * self.model.opt.timestep)))
        self.dt = self.substeps * self.model.opt.timestep
        i = self.info
        self._q = i.joint_qpos
        self._v = i.joint_dof
        self._a = i.actuators
        self._arm_q = np.array([self._q[j] for j in ARM_JOINTS])
        self._arm_v = np.array([self._v[j] for j in ARM_JOINTS])
        self._robot_geoms = set(int(g) for g in i.robot_geoms)
        self._user_geoms = set(int(g) for g in i.user_geoms)
        self._furniture_geoms = set(int(g) for g in i.furniture_geoms)
        self._object_of_geom = {int(g): name for name, gs in i.object_geoms.items() for g in gs}
        self.attached: str | None = None
        self.version = 0  # bumped whenever the physics state changes (for caches)
        self.reset()

    # ---------------------------------------------------------------------------------------
    # State

    def reset(self, keep_time: bool = False) -> None:
        """Robot stowed at home, objects on the counter, every weld off.

        ``keep_time`` keeps the simulation clock running on (a node's /clock must not jump back).
        """
        m, d = self.model, self.data
        now = d.time
        mujoco.mj_resetData(m, d)
        if keep_time:
            d.time = now
        home = self.info.config.home
        d.qpos[self._q["base_x"]] = home.x
        d.qpos[self._q["base_y"]] = home.y
        d.qpos[self._q["base_yaw"]] = home.yaw
        d.qpos[self._q["joint_lift"]] = STOW["lift"]
        for name, value in STOW.items():
            joint = {"lift": "joint_lift", "arm": None, "gripper": "joint_gripper_finger_left"}.get(
                name, f"joint_{name}"
            )
            if joint is not None:
                d.qpos[self._q[joint]] = value
        d.qpos[self._q["joint_gripper_finger_right"]] = STOW["gripper"]
        d.eq_active[:] = m.eq_active0
        for weld in self.info.welds.values():
            d.eq_active[weld] = 0
        self.attached = None
        self.command_base(0.0, 0.0)
        for name, value in STOW.items():
            self.set_target(name, value)
        self.forward()

    @property
    def time(self) -> float:
        return float(self.data.time)

    def base_pose(self) -> tuple[float, float, float]:
        q = self.data.qpos
        return (
            float(q[self._q["base_x"]]),
            float(q[self._q["base_y"]]),
            float(q[self._q["base_yaw"]]),
        )

    def base_velocity(self) -> tuple[float, float, float]:
        """World-frame (vx, vy) of the base origin (the wheel axle centre) and yaw rate."""
        v = self.data.qvel
        return (
            float(v[self._v["base_x"]]),
            float(v[self._v["base_y"]]),
            float(v[self._v["base_yaw"]]),
        )

    def base_speed(self) -> float:
        vx, vy, _ = self.base_velocity()
        return math.hypot(vx, vy)

    def footprint(self) -> Array:
        """The base footprint polygon, world frame, at the current pose."""
        x, y, yaw = self.base_pose()
        return transform(self.info.footprint, x, y, yaw)

    def lift(self) -> float:
        return float(self.data.qpos[self._q["joint_lift"]])

    def lift_velocity(self) -> float:
        return float(self.data.qvel[self._v["joint_lift"]])

    def arm_extension(self) -> float:
        return float(self.data.qpos[self._arm_q].sum())

    def arm_velocity(self) -> float:
        return float(self.data.qvel[self._arm_v].sum())

    def joint(self, name: str) -> float:
        return float(self.data.qpos[self._q[name]])

    def grasp_point(self) -> np.ndarray:
        """World position of the grasp centre between the fingertips."""
        return self.data.site_xpos[self.info.grasp_site].copy()

    def object_position(self, name: str) -> np.ndarray:
        return self.data.xpos[self.info.object_bodies[name]].copy()

    def joint_states(self) -> JointStates:
        names = list(DRIVER_JOINTS)
        pos = [float(self.data.qpos[self._q[n]]) for n in names]
        vel = [float(self.data.qvel[self._v[n]]) for n in names]
        names.append("wrist_extension")
        pos.append(self.arm_extension())
        vel.append(self.arm_velocity())
        return JointStates(tuple(names), tuple(pos), tuple(vel))

    def odometry(self) -> Odometry:
        """Pose relative to home (the odom frame) and velocity in the base frame."""
        home = self.info.config.home
        x, y, yaw = self.base_pose()
        vx, vy, wz = self.base_velocity()
        c, s = math.cos(home.yaw), math.sin(home.yaw)
        dx, dy = x - home.x, y - home.y
        ch, sh = math.cos(yaw), math.sin(yaw)
        return Odometry(
            x=c * dx + s * dy,
            y=-s * dx + c * dy,
            yaw=math.atan2(math.sin(yaw - home.yaw), math.cos(yaw - home.yaw)),
            v_forward=ch * vx + sh * vy,
            v_lateral=-sh * vx + ch * vy,
            yaw_rate=wz,
        )

    def warnings(self) -> dict[str, int]:
        """MuJoCo's warning counters that fired (none, in a healthy run)."""
        out = {}
        for i in range(len(self.data.warning)):
            n = int(self.data.warning[i].number)
            if n:
                out[mujoco.mjtWarning(i).name] = n
        return out

    # ---------------------------------------------------------------------------------------
    # Commands

    def command_base(self, v_forward: float, yaw_rate: float) -> None:
        """A differential-drive command: forward speed along the heading and a yaw rate."""
        _, _, yaw = self.base_pose()
        c = self.data.ctrl
        c[self._a["base_x"]] = v_forward * math.cos(yaw)
        c[self._a["base_y"]] = v_forward * math.sin(yaw)
        c[self._a["base_yaw"]] = yaw_rate

    def set_target(self, actuator: str, value: float) -> None:
        """Position target of a joint actuator (clamped to its control range)."""
        a = self._a[actuator]
        lo, hi = self.model.actuator_ctrlrange[a]
        self.data.ctrl[a] = min(max(value, lo), hi)

    def target(self, actuator: str) -> float:
        return float(self.data.ctrl[self._a[actuator]])

    def attach(self, name: str) -> None:
        """Weld ``name`` to the grasp centre where it is now (the gripper has closed on it)."""
        m, d = self.model, self.data
        weld = self.info.welds[name]
        g = self.model.body("link_grasp_center").id
        b = self.info.object_bodies[name]
        # relpose: the object's pose in the grasp body's frame, so the weld holds it in place.
        inv_pos, inv_quat = np.zeros(3), np.zeros(4)
        mujoco.mju_negPose(inv_pos, inv_quat, d.xpos[g], d.xquat[g])
        rel_pos, rel_quat = np.zeros(3), np.zeros(4)
        mujoco.mju_mulPose(rel_pos, rel_quat, inv_pos, inv_quat, d.xpos[b], d.xquat[b])
        m.eq_data[weld, 0:3] = 0.0
        m.eq_data[weld, 3:6] = rel_pos
        m.eq_data[weld, 6:10] = rel_quat
        m.eq_data[weld, 10] = 1.0
        d.eq_active[weld] = 1
        self.attached = name

    def detach(self) -> str | None:
        """Let go of the held object; returns its name."""
        name = self.attached
        if name is not None:
            self.data.eq_active[self.info.welds[name]] = 0
        self.attached = None
        return name

    def step(self) -> None:
        """Advance one control period."""
        mujoco.mj_step(self.model, self.data, nstep=self.substeps)
        self.version += 1

    def forward(self) -> None:
        """Recompute everything derived from qpos and qvel after setting them by hand."""
        mujoco.mj_forward(self.model, self.data)
        self.version += 1

    # ---------------------------------------------------------------------------------------
    # Contacts

    def contacts(self) -> list[tuple[str, str, str]]:
        """Current contacts that matter: (kind, robot-or-object geom, other geom).

        kind is "user" (robot or a carried object against the user or wheelchair), "robot"
        (robot against furniture) or "object" (a carried object against furniture).
        """
        d = self.data
        out: list[tuple[str, str, str]] = []
        if d.ncon == 0:
            return out
        geoms = d.contact.geom[: d.ncon]
        for g1, g2 in geoms:
            a, b = int(g1), int(g2)
            for mine, other in ((a, b), (b, a)):
                if mine in self._robot_geoms:
                    kind = "user" if other in self._user_geoms else "robot"
                elif (
                    self._object_of_geom.get(mine) is not None
                    and self._object_of_geom[mine] == self.attached
                ):
                    if other in self._user_geoms:
                        kind = "user"
                    elif other in self._furniture_geoms:
                        kind = "object"
                    else:
                        continue
                else:
                    continue
                out.append(
                    (
                        kind,
                        self.model.geom(mine).name
                        or self.model.body(self.model.geom_bodyid[mine]).name,
                        self.model.geom(other).name,
                    )
                )
                break
        return out


__all__ = ["DRIVER_JOINTS", "STOW", "JointStates", "Odometry", "World"]
