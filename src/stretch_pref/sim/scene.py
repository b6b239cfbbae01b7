"""The kitchen scene: the real Stretch 3 model (hello-robot-stretch-urdf, SE3 + SG3 gripper)
loaded with MjSpec, on a planar base, in a small wheelchair-accessible kitchen.

The URDF needs the fixes of FIELD_NOTES.md before MuJoCo accepts and drives it: an absolute
meshdir and visual geoms kept, the Collada camera mesh dropped, finger limits opened, the
wheels replaced by planar slide-x/slide-y/hinge-yaw joints with velocity servos, the four
telescoping arm joints tied by equality constraints and driven through one tendon, and
gravity compensation above the base. Kitchen, user and wheelchair are primitives, generated
from a :class:`SceneConfig` (presets in ``scenes.yaml``), so the user's position and facing are
parameters and the robot can come to their front, left or right.

Contact bits: the robot collides with furniture, the user and the wheelchair, never with itself
or the floor (the base is planar) or the objects (grasps are welds); objects collide with
everything but the robot.
"""

from __future__ import annotations

import copy
import importlib.util
import math
import re
from dataclasses import dataclass, field
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Literal

import mujoco
import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from stretch_pref.contracts.base import one_line_error
from stretch_pref.errors import InputError
from stretch_pref.sim.geometry import Array, Outline, convex_hull, rectangle, transform

URDF_NAME = "stretch_description_SE3_eoa_wrist_dw3_tool_sg3.urdf"

# Contact bits (contype / conaffinity).
STATIC = 1  # floor, furniture, user, wheelchair
ROBOT = 2
OBJECT = 4

#: Arm joints of the telescope, outermost last, as the real driver names them.
ARM_JOINTS = ("joint_arm_l3", "joint_arm_l2", "joint_arm_l1", "joint_arm_l0")
ARM_MAX = 0.52
LIFT_RANGE = (0.0, 1.1)
FINGER_RANGE = (-0.6, 0.6)

#: Named actuators, in ctrl order.
ACTUATORS = (
    "base_x",
    "base_y",
    "base_yaw",
    "lift",
    "arm",
    "wrist_yaw",
    "wrist_pitch",
    "wrist_roll",
    "gripper",
    "head_pan",
    "head_tilt",
)

ObjectName = Literal["plate", "cup", "bowl"]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Pose2D(_Strict):
    x: float = Field(ge=-50, le=50)
    y: float = Field(ge=-50, le=50)
    facing_deg: float = Field(default=0.0, ge=-360, le=360)

    @property
    def yaw(self) -> float:
        return math.radians(self.facing_deg)


class CounterSpec(_Strict):
    """A kitchen counter along x; its front face looks south (-y)."""

    x: float = 1.5
    y: float = 2.3
    length: float = Field(default=1.6, gt=0.5, le=5)
    depth: float = Field(default=0.6, gt=0.3, le=1.5)
    height: float = Field(default=0.90, ge=0.6, le=1.05)


class ObjectSpec(_Strict):
    """An object on the counter at world x; it sits at the counter's front edge."""

    name: ObjectName
    x: float


class TableSpec(_Strict):
    """The user's table, in front of them: its near edge ``near`` m ahead of the seat centre."""

    near: float = Field(default=0.36, ge=0.2, le=0.6)
    depth: float = Field(default=0.44, ge=0.3, le=0.8)
    width: float = Field(default=1.10, ge=0.7, le=1.6)
    height: float = Field(default=0.74, ge=0.6, le=0.85)


class RoomSpec(_Strict):
    xmin: float = -1.5
    xmax: float = 5.5
    ymin: float = -4.0
    ymax: float = 3.0


class SceneConfig(_Strict):
    """Everything that makes one kitchen: a preset from scenes.yaml or a file."""

    name: str = Field(default="custom", max_length=64)
    description: str = Field(default="", max_length=500)
    user: Pose2D
    approach: Literal["front", "left", "right"]
    home: Pose2D = Pose2D(x=0.0, y=0.0, facing_deg=0.0)
    counter: CounterSpec = CounterSpec()
    objects: list[ObjectSpec] = Field(
        default_factory=lambda: [
            ObjectSpec(name="plate", x=1.0),
            ObjectSpec(name="cup", x=1.5),
            ObjectSpec(name="bowl", x=2.0),
        ],
        min_length=1,
        max_length=3,
    )
    table: TableSpec = TableSpec()
    room: RoomSpec = RoomSpec()
    # 4 ms: the task measures the same (stop gaps within 1 mm, speeds within 1 mm/s) as at
    # 2 ms and runs about 1.6 times faster; the stiffest servo stays well inside stability.
    timestep: float = Field(default=0.004, ge=0.0005, le=0.005)


@dataclass(frozen=True)
class ObjectGeometry:
    """How an object is shaped and how the gripper holds it."""

    name: str
    radius: float  # plan-view radius
    height: float
    mass: float
    finger_angle: float  # finger joint when closed on it
    grasp_height: float  # grasp centre above the object's bottom
    grasp_offset: float  # object centre beyond the grasp centre, along the gripper
    wrist_roll: float  # 0: fingers close horizontally; pi/2: vertically (a plate's rim)
    overhang: float  # how far it sticks out over the counter's front edge (and the table's,
    # when set down: a rim pinch needs the lower finger beside the edge, not under the plate)
    rgba: tuple[float, float, float, float]


OBJECTS: dict[str, ObjectGeometry] = {
    "plate": ObjectGeometry(
        "plate", 0.11, 0.016, 0.30, -0.02, 0.008, 0.085, math.pi / 2, 0.05, (0.95, 0.95, 0.92, 1)
    ),
    # Side grasps high enough that the gripper body (4 cm below the grasp centre) clears
    # the surface the object stands on.
    "cup": ObjectGeometry(
        "cup", 0.04, 0.10, 0.20, 0.13, 0.065, 0.0, 0.0, -0.03, (0.85, 0.2, 0.15, 1)
    ),
    "bowl": ObjectGeometry(
        "bowl", 0.06, 0.08, 0.25, 0.25, 0.06, 0.0, 0.0, -0.03, (0.2, 0.45, 0.85, 1)
    ),
}

#: Finger joint when open for a grasp.
FINGER_OPEN = 0.45


@dataclass
class SceneInfo:
    """Ids and static geometry of a compiled scene, for the controller and the observer."""

    config: SceneConfig
    base_body: int
    grasp_site: int
    robot_geoms: np.ndarray
    user_geoms: np.ndarray  # user and wheelchair: what distance_to_user_m and collisions mean
    furniture_geoms: np.ndarray
    object_bodies: dict[str, int]
    object_geoms: dict[str, np.ndarray]
    welds: dict[str, int]
    actuators: dict[str, int]
    joint_qpos: dict[str, int]
    joint_dof: dict[str, int]
    arm_tendon: int
    footprint: Array  # base footprint polygon in the base frame (from the collision mesh)
    user_polygons: list[Array] = field(default_factory=list)  # plan-view, world frame
    user_outline: Outline | None = None  # the same, as one sampled outline (for fast gaps)
    table_polygon: Array = field(default_factory=lambda: np.zeros((0, 2)))
    counter_polygon: Array = field(default_factory=lambda: np.zeros((0, 2)))
    table_height: float = 0.74
    counter_height: float = 0.9
    #: Grasp centre in the base frame with the wrist deployed (yaw, pitch, roll 0) and the arm
    #: in; extending the arm by e moves it by (0, -e). Measured from the model's kinematics.
    grasp_base_xy0: tuple[float, float] = (0.0, 0.0)
    #: Grasp centre height minus the lift joint position (wrist deployed).
    grasp_z_offset: float = 0.0


@dataclass
class Scene:
    """A compiled kitchen: the model and what the sim needs to know about it."""

    model: mujoco.MjModel
    info: SceneInfo


# --------------------------------------------------------------------------------------------
# Presets and files


@cache
def _presets_raw() -> dict[str, dict]:
    text = resources.files(__package__).joinpath("scenes.yaml").read_text(encoding="utf-8")
    data = yaml.safe_load(text)
    assert isinstance(data, dict)
    return data


def preset_names() -> list[str]:
    return list(_presets_raw())


def scene_config(name_or_path: str | Path | SceneConfig | None = None) -> SceneConfig:
    """A preset by name (front, left, right), a YAML/JSON scene file, or a config as is."""
    if isinstance(name_or_path, SceneConfig):
        return name_or_path
    name = "front" if name_or_path is None else str(name_or_path)
    presets = _presets_raw()
    if name in presets:
        raw = {"name": name, **presets[name]}
        where = f"scene preset {name}"
    else:
        from stretch_pref.fileio import read_structured

        if not Path(name).exists():
            raise InputError(
                f"scene {name!r} is neither a preset ({', '.join(presets)}) nor a file"
            )
        raw = read_structured(name)
        if not isinstance(raw, dict):
            raise InputError(f"{name}: a scene must be an object")
        raw.setdefault("name", Path(name).stem)
        where = name
    try:
        return SceneConfig.model_validate(raw)
    except ValidationError as exc:
        raise InputError(f"{where}: {one_line_error(exc, 'scene')}") from None


# --------------------------------------------------------------------------------------------
# The robot


def urdf_path() -> Path:
    spec = importlib.util.find_spec("stretch_urdf")
    if spec is None or not spec.submodule_search_locations:
        raise InputError("the hello-robot-stretch-urdf package is not installed")
    path = Path(next(iter(spec.submodule_search_locations))) / "SE3" / URDF_NAME
    if not path.is_file():
        raise InputError(f"Stretch 3 URDF not found at {path}")
    return path


def _patched_urdf(path: Path) -> str:
    """The URDF text with the fixes MuJoCo's parser needs before it sees it."""
    text = path.read_text(encoding="utf-8")
    meshdir = (path.parent / "meshes").as_posix()
    block = (
        f'<mujoco><compiler meshdir="{meshdir}" discardvisual="false" fusestatic="false" '
        'balanceinertia="true" strippath="true"/></mujoco>'
    )
    head = re.search(r"<robot[^>]*>", text)
    if head is None:
        raise InputError(f"{path}: no <robot> element")
    text = text[: head.end()] + block + text[head.end() :]
    # No Collada decoder in MuJoCo: drop the visuals that use the d435 .dae mesh.
    text = re.sub(
        r"<visual>(?:(?!</visual>).)*?\.dae(?:(?!</visual>).)*?</visual>", "", text, flags=re.S
    )
    # The URDF gives the fingers 0..0 limits; open them (and silence the parser's warning).
    for side in ("left", "right"):
        pattern = rf'(<joint name="joint_gripper_finger_{side}"(?:(?!</joint>).)*?)<limit[^>]*/>'
        lo, hi = FINGER_RANGE
        repl = rf'\1<limit effort="10" lower="{lo}" upper="{hi}" velocity="1.0"/>'
        text, n = re.subn(pattern, repl, text, flags=re.S)
        if n != 1:
            raise InputError(f"{path}: finger joint {side} not found")
    return text


def _robot_colour(body: str) -> tuple[float, float, float, float]:
    """Close to the real Stretch 3: a dark base and arm, a grey mast, light wrist parts."""
    if body in ("base_link", "link_head", "link_head_pan", "link_head_tilt", "respeaker_base"):
        return (0.16, 0.16, 0.18, 1.0)
    if body == "link_mast":
        return (0.55, 0.56, 0.58, 1.0)
    if body.startswith(("link_arm", "link_lift")):
        return (0.09, 0.09, 0.1, 1.0)
    if "aruco" in body:
        return (0.95, 0.95, 0.95, 1.0)
    if "finger" in body:
        return (0.2, 0.2, 0.22, 1.0)
    if body.startswith(("link_wrist", "link_gripper", "link_DW3")):
        return (0.78, 0.78, 0.8, 1.0)
    if body in ("link_left_wheel", "link_right_wheel", "caster_link"):
        return (0.3, 0.3, 0.3, 1.0)
    return (0.3, 0.3, 0.32, 1.0)


def _add_robot(spec: mujoco.MjSpec) -> None:
    """Turn the URDF's fixed robot into a planar-base, servo-driven Stretch 3."""
    base = spec.body("base_link")
    for name, jtype, axis, damping in (
        ("base_x", mujoco.mjtJoint.mjJNT_SLIDE, (1, 0, 0), 5.0),
        ("base_y", mujoco.mjtJoint.mjJNT_SLIDE, (0, 1, 0), 5.0),
        ("base_yaw", mujoco.mjtJoint.mjJNT_HINGE, (0, 0, 1), 1.0),
    ):
        j = base.add_joint(name=name, type=jtype, axis=axis)
        j.damping = [damping, 0.0, 0.0]
        j.armature = 0.1
    # The wheels would only rub on the floor: the planar joints carry the base.
    for wheel in ("joint_left_wheel", "joint_right_wheel"):
        spec.delete(spec.joint(wheel))

    for body in spec.bodies:
        if body.name in ("world", "base_link"):
            continue
        body.gravcomp = 1.0
    for geom in spec.geoms:
        if geom.contype == 0 and geom.conaffinity == 0:
            geom.rgba = _robot_colour(geom.parent.name)  # the URDF carries no colours
            continue
        parent = geom.parent.name
        if parent in ("link_left_wheel", "link_right_wheel", "caster_link"):
            geom.contype, geom.conaffinity = 0, 0
        else:
            geom.contype, geom.conaffinity = ROBOT, 0
        geom.group = 3  # hidden: the visual meshes are drawn

    lift = spec.joint("joint_lift")
    lift.range = LIFT_RANGE
    lift.damping, lift.armature = [20.0, 0.0, 0.0], 0.05
    for name in ARM_JOINTS:
        j = spec.joint(name)
        j.range = (0.0, ARM_MAX / 4)
        j.damping, j.armature = [5.0, 0.0, 0.0], 0.02
    for inner, outer in zip(ARM_JOINTS[1:], ARM_JOINTS[:-1], strict=True):
        eq = spec.add_equality(name=f"tie_{inner}", type=mujoco.mjtEq.mjEQ_JOINT)
        eq.objtype = mujoco.mjtObj.mjOBJ_JOINT
        eq.name1, eq.name2 = inner, outer
        eq.solref = (0.005, 1.0)
    fl = spec.joint("joint_gripper_finger_left")
    fr = spec.joint("joint_gripper_finger_right")
    for j in (fl, fr):
        j.range = FINGER_RANGE
        j.damping, j.armature = [0.05, 0.0, 0.0], 0.002
    eq = spec.add_equality(name="tie_fingers", type=mujoco.mjtEq.mjEQ_JOINT)
    eq.objtype = mujoco.mjtObj.mjOBJ_JOINT
    eq.name1, eq.name2 = "joint_gripper_finger_right", "joint_gripper_finger_left"
    for name in ("joint_wrist_yaw", "joint_wrist_pitch", "joint_wrist_roll"):
        j = spec.joint(name)
        j.damping, j.armature = [0.5, 0.0, 0.0], 0.01
    for name in ("joint_head_pan", "joint_head_tilt"):
        j = spec.joint(name)
        j.damping, j.armature = [0.2, 0.0, 0.0], 0.005

    tendon = spec.add_tendon(name="arm_extension")
    for name in ARM_JOINTS:
        tendon.wrap_joint(name, 1.0)

    def velocity(name: str, joint: str, kv: float, force: float) -> None:
        act = spec.add_actuator(name=name, target=joint, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_velocity(kv=kv)
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = (-force, force)

    def position(
        name: str,
        target: str,
        kp: float,
        kv: float,
        ctrl: tuple[float, float],
        force: float,
        trn: mujoco.mjtTrn = mujoco.mjtTrn.mjTRN_JOINT,
    ) -> None:
        act = spec.add_actuator(name=name, target=target, trntype=trn)
        act.set_to_position(kp=kp, kv=kv)
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.ctrlrange = ctrl
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = (-force, force)

    velocity("base_x", "base_x", kv=3000.0, force=600.0)
    velocity("base_y", "base_y", kv=3000.0, force=600.0)
    # Damping gains stay below 2 I / dt (I: the joint's inertia), so that when a force limit
    # clamps a servo it cannot fall into a step-to-step bang-bang cycle (tests check it).
    velocity("base_yaw", "base_yaw", kv=200.0, force=300.0)
    position("lift", "joint_lift", 4000.0, 400.0, LIFT_RANGE, 200.0)
    position(
        "arm", "arm_extension", 3000.0, 300.0, (0.0, ARM_MAX), 100.0, mujoco.mjtTrn.mjTRN_TENDON
    )
    # Stiff wrist servos (the real Dynamixels hold position): a held plate must not make
    # the gripper sag onto the table.
    position("wrist_yaw", "joint_wrist_yaw", 100.0, 6.0, (-1.75, 4.0), 20.0)
    position("wrist_pitch", "joint_wrist_pitch", 300.0, 6.0, (-1.57, 0.56), 30.0)
    position("wrist_roll", "joint_wrist_roll", 100.0, 4.0, (-3.14, 3.14), 20.0)
    position("gripper", "joint_gripper_finger_left", 20.0, 1.0, FINGER_RANGE, 5.0)
    position("head_pan", "joint_head_pan", 10.0, 1.0, (-3.9, 1.5), 5.0)
    position("head_tilt", "joint_head_tilt", 10.0, 1.0, (-1.53, 0.79), 5.0)

    spec.body("link_grasp_center").add_site(name="grasp_center", size=(0.01, 0.01, 0.01))


# --------------------------------------------------------------------------------------------
# The kitchen, the user and the wheelchair


def _static(
    body: mujoco.MjsBody,
    name: str,
    gtype: mujoco.mjtGeom,
    size: tuple[float, ...],
    pos: tuple[float, float, float],
    rgba: tuple[float, float, float, float],
    *,
    conaffinity: int = ROBOT | OBJECT,
    fromto: tuple[float, ...] | None = None,
    quat: tuple[float, float, float, float] | None = None,
    material: str = "",
) -> mujoco.MjsGeom:
    g = body.add_geom(name=name, type=gtype, rgba=rgba)
    g.size[: len(size)] = size
    if fromto is not None:
        g.fromto = fromto
    else:
        g.pos = pos
    if quat is not None:
        g.quat = quat
    g.contype, g.conaffinity = STATIC, conaffinity
    g.group = 0
    if material:
        g.material = material
    return g


def _capsule(
    body: mujoco.MjsBody,
    name: str,
    radius: float,
    fromto: tuple[float, float, float, float, float, float],
    rgba: tuple[float, float, float, float],
) -> mujoco.MjsGeom:
    """A static capsule from one point to another (limbs, wheelchair tubes)."""
    return _static(body, name, CAPSULE, (radius,), (0.0, 0.0, 0.0), rgba, fromto=fromto)


def _yaw_quat(theta: float) -> tuple[float, float, float, float]:
    return (math.cos(theta / 2), 0.0, 0.0, math.sin(theta / 2))


BOX = mujoco.mjtGeom.mjGEOM_BOX
CAPSULE = mujoco.mjtGeom.mjGEOM_CAPSULE
CYLINDER = mujoco.mjtGeom.mjGEOM_CYLINDER
SPHERE = mujoco.mjtGeom.mjGEOM_SPHERE

CHAIR = (0.15, 0.15, 0.17, 1.0)
CHAIR_METAL = (0.55, 0.57, 0.6, 1.0)
SKIN = (0.87, 0.7, 0.58, 1.0)
SHIRT = (0.25, 0.55, 0.45, 1.0)
TROUSERS = (0.22, 0.25, 0.38, 1.0)
WOOD = (0.62, 0.45, 0.3, 1.0)


def _add_user_station(spec: mujoco.MjSpec, cfg: SceneConfig) -> None:
    """Wheelchair, seated user and their table, as one static body at the user's pose."""
    u = cfg.user
    station = spec.worldbody.add_body(
        name="user_station", pos=(u.x, u.y, 0.0), quat=_yaw_quat(u.yaw)
    )
    add, capsule = _static, _capsule
    # Wheelchair (user frame: x forward, y left, floor at z = 0).
    add(station, "wheelchair_seat", BOX, (0.22, 0.22, 0.03), (0.0, 0.0, 0.48), CHAIR)
    add(station, "wheelchair_back", BOX, (0.03, 0.22, 0.25), (-0.25, 0.0, 0.76), CHAIR)
    for side, s in (("left", 1.0), ("right", -1.0)):
        add(
            station,
            f"wheelchair_wheel_{side}",
            CYLINDER,
            (0.30, 0.015),
            (-0.12, 0.29 * s, 0.30),
            CHAIR_METAL,
            quat=(math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0),
        )
        add(
            station,
            f"wheelchair_armrest_{side}",
            BOX,
            (0.17, 0.02, 0.02),
            (0.0, 0.25 * s, 0.68),
            CHAIR,
        )
        add(station, f"wheelchair_caster_{side}", SPHERE, (0.05,), (0.26, 0.2 * s, 0.05), CHAIR)
        capsule(
            station,
            f"wheelchair_frame_{side}",
            0.015,
            (0.2, 0.2 * s, 0.45, 0.36, 0.15 * s, 0.09),
            CHAIR_METAL,
        )
        capsule(
            station,
            f"wheelchair_handle_{side}",
            0.015,
            (-0.27, 0.2 * s, 0.98, -0.38, 0.2 * s, 0.98),
            CHAIR_METAL,
        )
        # The user's legs and arms.
        capsule(
            station,
            f"user_thigh_{side}",
            0.07,
            (-0.08, 0.1 * s, 0.58, 0.36, 0.1 * s, 0.58),
            TROUSERS,
        )
        capsule(
            station,
            f"user_shin_{side}",
            0.055,
            (0.38, 0.1 * s, 0.56, 0.40, 0.1 * s, 0.16),
            TROUSERS,
        )
        add(station, f"user_foot_{side}", BOX, (0.08, 0.045, 0.035), (0.45, 0.1 * s, 0.125), CHAIR)
        capsule(
            station,
            f"user_upper_arm_{side}",
            0.045,
            (-0.1, 0.2 * s, 0.95, -0.06, 0.23 * s, 0.74),
            SHIRT,
        )
        capsule(
            station,
            f"user_forearm_{side}",
            0.04,
            (-0.05, 0.235 * s, 0.73, 0.2, 0.22 * s, 0.74),
            SKIN,
        )
    add(station, "wheelchair_footrest", BOX, (0.08, 0.18, 0.01), (0.43, 0.0, 0.08), CHAIR)
    capsule(station, "user_torso", 0.15, (-0.1, 0, 0.62, -0.12, 0, 0.98), SHIRT)
    add(station, "user_head", SPHERE, (0.1,), (-0.1, 0.0, 1.22), SKIN)
    # The table in front of the user.
    t = cfg.table
    cx = t.near + t.depth / 2
    add(
        station,
        "table_top",
        BOX,
        (t.depth / 2, t.width / 2, 0.015),
        (cx, 0.0, t.height - 0.015),
        WOOD,
    )
    for i, (lx, ly) in enumerate(
        (
            (t.near + 0.03, t.width / 2 - 0.03),
            (t.near + 0.03, -t.width / 2 + 0.03),
            (t.near + t.depth - 0.03, t.width / 2 - 0.03),
            (t.near + t.depth - 0.03, -t.width / 2 + 0.03),
        )
    ):
        add(
            station,
            f"table_leg_{i}",
            BOX,
            (0.02, 0.02, (t.height - 0.03) / 2),
            (lx, ly, (t.height - 0.03) / 2),
            WOOD,
        )


def _add_kitchen(spec: mujoco.MjSpec, cfg: SceneConfig) -> None:
    world = spec.worldbody
    room = cfg.room
    tex = spec.add_texture(name="floor_tex", type=mujoco.mjtTexture.mjTEXTURE_2D)
    tex.builtin = mujoco.mjtBuiltin.mjBUILTIN_CHECKER
    tex.rgb1, tex.rgb2 = (0.78, 0.74, 0.68), (0.70, 0.66, 0.60)
    tex.width, tex.height = 256, 256
    mat = spec.add_material(name="floor_mat", texrepeat=(8, 8), reflectance=0.0)
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "floor_tex"
    cx, cy = (room.xmin + room.xmax) / 2, (room.ymin + room.ymax) / 2
    hx, hy = (room.xmax - room.xmin) / 2, (room.ymax - room.ymin) / 2
    _static(
        world,
        "floor",
        mujoco.mjtGeom.mjGEOM_PLANE,
        (hx, hy, 0.05),
        (cx, cy, 0.0),
        (1, 1, 1, 1),
        conaffinity=OBJECT,
        material="floor_mat",
    )
    wall = (0.92, 0.92, 0.88, 1.0)
    _static(world, "wall_north", BOX, (hx, 0.05, 0.6), (cx, room.ymax + 0.05, 0.6), wall)
    _static(world, "wall_west", BOX, (0.05, hy, 0.6), (room.xmin - 0.05, cy, 0.6), wall)
    c = cfg.counter
    _static(
        world,
        "counter",
        BOX,
        (c.length / 2, c.depth / 2, (c.height - 0.04) / 2),
        (c.x, c.y, (c.height - 0.04) / 2),
        (0.85, 0.85, 0.82, 1.0),
    )
    _static(
        world,
        "counter_top",
        BOX,
        (c.length / 2 + 0.01, c.depth / 2 + 0.01, 0.02),
        (c.x, c.y, c.height - 0.02),
        (0.35, 0.33, 0.32, 1.0),
    )
    front = c.y - c.depth / 2
    for obj in cfg.objects:
        g = OBJECTS[obj.name]
        oy = front + g.radius - g.overhang
        body = world.add_body(name=obj.name, pos=(obj.x, oy, c.height + g.height / 2))
        body.add_freejoint(name=f"{obj.name}_free")
        _object_geoms(body, g)
    for i, (lx, ly) in enumerate(((0.5, 0.5), (3.5, -0.5))):
        light = world.add_light(name=f"ceiling_{i}", pos=(lx, ly, 3.5), dir=(0.0, 0.0, -1.0))
        light.diffuse = (0.55, 0.55, 0.55)
        light.castshadow = False
    spec.visual.headlight.ambient = (0.35, 0.35, 0.35)
    spec.visual.headlight.diffuse = (0.4, 0.4, 0.4)
    _add_overview_camera(world, cfg)


def _add_overview_camera(world: mujoco.MjsBody, cfg: SceneConfig) -> None:
    """A high camera at the south-west corner looking over the counter, robot and user."""
    c, u = cfg.counter, cfg.user
    target = np.array([(c.x + u.x) / 2, (c.y + u.y) / 2 - 0.3, 0.4])
    eye = target + np.array([-2.6, -4.2, 4.0])
    fwd = target - eye
    fwd /= np.linalg.norm(fwd)
    right = np.cross(fwd, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    cam = world.add_camera(name="overview", pos=eye.tolist())
    cam.alt.type = mujoco.mjtOrientation.mjORIENTATION_XYAXES
    cam.alt.xyaxes = [*right.tolist(), *up.tolist()]
    cam.fovy = 50.0


def _object_geoms(body: mujoco.MjsBody, g: ObjectGeometry) -> None:
    def geom(
        name: str,
        gtype: mujoco.mjtGeom,
        size: tuple[float, ...],
        pos: tuple[float, ...],
        mass: float,
        rgba: tuple[float, float, float, float] = g.rgba,
    ) -> None:
        geom_ = body.add_geom(name=name, type=gtype, rgba=rgba)
        geom_.size[: len(size)] = size
        geom_.pos = pos
        geom_.mass = mass
        geom_.contype, geom_.conaffinity = OBJECT, STATIC | OBJECT
        geom_.condim = 4
        geom_.friction = (0.8, 0.02, 0.001)

    h = g.height / 2
    if g.name == "plate":
        geom("plate", CYLINDER, (g.radius, h), (0, 0, 0), g.mass)
        geom(
            "plate_rim", CYLINDER, (g.radius * 0.7, h * 0.3), (0, 0, h), 0.001, (0.8, 0.8, 0.85, 1)
        )
    elif g.name == "cup":
        geom("cup", CYLINDER, (g.radius, h), (0, 0, 0), g.mass)
        geom("cup_handle", BOX, (0.012, 0.006, 0.03), (0, -g.radius - 0.01, 0.005), 0.005)
        geom(
            "cup_coffee",
            CYLINDER,
            (g.radius * 0.85, 0.002),
            (0, 0, h),
            0.001,
            (0.25, 0.15, 0.08, 1),
        )
    else:
        geom("bowl", CYLINDER, (g.radius, h), (0, 0, 0), g.mass)
        geom("bowl_base", CYLINDER, (g.radius * 0.7, 0.006), (0, 0, -h + 0.006), 0.01)
        geom("bowl_soup", CYLINDER, (g.radius * 0.85, 0.002), (0, 0, h), 0.001, (0.9, 0.75, 0.3, 1))


# --------------------------------------------------------------------------------------------
# Building


@cache
def _robot_text() -> str:
    return _patched_urdf(urdf_path())


def build_spec(config: SceneConfig) -> mujoco.MjSpec:
    """The whole scene as an MjSpec (not compiled): the robot, the kitchen and the user."""
    spec = mujoco.MjSpec.from_string(_robot_text())
    spec.modelname = f"stretch_kitchen_{config.name}"
    spec.option.timestep = config.timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
    # Objects at rest sleep (no contacts computed for them: the sim runs about twice as
    # fast); the robot never does, and a grasp weld wakes the object it ties to the gripper.
    spec.option.enableflags |= int(mujoco.mjtEnableBit.mjENBL_SLEEP)
    spec.option.sleep_tolerance = 1e-3
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 960
    spec.visual.quality.shadowsize = 0
    spec.stat.center = (2.0, 0.0, 0.6)
    spec.stat.extent = 4.0
    _add_robot(spec)
    spec.body("base_link").sleep = mujoco.mjtSleepPolicy.mjSLEEP_NEVER
    _add_kitchen(spec, config)
    _add_user_station(spec, config)
    for obj in config.objects:
        w = spec.add_equality(name=f"grasp_{obj.name}", type=mujoco.mjtEq.mjEQ_WELD)
        w.objtype = mujoco.mjtObj.mjOBJ_BODY
        w.name1, w.name2 = "link_grasp_center", obj.name
        w.active = False
        w.solref = (0.01, 1.0)
    # base_link stays at the world origin so the planar joints are world x, y and yaw: the
    # home pose is set in qpos by whoever resets the data (see stretch_pref.sim.world).
    return spec


@cache
def _compiled(config_json: str) -> tuple[mujoco.MjModel, SceneInfo]:
    config = SceneConfig.model_validate_json(config_json)
    model = build_spec(config).compile()
    return model, _scene_info(model, config)


def build_scene(config: SceneConfig | str | None = None) -> Scene:
    """A compiled scene; compiled once per config per process, each call gets its own copy."""
    cfg = scene_config(config)
    model, info = _compiled(cfg.model_dump_json())
    # The model is copied (the task writes weld poses into it); the info is shared, read-only.
    return Scene(model=copy.copy(model), info=info)


def _ids(model: mujoco.MjModel, prefix: tuple[str, ...]) -> np.ndarray:
    return np.array(
        [i for i in range(model.ngeom) if (model.geom(i).name or "").startswith(prefix)], dtype=int
    )


def _scene_info(model: mujoco.MjModel, cfg: SceneConfig) -> SceneInfo:
    base = model.body("base_link").id
    robot_bodies = set()
    for b in range(model.nbody):
        root = b
        while root != 0 and root != base:
            root = int(model.body_parentid[root])
        if root == base:
            robot_bodies.add(b)
    robot_geoms = np.array(
        [
            g
            for g in range(model.ngeom)
            if int(model.geom_bodyid[g]) in robot_bodies and model.geom_contype[g]
        ],
        dtype=int,
    )
    # Base footprint: the collision mesh of base_link seen from above, in the base frame.
    mesh = model.mesh("base_link_collision").id
    g = next(
        i
        for i in range(model.ngeom)
        if model.geom_dataid[i] == mesh and model.geom_type[i] == mujoco.mjtGeom.mjGEOM_MESH
    )
    adr, n = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
    verts = model.mesh_vert[adr : adr + n].astype(float)
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, model.geom_quat[g])
    local = verts @ rot.reshape(3, 3).T + model.geom_pos[g]
    footprint = convex_hull(local[:, :2])
    joints = [model.joint(i).name for i in range(model.njnt)]
    info = SceneInfo(
        config=cfg,
        base_body=base,
        grasp_site=model.site("grasp_center").id,
        robot_geoms=robot_geoms,
        user_geoms=_ids(model, ("user_", "wheelchair_")),
        furniture_geoms=_ids(model, ("table_", "counter", "wall_")),
        object_bodies={o.name: model.body(o.name).id for o in cfg.objects},
        object_geoms={
            o.name: np.array(
                [i for i in range(model.ngeom) if model.geom_bodyid[i] == model.body(o.name).id]
            )
            for o in cfg.objects
        },
        welds={o.name: model.equality(f"grasp_{o.name}").id for o in cfg.objects},
        actuators={name: model.actuator(name).id for name in ACTUATORS},
        joint_qpos={j: int(model.joint(j).qposadr[0]) for j in joints},
        joint_dof={j: int(model.joint(j).dofadr[0]) for j in joints},
        arm_tendon=model.tendon("arm_extension").id,
        footprint=footprint,
        table_height=cfg.table.height,
        counter_height=cfg.counter.height,
    )
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    site = data.site_xpos[info.grasp_site]
    info.grasp_base_xy0 = (float(site[0]), float(site[1]))  # base at the origin, yaw 0
    info.grasp_z_offset = float(site[2] - data.qpos[info.joint_qpos["joint_lift"]])
    info.user_polygons = [geom_footprint(model, data, int(i)) for i in info.user_geoms]
    info.user_outline = Outline(info.user_polygons)
    u = cfg.user
    t = cfg.table
    info.table_polygon = rectangle(
        *transform(np.array([[t.near + t.depth / 2, 0.0]]), u.x, u.y, u.yaw)[0],
        t.depth / 2,
        t.width / 2,
        u.yaw,
    )
    c = cfg.counter
    info.counter_polygon = rectangle(c.x, c.y, c.length / 2 + 0.01, c.depth / 2 + 0.01)
    return info


def geom_footprint(model: mujoco.MjModel, data: mujoco.MjData, gid: int) -> Array:
    """Plan-view convex polygon of a primitive geom, from its pose in ``data``."""
    gtype = int(model.geom_type[gid])
    size = model.geom_size[gid]
    pos = data.geom_xpos[gid]
    rot = data.geom_xmat[gid].reshape(3, 3)
    # A circumscribed 16-gon stands for a circle: never smaller, at most 2% larger.
    ring = np.linspace(0, 2 * math.pi, 16, endpoint=False)
    inflate_r = 1.0 / math.cos(math.pi / 16)
    if gtype == int(BOX):
        corners = (
            np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * size
        )
        pts = corners @ rot.T + pos
    elif gtype == int(SPHERE):
        r = size[0] * inflate_r
        pts = np.stack(
            [pos[0] + r * np.cos(ring), pos[1] + r * np.sin(ring), np.zeros_like(ring)], 1
        )
    elif gtype in (int(CAPSULE), int(CYLINDER)):
        r, h = size[0] * inflate_r, size[1]
        axis = rot[:, 2]
        ends = [pos - h * axis, pos + h * axis]
        pts_list = []
        for e in ends:
            if gtype == int(CAPSULE):
                pts_list.append(
                    np.stack(
                        [e[0] + r * np.cos(ring), e[1] + r * np.sin(ring), np.zeros_like(ring)], 1
                    )
                )
            else:  # the rim circle of the cylinder's cap, in the cap's plane
                u_ax, v_ax = rot[:, 0], rot[:, 1]
                pts_list.append(
                    e + r * (np.cos(ring)[:, None] * u_ax + np.sin(ring)[:, None] * v_ax)
                )
        pts = np.concatenate(pts_list)
    else:
        raise ValueError(f"geom {model.geom(gid).name}: no footprint for type {gtype}")
    return convex_hull(pts[:, :2])


__all__ = [
    "ACTUATORS",
    "ARM_JOINTS",
    "ARM_MAX",
    "FINGER_OPEN",
    "OBJECTS",
    "ObjectGeometry",
    "Scene",
    "SceneConfig",
    "SceneInfo",
    "build_scene",
    "build_spec",
    "geom_footprint",
    "preset_names",
    "scene_config",
    "urdf_path",
]
