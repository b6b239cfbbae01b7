"""The meal-preparation task: seven phases as a pure state machine over the World.

Each phase is a queue of steps (drive a path, approach the user, move joints, weld or
release the object); one ``tick`` per control period advances the current step and sends
commands. The levels in force are read on every tick, so a change of speed, standoff or
notification level takes effect at once: speed caps the very next command, a new standoff
moves the approach line (and, if the robot already stopped to place, makes it pull the arm
in and realign), a new notification level decides the very next announcement. Every base
command passes the safety envelope, which looks at the measured gap to the user.

Navigation: a visibility-graph planner gets the base to a staging pose in free space,
keeping the standoff in force from the user all the way (and the carried object clear of
everything); the last metres to the counter and to the user are driven along straight
lines, so the robot never turns in place near either. The Stretch's arm reaches out to its
right, so at the counter and at the user the base stands side-on; the stop beside the user
is solved from the same footprint gap the observer measures, clear of the user's table.

A policy whose standoff flips with the robot's own motion (say, closer whenever the arm is
out) could keep it shuttling; after MAX_STANDOFF_CHANGES changes near the user the largest
standoff seen holds, so the task always ends, never closer than asked.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from stretch_pref.contracts.runtime import Notification
from stretch_pref.sim.envelope import Limits, SafetyEnvelope, default_envelope
from stretch_pref.sim.geometry import (
    Array,
    convex_hull,
    polygon_distance,
    rot2,
    transform,
    wrap_angle,
)
from stretch_pref.sim.observe import Gap, Observer, user_outline
from stretch_pref.sim.planner import Planner, PlanningError
from stretch_pref.sim.scene import FINGER_OPEN, OBJECTS, ObjectGeometry
from stretch_pref.sim.world import STOW, World

PHASES = (
    "navigate_to_counter",
    "grasp_object",
    "transport_object",
    "approach_user",
    "place_object",
    "retreat",
    "return_home",
)

PHASE_TEXT = {
    "navigate_to_counter": "I'm going to the counter to get the {obj}.",
    "grasp_object": "I'm picking up the {obj}.",
    "transport_object": "I have the {obj}. I'm bringing it over to you.",
    "approach_user": "I'm coming up to your table now.",
    "place_object": "I'm putting the {obj} on your table.",
    "retreat": "The {obj} is on your table. I'm backing away.",
    "return_home": "I'm going back to my spot.",
}

# Motion tuning (not interaction parameters: these shape motion within the limits).
BASE_ACCEL = 0.6  # m/s^2, >= the envelope's braking deceleration
TURN_ACCEL = 2.0  # rad/s^2
JOINT_ACCEL = 0.4  # m/s^2 for lift and arm
WRIST_RATE = 1.2  # rad/s
GRIPPER_RATE = 1.0  # rad/s
HEAD_RATE = 1.0  # rad/s
HEADING_GAIN = 2.5
CROSS_TRACK_GAIN = 2.5
ARRIVE_TOL = 0.005  # m along the path
ALIGN_TOL = 0.02  # rad before driving a segment
EXT_AT_COUNTER = 0.15  # arm extension used to reach an object on the counter
EXT_LIMIT = 0.515  # most extension used to place
PLACE_MARGIN = 0.02  # object edge to table edge, at least
LIFT_CLEAR = 0.05  # lift an object this far off its support before moving it sideways
CARRY_ABOVE_TABLE = 0.06  # object bottom above the table top while driving to the user
REALIGN_TOL = 0.05  # gap error that makes the robot realign before placing
STAGE_MARGIN = 0.10  # clearance kept around the disc the robot sweeps when it turns
PLANNING_MARGIN = 0.08
TIME_LIMIT_S = 900.0
TABLE_CLEARANCE = 0.03  # the base footprint keeps this far from the user's table (its legs)
STANDOFF_MARGIN = 0.03  # paths keep this beyond the standoff from the user
MAX_STANDOFF_CHANGES = 3  # near the user; then the largest standoff seen holds
PLAN_SLACK = 0.03  # placement room kept when choosing the stop, for the base's stopping error


def _bisect(
    ok: Callable[[float], bool], lo: float = 0.0, hi: float = 4.0, iters: int = 24
) -> float:
    """Smallest c in [lo, hi] with ok(c), for ok monotonic in c (hi if none)."""
    if ok(lo):
        return lo
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        if ok(mid):
            hi = mid
        else:
            lo = mid
    return hi


class TaskFailed(RuntimeError):
    """The task cannot go on (no path, a joint that does not get there, no place to put it)."""


@dataclass(frozen=True)
class Line:
    """A straight final approach: stop pose, motion direction, heading, driven in reverse?"""

    stop: Array
    direction: Array
    heading: float
    reverse: bool
    gap: float = math.nan  # the gap to the user at the stop (the standoff, or more)

    def stage(self, distance: float) -> Array:
        return self.stop - distance * self.direction


@dataclass(frozen=True)
class PlaceSpot:
    """How to set the object down: arm extension, its distance to the user, release height."""

    ext: float
    distance: float
    release_above: float  # object bottom above the table top when let go


@dataclass
class Ctx:
    """What a step sees: the world, measurements of this tick, the limits in force."""

    world: World
    observer: Observer
    envelope: SafetyEnvelope
    limits: Limits
    gap: Gap
    dt: float
    task: TaskController


class Step:
    """One thing the robot does; ``motion`` names it for a before-motion announcement."""

    motion: str | None = None
    timeout_s: float = 300.0

    def start(self, ctx: Ctx) -> None:
        """Called once, on the tick the step becomes current."""

    def update(self, ctx: Ctx) -> bool:
        """Advance one tick; True when done."""
        raise NotImplementedError

    def resume(self, ctx: Ctx) -> None:
        """Called when the task carries on after a stop, with the robot where it is now."""


# ----------------------------------------------------------------------------------------------
# Joint motion


@dataclass
class _Profile:
    """A rate- and acceleration-limited setpoint for a position servo."""

    position: float
    velocity: float = 0.0

    def advance(self, target: float, vmax: float, accel: float, dt: float) -> float:
        err = target - self.position
        want = math.copysign(min(vmax, math.sqrt(2.0 * accel * abs(err))), err)
        dv = max(-accel * dt, min(accel * dt, want - self.velocity))
        self.velocity += dv
        if abs(self.velocity) > vmax:
            self.velocity = math.copysign(vmax, self.velocity)
        step = self.velocity * dt
        if abs(step) >= abs(err):
            self.position, self.velocity = target, 0.0
        else:
            self.position += step
        return self.position


class Joints(Step):
    """Move some of lift, arm, wrist, gripper, head to targets (lift and arm at level speed)."""

    def __init__(self, targets: dict[str, float], motion: str | None, tol: float = 0.006) -> None:
        self.targets = targets
        self.motion = motion
        self.tol = tol

    def start(self, ctx: Ctx) -> None:
        ctx.task.hold_base()

    def update(self, ctx: Ctx) -> bool:
        t = ctx.task
        done = True
        for name, goal in self.targets.items():
            prof = t.profiles[name]
            if name == "lift":
                vmax, acc = ctx.limits.lift_speed, JOINT_ACCEL
            elif name == "arm":
                vmax, acc = ctx.limits.arm_speed, JOINT_ACCEL
            elif name == "gripper":
                vmax, acc = GRIPPER_RATE, 8.0
            elif name.startswith("head"):
                vmax, acc = HEAD_RATE, 8.0
            else:
                vmax, acc = WRIST_RATE, 8.0
            ctx.world.set_target(name, prof.advance(goal, vmax, acc, ctx.dt))
            measured = t.measured_joint(name)
            tol = self.tol if name in ("lift", "arm") else 0.04
            if name == "gripper" and t.world.attached is None and goal < FINGER_OPEN - 0.1:
                tol = 0.08  # fingers stop on the object's surface
            if prof.position != goal or abs(measured - goal) > tol:
                done = False
        return done


class Attach(Step):
    def __init__(self, name: str) -> None:
        self.name = name

    def update(self, ctx: Ctx) -> bool:
        ctx.world.attach(self.name)
        return True


class Release(Step):
    def update(self, ctx: Ctx) -> bool:
        ctx.world.detach()
        ctx.task.released = True
        return True


class Call(Step):
    """Run a function once (to plan the next steps with what the robot knows now)."""

    def __init__(self, fn: Callable[[Ctx], None]) -> None:
        self.fn = fn

    def update(self, ctx: Ctx) -> bool:
        self.fn(ctx)
        return True


# ----------------------------------------------------------------------------------------------
# Base motion


def _track(
    ctx: Ctx,
    origin: Array,
    direction: Array,
    reverse: bool,
    remaining: float,
    vmax_extra: float = math.inf,
) -> None:
    """Drive along the line through ``origin`` with ``direction``, stopping ``remaining`` ahead."""
    x, y, yaw = ctx.world.base_pose()
    p = np.array([x, y])
    motion_heading = yaw + (math.pi if reverse else 0.0)
    seg = math.atan2(direction[1], direction[0])
    rel = p - origin
    cross = float(direction[0] * rel[1] - direction[1] * rel[0])  # left of the line: > 0
    want = seg - math.atan(CROSS_TRACK_GAIN * cross)
    w = HEADING_GAIN * wrap_angle(want - motion_heading)
    v = min(
        ctx.limits.base_speed, vmax_extra, math.sqrt(2.0 * BASE_ACCEL * 0.8 * max(remaining, 0.0))
    )
    if remaining > ARRIVE_TOL:
        v = max(v, 0.01)
    ctx.task.drive(-v if reverse else v, w)


def _turn(ctx: Ctx, heading: float) -> bool:
    """Turn in place toward ``heading``; True once aligned and still."""
    _, _, yaw = ctx.world.base_pose()
    err = wrap_angle(heading - yaw)
    _, _, wz = ctx.world.base_velocity()
    if abs(err) < ALIGN_TOL and abs(wz) < 0.05:
        ctx.task.drive(0.0, 0.0)
        return True
    rate = math.copysign(
        min(ctx.limits.base_turn_rate, math.sqrt(2.0 * TURN_ACCEL * 0.8 * abs(err))), err
    )
    ctx.task.drive(0.0, rate if abs(err) > 0.005 else 0.0)
    return False


class Drive(Step):
    """Follow waypoints: turn toward each segment, drive it straight, stop, turn at the end."""

    def __init__(
        self,
        waypoints: list[Array],
        final_heading: float | None,
        motion: str,
        reverse: bool = False,
    ) -> None:
        self.points = [np.asarray(w, dtype=float) for w in waypoints]
        self.final_heading = final_heading
        self.motion = motion
        self.reverse = reverse
        self.index = 1
        self.turning = True

    def start(self, ctx: Ctx) -> None:
        x, y, _ = ctx.world.base_pose()
        self.points[0] = np.array([x, y])
        # Drop waypoints that are already (almost) where the robot stands.
        pts = [self.points[0]]
        for q in self.points[1:]:
            if np.linalg.norm(q - pts[-1]) > 0.02:
                pts.append(q)
        self.points = pts
        self.index = 1
        self.turning = True

    def resume(self, ctx: Ctx) -> None:
        # Head for the same waypoint from wherever the stop left the base.
        x, y, _ = ctx.world.base_pose()
        if self.index < len(self.points):
            self.points[self.index - 1] = np.array([x, y])
        self.turning = True

    def update(self, ctx: Ctx) -> bool:
        if self.index >= len(self.points):
            return self.final_heading is None or _turn(ctx, self.final_heading)
        a, b = self.points[self.index - 1], self.points[self.index]
        d = b - a
        length = float(np.linalg.norm(d))
        u = d / length
        heading = math.atan2(u[1], u[0]) + (math.pi if self.reverse else 0.0)
        if self.turning:
            if _turn(ctx, heading):
                self.turning = False
            return False
        x, y, _ = ctx.world.base_pose()
        remaining = length - float((np.array([x, y]) - a) @ u)
        if remaining <= ARRIVE_TOL:
            ctx.task.drive(0.0, 0.0)
            if ctx.world.base_speed() < 0.01:
                self.index += 1
                self.turning = True
            return False
        _track(ctx, a, u, self.reverse, remaining)
        return False


class ApproachUser(Step):
    """Come along the approach line and stop where the gap equals the standoff in force.

    The stop pose follows the standoff on every tick; when the line moves sideways by more
    than the remaining distance can absorb, the robot backs up along it first.
    """

    motion = "base"
    timeout_s = 400.0

    def __init__(self) -> None:
        self.backing = False

    def update(self, ctx: Ctx) -> bool:
        t = ctx.task
        line = t.user_line(t.effective_standoff())
        x, y, yaw = ctx.world.base_pose()
        p = np.array([x, y])
        rel = p - line.stop
        u = line.direction
        cross = float(u[0] * rel[1] - u[1] * rel[0])
        remaining = float(-(rel @ u))
        need = 2.5 * abs(cross) + 0.15
        if not self.backing and abs(cross) > 0.03 and remaining < need:
            self.backing = True
        if self.backing:
            if remaining >= need + 0.3:
                self.backing = False
            else:
                # Back up along the line (steering onto it), away from the stop.
                _track(ctx, line.stop, -u, not line.reverse, need + 0.35 - remaining)
                return False
        heading_err = abs(wrap_angle(line.heading - yaw))
        if remaining <= ARRIVE_TOL and abs(cross) < 0.02:
            if heading_err > ALIGN_TOL:
                return _turn(ctx, line.heading)
            t.drive(0.0, 0.0)
            return ctx.world.base_speed() < 0.005
        if ctx.gap.gap <= t.effective_standoff() and ctx.gap.closing_speed > 0:
            t.drive(0.0, 0.0)  # closed-loop stop on the measured gap
            return ctx.world.base_speed() < 0.005 and abs(cross) < 0.03
        _track(ctx, line.stop, u, line.reverse, remaining)
        return False


# ----------------------------------------------------------------------------------------------
# The controller


@dataclass
class PhaseRecord:
    phase: str
    start: float
    end: float | None = None


@dataclass
class TaskController:
    """Runs the seven phases for one object; ``tick`` once per control period."""

    world: World
    object_name: str
    envelope: SafetyEnvelope = field(default_factory=default_envelope)
    observer: Observer | None = None
    time_limit_s: float = TIME_LIMIT_S

    def __post_init__(self) -> None:
        info = self.world.info
        if self.object_name not in info.object_bodies:
            raise TaskFailed(
                f"no {self.object_name} in this scene (it has {', '.join(info.object_bodies)})"
            )
        self.observer = self.observer or Observer(self.world)
        self.geom: ObjectGeometry = OBJECTS[self.object_name]
        self.limits: Limits = self.envelope.limits(None)
        self.phase: str | None = None
        self.phase_index = -1
        self.steps: list[Step] = []
        self.step: Step | None = None
        self.step_time = 0.0
        self.pause_left = 0.0
        self.done = False
        self.failed: str | None = None
        self.released = False
        self.notifications: list[Notification] = []
        self.records: list[PhaseRecord] = []
        self.paused: str | None = None
        self._stow: list[Joints] = []
        self._unstow: dict[str, float] | None = None
        self._t0 = self.world.time
        self._v = 0.0
        self._w = 0.0
        self._started = False
        self._next_periodic: float | None = None
        self.standoff_changes = 0
        self._standoff_last: float | None = None
        self._standoff_max = 0.0
        self._realigning = False
        self._near_notice = False
        self.profiles = {name: _Profile(self.world.target(name)) for name in STOW}
        self._setup_geometry()

    # ------------------------------------------------------------------------------------------
    # Geometry of this scene

    def _setup_geometry(self) -> None:
        info = self.world.info
        cfg = info.config
        self._site0 = np.array(info.grasp_base_xy0)
        station = convex_hull(np.concatenate([*info.user_polygons, info.table_polygon]))
        self._user_set = user_outline(info)
        self._foot_lo, self._foot_hi = info.footprint.min(axis=0), info.footprint.max(axis=0)
        # Obstacles: the counter, the user's station (with the table, for the carried object),
        # and the user with the wheelchair alone (kept the standoff away, see _keep_off).
        self.planner = Planner(
            [info.counter_polygon, station, convex_hull(np.concatenate(info.user_polygons))],
            (cfg.room.xmin, cfg.room.xmax, cfg.room.ymin, cfg.room.ymax),
        )
        foot = info.footprint
        self.stow_radius = float(np.linalg.norm(foot, axis=1).max()) + 0.02
        reach = float(np.linalg.norm(self._site0)) + self.geom.grasp_offset + self.geom.radius
        self.carry_radius = max(self.stow_radius, reach + 0.02)
        self._side = cfg.approach
        # The user's table in the world, and the part of it an object may be set on.
        t, u = cfg.table, cfg.user
        centre = transform(np.array([[t.near + t.depth / 2, 0.0]]), u.x, u.y, u.yaw)[0]
        self._table_centre = centre
        self._table_yaw = u.yaw
        self._table_half = np.array([t.depth / 2, t.width / 2])
        self._ext_grid = np.arange(0.0, EXT_LIMIT + 1e-9, 0.005)
        self._gripper_below = self._lowest_gripper_point()
        self._user_xy = np.array([u.x, u.y])
        self._user_line = lru_cache(maxsize=64)(self._solve_user_line)
        self._counter: Line | None = None

    def _base_to_world(self, origin: Array, heading: float, pts_b: Array) -> Array:
        return transform(np.atleast_2d(pts_b), float(origin[0]), float(origin[1]), heading)

    def object_base_xy(self, ext: float) -> Array:
        """Where the held object's centre sits in the base frame at arm extension ``ext``."""
        return self._site0 + np.array([0.0, -(ext + self.geom.grasp_offset)])

    def counter_line(self) -> Line:
        """Park side-on at the counter with the object in reach, arriving along its front.

        Computed from where the object is when the robot sets off, then kept: the way out
        with the object is the way in.
        """
        if self._counter is None:
            heading = math.pi  # the right side (the arm) faces the counter, to the north
            obj = self.world.object_position(self.object_name)
            origin = obj[:2] - rot2(heading) @ self.object_base_xy(EXT_AT_COUNTER)
            direction = np.array([math.cos(heading), math.sin(heading)])
            self._counter = Line(origin, direction, heading, reverse=False)
        return self._counter

    def _gap_at(self, origin: Array, heading: float) -> float:
        """The gap the observer would measure with the base at (origin, heading)."""
        x, y = float(origin[0]), float(origin[1])
        return self._user_set.gap_to_rectangle(x, y, heading, self._foot_lo, self._foot_hi)[0]

    def _solve_user_line(self, standoff: float) -> Line:
        """The approach line and stop pose for ``standoff``.

        The base stands side-on to the user (its arm faces them), ``standoff`` away from the
        user with the wheelchair, at least TABLE_CLEARANCE clear of their table, and where the
        arm can set the object on the table. Candidate stops along the side are tried every
        2 cm; the one closest to the standoff wins, then the one that puts the object nearest
        the user. If the table keeps the base from coming as close as asked, the stop is
        farther, never nearer: ``Line.gap`` says what it will be.
        """
        cfg = self.world.info.config
        u = cfg.user
        side = self._side
        # Heading at the stop (user frame), motion along the line, outward normal.
        if side == "front":
            h_u, reverse, normal_u = -math.pi / 2, False, np.array([1.0, 0.0])
        elif side == "left":
            h_u, reverse, normal_u = 0.0, True, np.array([0.0, 1.0])
        else:
            h_u, reverse, normal_u = math.pi, False, np.array([0.0, -1.0])
        heading = wrap_angle(u.yaw + h_u)
        fwd = np.array([math.cos(heading), math.sin(heading)])
        direction = -fwd if reverse else fwd
        normal = rot2(u.yaw) @ normal_u
        t = cfg.table
        centre = transform(np.array([[t.near + t.depth / 2, 0.0]]), u.x, u.y, u.yaw)[0]
        half = t.width / 2 if side == "front" else t.depth / 2
        # Along-line positions: the grasp centre's line sweeps across the table.
        s0 = float((centre - self._user_xy) @ fwd) - float(self._site0[0])
        best: tuple[tuple[float, float], Line] | None = None
        for ds in np.arange(-half, half + 1e-9, 0.02):
            along = (s0 + float(ds)) * fwd

            def origin(c: float, along: Array = along) -> Array:
                return self._user_xy + c * normal + along

            c_gap = _bisect(lambda c, o=origin: self._gap_at(o(c), heading) >= standoff)
            c_tab = _bisect(
                lambda c, o=origin: self._table_clearance(o(c), heading) >= TABLE_CLEARANCE
            )
            stop = origin(max(c_gap, c_tab))
            gap = self._gap_at(stop, heading)
            spot = self._place_spot(stop, heading, slack=PLAN_SLACK)
            if spot is None:
                continue
            score = (round(gap - standoff, 3), spot.distance)
            if best is None or score < best[0]:
                best = (score, Line(stop, direction, heading, reverse, gap))
        if best is None:
            raise TaskFailed(
                f"no stop beside the user's table leaves {standoff:.2f} m and reaches the table"
            )
        return best[1]

    def _table_clearance(self, origin: Array, heading: float) -> float:
        foot = self._base_to_world(origin, heading, self.world.info.footprint)
        return polygon_distance(foot, self.world.info.table_polygon)[0]

    def _place_spot(self, origin: Array, heading: float, slack: float = 0.0) -> PlaceSpot | None:
        """Where and how to set the object down on the table from this base pose.

        Side-grasped objects go as near the user as fits on the table within reach. A plate
        held by its rim goes down with the rim just past the table's edge, as it came off the
        counter, so the finger under the rim never meets the table; when the base stands too
        close for that, the plate is let go just above the table, the finger clear of it.
        ``slack`` asks for that much more room (planning keeps some for stopping error).
        """
        g = self.geom
        ext = self._ext_grid
        grip_b = np.stack([np.full_like(ext, self._site0[0]), self._site0[1] - ext], axis=1)
        obj_b = grip_b - np.array([0.0, g.grasp_offset])
        obj = self._base_to_world(origin, heading, obj_b)
        depth = self._table_frame_depth(obj)
        if g.overhang > 0:
            grip = self._base_to_world(origin, heading, grip_b)
            rim = (depth >= g.radius - g.overhang + slack) & (
                self._table_frame_depth(grip) <= -0.015 - slack
            )
            if rim.any():
                i = int(np.flatnonzero(rim)[-1])  # the farthest such reach: deepest on the table
                return PlaceSpot(float(ext[i]), float(np.linalg.norm(obj[i] - self._user_xy)), 0.0)
        ok = depth >= g.radius + PLACE_MARGIN + slack
        if not ok.any():
            return None
        dist = np.linalg.norm(obj - self._user_xy, axis=1)
        i = int(np.argmin(np.where(ok, dist, np.inf)))
        # Let go high enough that no part of the gripper reaches the table top.
        above = max(0.004, self._gripper_below - g.grasp_height + 0.012)
        return PlaceSpot(float(ext[i]), float(dist[i]), above)

    def _lowest_gripper_point(self) -> float:
        """How far the gripper reaches below the grasp centre, holding this object (kinematics)."""
        import mujoco

        m = self.world.model
        d = mujoco.MjData(m)
        q = self.world.info.joint_qpos
        d.qpos[q["joint_lift"]] = 0.6
        d.qpos[q["joint_wrist_roll"]] = self.geom.wrist_roll
        d.qpos[q["joint_gripper_finger_left"]] = self.geom.finger_angle
        d.qpos[q["joint_gripper_finger_right"]] = self.geom.finger_angle
        mujoco.mj_kinematics(m, d)
        wrist = m.body("link_wrist_yaw").id
        lowest = math.inf
        for gid in self.world.info.robot_geoms:
            b = int(m.geom_bodyid[gid])
            while b not in (0, wrist):
                b = int(m.body_parentid[b])
            if b != wrist:
                continue
            centre, half = m.geom_aabb[gid][:3], m.geom_aabb[gid][3:]
            corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
            local = centre + corners * half
            world = local @ d.geom_xmat[gid].reshape(3, 3).T + d.geom_xpos[gid]
            lowest = min(lowest, float(world[:, 2].min()))
        return float(d.site_xpos[self.world.info.grasp_site][2] - lowest)

    def _table_frame_depth(self, pts: Array) -> Array:
        """Signed depth of points inside the table top, plan view (negative: outside)."""
        local = (pts - self._table_centre) @ rot2(self._table_yaw)
        return np.minimum(
            self._table_half[0] - np.abs(local[:, 0]), self._table_half[1] - np.abs(local[:, 1])
        )

    def user_line(self, standoff: float) -> Line:
        return self._user_line(round(float(standoff), 4))

    def _keep_off(self, radius: float) -> list[float]:
        """Per-obstacle growth for the planner: the disc's radius, and around the user (with
        the wheelchair) enough that the base footprint stays the standoff in force away."""
        standoff = self.limits.standoff
        return [radius, radius, self.stow_radius + standoff + STANDOFF_MARGIN]

    def _plan(self, start: Array, goal: Array, radius: float) -> list[Array]:
        return self.planner.plan(start, goal, radius, self._keep_off(radius))

    def _stage_distance(self, line: Line, radius: float) -> float:
        """Shortest run-up (>= 1.2 m) whose start leaves room to turn with ``radius`` and keeps
        the standoff from the user while turning."""
        for d in np.arange(1.2, 4.01, 0.1):
            p = line.stage(float(d))
            extra = self._keep_off(radius + STAGE_MARGIN)
            extra[2] -= STANDOFF_MARGIN  # the turn itself is planned, not a path corner
            if self.planner.clearance(p, extra) >= 0.0:
                return float(d)
        raise TaskFailed("no room to line up for the final approach")

    # ------------------------------------------------------------------------------------------
    # Commands (every base command passes the envelope)

    def measured_joint(self, name: str) -> float:
        w = self.world
        if name == "lift":
            return w.lift()
        if name == "arm":
            return w.arm_extension()
        if name == "gripper":
            return w.joint("joint_gripper_finger_left")
        return w.joint(f"joint_{name}")

    def hold_base(self) -> None:
        self.drive(0.0, 0.0)

    def drive(self, v: float, w: float) -> None:
        """Send a base command through the safety envelope and acceleration limits."""
        env, lim, gap = self.envelope, self.limits, self._gap
        vmax = env.base_speed_cap(lim, gap.gap)
        if (
            abs(v) > vmax
            and gap.gap < env.env.near_user_m
            and lim.base_speed > vmax
            and not self._near_notice
        ):
            self._near_notice = True
            # Informational, so only for a user who asked to hear about every motion.
            self._say("safety", "I'm close to you now, so I'm slowing down.", when="before_motion")
        v = max(-vmax, min(vmax, v))
        wmax = env.turn_rate_cap(
            lim, gap.gap, self.observer.footprint_radius if self.observer else 0.35
        )
        w = max(-wmax, min(wmax, w))
        # Closing speed of the footprint's nearest point: never faster than it can brake
        # before min_standoff, never at all once there.
        x, y, yaw = self.world.base_pose()
        n = gap.user_point - gap.robot_point
        norm = float(np.linalg.norm(n))
        if norm > 1e-9:
            n = n / norm
            r = gap.robot_point - np.array([x, y])
            vp = np.array([v * math.cos(yaw) - w * r[1], v * math.sin(yaw) + w * r[0]])
            closing = float(vp @ n)
            cap = env.closing_speed_cap(gap.gap)
            if closing > cap:
                scale = cap / closing
                v, w = v * scale, w * scale
        dv = BASE_ACCEL * self.world.dt
        dw = TURN_ACCEL * self.world.dt
        self._v = max(self._v - dv, min(self._v + dv, v))
        self._w = max(self._w - dw, min(self._w + dw, w))
        # The envelope's caps also bound what the ramp holds over from the last tick.
        self._v = max(-vmax, min(vmax, self._v))
        self._w = max(-wmax, min(wmax, self._w))
        self.world.command_base(self._v, self._w)

    # ------------------------------------------------------------------------------------------
    # Levels and announcements

    def set_levels(self, levels: dict[str, str] | None) -> Limits:
        """Levels in force from now on (resolved and clamped by the envelope)."""
        self.limits = self.envelope.limits(levels)
        return self.limits

    def _say(self, reason: str, text: str, when: str | None = None) -> bool:
        """Announce ``text`` if the notification level in force asks for events of kind
        ``when`` (default: the reason itself); safety notices without ``when`` always go."""
        gate = when or reason
        if gate != "safety" and not self.limits.notifies(gate):
            return False
        self.notifications.append(
            Notification(
                stamp=self.world.time,
                text=text,
                phase=self.phase,
                reason=reason,  # type: ignore[arg-type]
                level=self.limits.levels.get("notification_frequency", ""),
            )
        )
        return True

    def drain_notifications(self) -> list[Notification]:
        out, self.notifications = self.notifications, []
        return out

    # ------------------------------------------------------------------------------------------
    # Phases

    def _phase_steps(self, phase: str) -> list[Step]:
        obj = self.object_name
        g = self.geom
        info = self.world.info
        if phase == "navigate_to_counter":
            return [Call(self._plan_to_counter)]
        if phase == "grasp_object":
            pos = self.world.object_position(obj)
            bottom = pos[2] - g.height / 2
            lift_grasp = bottom + g.grasp_height - info.grasp_z_offset
            return [
                Joints(
                    {
                        "wrist_yaw": 0.0,
                        "wrist_pitch": 0.0,
                        "wrist_roll": g.wrist_roll,
                        "gripper": FINGER_OPEN,
                        "head_pan": -math.pi / 2,
                        "head_tilt": -0.7,
                    },
                    "wrist",
                ),
                Joints({"lift": lift_grasp}, "lift"),
                Joints({"arm": EXT_AT_COUNTER}, "arm"),
                Joints({"gripper": g.finger_angle}, "gripper"),
                Attach(obj),
                Joints({"lift": lift_grasp + LIFT_CLEAR}, "lift"),
                Joints({"arm": 0.0}, "arm"),
            ]
        if phase == "transport_object":
            return [Call(self._plan_to_user)]
        if phase == "approach_user":
            return [ApproachUser()]
        if phase == "place_object":
            return [Call(self._plan_place)]
        if phase == "retreat":
            return [Call(self._plan_retreat)]
        if phase == "return_home":
            return [Call(self._plan_home)]
        raise ValueError(phase)

    def _plan_to_counter(self, ctx: Ctx) -> None:
        line = self.counter_line()
        stage = line.stage(self._stage_distance(line, self.carry_radius))
        x, y, _ = self.world.base_pose()
        path = self._plan(np.array([x, y]), stage, self.stow_radius + PLANNING_MARGIN)
        self.steps[:0] = [
            Drive(path, line.heading, "base"),
            Drive([stage, line.stop], None, "base"),
        ]

    def _plan_to_user(self, ctx: Ctx) -> None:
        counter = self.counter_line()
        back = counter.stage(self._stage_distance(counter, self.carry_radius))
        line = self.user_line(self.limits.standoff)
        stage = line.stage(self._stage_distance(line, self.carry_radius))
        path = self._plan(back, stage, self.carry_radius + PLANNING_MARGIN)
        carry_lift = self._carry_lift()
        x, y, _ = self.world.base_pose()
        self.steps[:0] = [
            Drive([np.array([x, y]), back], None, "base", reverse=True),
            Drive(path, line.heading, "base"),
            Joints({"lift": carry_lift, "head_pan": 0.0, "head_tilt": -0.5}, "lift"),
        ]

    def _carry_lift(self) -> float:
        """Lift height that carries the object (and the gripper under it) clear above the table."""
        info = self.world.info
        g = self.geom
        above = max(CARRY_ABOVE_TABLE, self._gripper_below - g.grasp_height + 0.03)
        return info.table_height + above + g.grasp_height - info.grasp_z_offset

    def _plan_place(self, ctx: Ctx) -> None:
        """Set the object down on the table from where the base stands now."""
        self._realigning = False
        x, y, yaw = self.world.base_pose()
        spot = self._place_spot(np.array([x, y]), yaw)
        if spot is None:
            raise TaskFailed("the table is out of the arm's reach from the standoff distance")
        ext = spot.ext
        info = self.world.info
        place_lift = (
            info.table_height + spot.release_above + self.geom.grasp_height - info.grasp_z_offset
        )
        self.released = False
        head = Joints({"head_pan": -math.pi / 2, "head_tilt": -0.8}, None)
        if spot.release_above > 0.005:
            # Let go just above the table, then lift before opening: the fingers of a rim
            # pinch open downwards and would meet the table.
            release = [
                Release(),
                Joints({"lift": place_lift + 0.05}, "lift"),
                Joints({"gripper": FINGER_OPEN}, "gripper"),
            ]
        else:
            release = [
                Joints({"gripper": FINGER_OPEN}, "gripper"),
                Release(),
                Joints({"lift": place_lift + 0.04}, "lift"),
            ]
        self.steps[:0] = [
            head,
            Joints({"arm": ext}, "arm"),
            Joints({"lift": place_lift}, "lift"),
            *release,
            Joints({"arm": 0.0}, "arm"),
        ]

    def effective_standoff(self) -> float:
        """The standoff the base obeys near the user: the one in force, except that after
        MAX_STANDOFF_CHANGES changes it is never less than the largest seen, so a policy whose
        standoff flips with the robot's own motion cannot keep it shuttling back and forth."""
        now = self.limits.standoff
        if self._standoff_last is not None and now != self._standoff_last:
            self.standoff_changes += 1
        self._standoff_last = now
        self._standoff_max = max(self._standoff_max, now)
        if self.standoff_changes >= MAX_STANDOFF_CHANGES:
            return self._standoff_max
        return now

    def _needs_realign(self, ctx: Ctx) -> bool:
        """While placing, before letting go: is the base no longer at the standoff in force?"""
        if self.phase != "place_object" or self.released or self._realigning:
            return False
        if self.world.base_speed() >= 0.01:
            return False
        return abs(ctx.gap.gap - self.user_line(self.effective_standoff()).gap) > REALIGN_TOL

    def _realign(self) -> None:
        """The standoff changed before the object was down: arm in, move the base, place again."""
        self._realigning = True
        carry_lift = self._carry_lift()
        self.steps = [
            Joints({"lift": max(carry_lift, self.world.lift())}, "lift"),
            Joints({"arm": 0.0}, "arm"),
            ApproachUser(),
            Call(self._plan_place),
        ]
        self._next_step(self._ctx)

    def _plan_retreat(self, ctx: Ctx) -> None:
        line = self.user_line(self.effective_standoff())
        x, y, _ = self.world.base_pose()
        p = np.array([x, y])
        back = p - self._stage_distance(line, self.stow_radius) * line.direction
        self.steps[:0] = [
            Drive([p, back], None, "base", reverse=not line.reverse),
            Joints(dict(STOW), "arm"),
        ]

    def _plan_home(self, ctx: Ctx) -> None:
        home = self.world.info.config.home
        x, y, _ = self.world.base_pose()
        path = self._plan(
            np.array([x, y]), np.array([home.x, home.y]), self.stow_radius + PLANNING_MARGIN
        )
        self.steps[:0] = [Drive(path, home.yaw, "base")]

    # ------------------------------------------------------------------------------------------
    # The tick

    @property
    def _gap(self) -> Gap:
        return self._ctx.gap

    def _next_phase(self) -> None:
        now = self.world.time
        if self.records:
            self.records[-1].end = now
        self.phase_index += 1
        if self.phase_index >= len(PHASES):
            self.phase = None
            self.done = True
            self.hold_base()
            self._say("task_end", f"All done: your {self.object_name} is on your table.")
            return
        self.phase = PHASES[self.phase_index]
        self.records.append(PhaseRecord(self.phase, now))
        self._near_notice = False
        self._say("phase_start", PHASE_TEXT[self.phase].format(obj=self.object_name))
        self.steps = self._phase_steps(self.phase)
        self.step = None

    def _next_step(self, ctx: Ctx) -> None:
        self.step = self.steps.pop(0) if self.steps else None
        self.step_time = 0.0
        if self.step is None:
            return
        self.step.start(ctx)
        if self.step.motion is not None and self._say(
            "before_motion", _motion_text(self.step.motion, self)
        ):
            self.pause_left = self.limits.announce_pause_s

    def interrupt(self, reason: str) -> None:
        """Stop at once and hold (runstop, the stop service); ``resume`` carries on."""
        self.paused = reason
        self._v = self._w = 0.0
        self.world.command_base(0.0, 0.0)

    def stow(self) -> None:
        """Stop, then fold the arm in (lift low, arm in, wrist back) and hold."""
        if self.paused != "stow":
            self._unstow = {name: self.world.target(name) for name in STOW}
        self.interrupt("stow")
        # Arm in first (out of whatever it reaches over), then fold the wrist, then lower.
        self._stow = [
            Joints({"arm": STOW["arm"]}, None),
            Joints({k: STOW[k] for k in ("wrist_yaw", "wrist_pitch", "wrist_roll")}, None),
            Joints({k: STOW[k] for k in ("lift", "head_pan", "head_tilt")}, None),
        ]

    def resume(self) -> None:
        """Carry on from where the task was stopped (joint targets re-read, path resumed)."""
        if self.paused is None:
            return
        self.paused = None
        self._stow = []
        for name, prof in self.profiles.items():
            prof.position, prof.velocity = self.world.target(name), 0.0
        if self.step is not None and hasattr(self, "_ctx"):
            self.step.resume(self._ctx)
        if self._unstow is not None and not self.done:
            # Unfold first, the stow in reverse: the joints go back where the task had them.
            u = self._unstow
            if self.step is not None:
                self.steps.insert(0, self.step)
            self.steps[:0] = [
                Joints({k: u[k] for k in ("wrist_yaw", "wrist_pitch", "wrist_roll")}, "wrist"),
                Joints({k: u[k] for k in ("arm", "gripper")}, "arm"),
            ]
            self.step = Joints({k: u[k] for k in ("lift", "head_pan", "head_tilt")}, "lift")
            self.step_time = 0.0
            self._unstow = None

    def tick(self) -> None:
        """One control period: measure, advance the current step, command the robot."""
        gap = self.observer.gap()  # type: ignore[union-attr]
        self._ctx = Ctx(
            self.world, self.observer, self.envelope, self.limits, gap, self.world.dt, self
        )  # type: ignore[arg-type]
        if self.done:
            self.hold_base()
            return
        if self.paused is not None:
            self._t0 += self.world.dt  # a stop does not count against the time limit
            self.world.command_base(0.0, 0.0)
            if self._stow and self._stow[0].update(self._ctx):
                self._stow.pop(0)
            return
        if self.world.time - self._t0 > self.time_limit_s:
            self._fail(f"time limit of {self.time_limit_s:.0f} s reached in {self.phase}")
            return
        if not self._started:
            self._started = True
            self._say("task_start", f"Hello! I'm going to bring you the {self.object_name}.")
            self._next_phase()
        self._periodic(gap)
        try:
            self._advance()
        except (TaskFailed, PlanningError) as exc:
            self._fail(str(exc))

    def _advance(self) -> None:
        ctx = self._ctx
        for _ in range(20):  # instantaneous steps (Call, Attach) run in the same tick
            if self.step is None:
                if not self.steps:
                    self._next_phase()
                    if self.done:
                        return
                self._next_step(ctx)
                if self.step is None:
                    continue
            if self.pause_left > 0:
                self.pause_left -= ctx.dt
                self.hold_base()
                return
            if self._needs_realign(ctx):
                self._realign()
                continue
            self.step_time += ctx.dt
            if self.step_time > self.step.timeout_s:
                raise TaskFailed(f"{type(self.step).__name__} did not finish in {self.phase}")
            if not self.step.update(ctx):
                return
            self.step = None

    def _periodic(self, gap: Gap) -> None:
        lim = self.limits
        moving = self.world.base_speed() > 0.01 or abs(self.world.base_velocity()[2]) > 0.05
        if lim.periodic_s is None or not (moving and gap.gap < lim.periodic_within_m):
            self._next_periodic = None
            return
        now = self.world.time
        if self._next_periodic is None:
            self._next_periodic = now + lim.periodic_s
        elif now >= self._next_periodic:
            self._say("periodic", f"I'm moving, {gap.gap:.1f} metres from you.")
            self._next_periodic = now + lim.periodic_s

    def _fail(self, why: str) -> None:
        self.failed = why
        self.done = True
        if self.records and self.records[-1].end is None:
            self.records[-1].end = self.world.time
        self.world.command_base(0.0, 0.0)
        self._say("safety", f"I have to stop: {why}.")


def _motion_text(motion: str, task: TaskController) -> str:
    obj = task.object_name
    return {
        "base": "I'm about to drive.",
        "lift": "I'm about to move my arm up or down.",
        "arm": "I'm about to move my arm.",
        "wrist": "I'm about to turn my wrist.",
        "gripper": f"I'm about to {'close my hand on' if task.world.attached is None else 'let go of'} the {obj}.",
    }.get(motion, "I'm about to move.")


__all__ = ["PHASES", "PHASE_TEXT", "Line", "TaskController", "TaskFailed"]
