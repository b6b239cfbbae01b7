"""Every state variable of DESIGN.md, computed from the physics.

The observer reads MjData (through :class:`~stretch_pref.sim.world.World`) and returns a
:class:`~stretch_pref.contracts.TaskState`: the vocabulary in ``state`` and diagnostics
(speeds, pose, the raw gap) in ``measured``. Nothing is echoed from a command or a level:
distance_to_user_m is the plan-view gap between the base footprint and the user with the
wheelchair, base_moving is the measured wheel speed, carrying_object is an object actually
held at the grasp centre.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from stretch_pref.contracts.runtime import TaskState
from stretch_pref.sim.geometry import Array, Outline, rectangle_bounds, wrap_angle
from stretch_pref.sim.scene import SceneInfo
from stretch_pref.sim.world import World

#: DESIGN.md thresholds.
APPROACH_WITHIN_M = 2.0
ARM_EXTENDED_M = 0.10
BASE_MOVING_MPS = 0.01
VIEW_HALF_ANGLE_DEG = 60.0
#: Closing speed above which the base counts as moving toward the user.
APPROACH_SPEED_MPS = 0.01
#: Half-width of the wheel track (m): wheel speed = v +- w * this.
HALF_TRACK_M = 0.17035
#: How far from the grasp centre an object may sit and still be "in the gripper".
HOLD_TOLERANCE_M = 0.05


@dataclass(frozen=True)
class Gap:
    """Footprint gap to the user with the wheelchair, the nearest points, and the motion."""

    gap: float
    robot_point: Array
    user_point: Array
    closing_speed: float  # speed at which the gap shrinks, m/s (negative: opening)


def user_outline(info: SceneInfo) -> Outline:
    """The user with the wheelchair, seen from above, as one sampled outline (built once)."""
    if info.user_outline is None:
        info.user_outline = Outline(info.user_polygons)
    return info.user_outline


class Observer:
    """Computes the state vocabulary from a World."""

    def __init__(self, world: World) -> None:
        self.world = world
        info = world.info
        self._user = user_outline(info)
        bounds = rectangle_bounds(info.footprint)
        if bounds is None:
            raise ValueError("the base footprint must be a rectangle in the base frame")
        self._lo, self._hi = bounds
        user = info.config.user
        # The user's eyes look along their facing, from above the seat.
        head = world.model.geom("user_head").id
        self._head_xy = world.data.geom_xpos[head][:2].copy()
        self._facing = user.yaw
        self._user_xy = np.array([user.x, user.y])
        self._footprint_radius = float(np.linalg.norm(info.footprint, axis=1).max())
        self.seq = 0
        self._cached: tuple[int, Gap] | None = None

    @property
    def footprint_radius(self) -> float:
        """Farthest footprint corner from the base origin (for turn-speed limits)."""
        return self._footprint_radius

    def gap(self) -> Gap:
        """Current footprint gap and closing speed (from the base's measured velocity)."""
        w = self.world
        if self._cached is not None and self._cached[0] == w.version:
            return self._cached[1]
        x, y, yaw = w.base_pose()
        gap, rp, up = self._user.gap_to_rectangle(x, y, yaw, self._lo, self._hi)
        vx, vy, wz = w.base_velocity()
        # Velocity of the footprint's nearest point (rigid body: v + w x r).
        r = rp - np.array([x, y])
        vp = np.array([vx - wz * r[1], vy + wz * r[0]])
        direction = up - rp
        norm = float(np.linalg.norm(direction))
        closing = float(vp @ direction / norm) if norm > 1e-9 else 0.0
        result = Gap(gap, rp, up, closing)
        self._cached = (w.version, result)
        return result

    def user_side(self, point: Array) -> str:
        """front / left / right / behind: the quadrant of ``point`` in the user's frame."""
        rel = point - self._user_xy
        bearing = math.degrees(wrap_angle(math.atan2(rel[1], rel[0]) - self._facing))
        if -45.0 <= bearing <= 45.0:
            return "front"
        if 45.0 < bearing < 135.0:
            return "left"
        if -135.0 < bearing < -45.0:
            return "right"
        return "behind"

    def in_view(self, point: Array) -> bool:
        rel = point - self._head_xy
        bearing = math.degrees(wrap_angle(math.atan2(rel[1], rel[0]) - self._facing))
        return abs(bearing) <= VIEW_HALF_ANGLE_DEG

    def held_object(self) -> str | None:
        """The object welded to the gripper and sitting at its grasp centre, if any."""
        w = self.world
        name = w.attached
        if name is None:
            return None
        from stretch_pref.sim.scene import OBJECTS

        offset = OBJECTS[name].grasp_offset
        dist = float(np.linalg.norm(w.object_position(name) - w.grasp_point()))
        return name if dist <= offset + HOLD_TOLERANCE_M else None

    def observe(self, phase: str, object_name: str | None) -> TaskState:
        """The task state now; ``phase`` and ``object_name`` come from the task controller."""
        w = self.world
        g = self.gap()
        vx, vy, wz = w.base_velocity()
        speed = math.hypot(vx, vy)
        x, y, yaw = w.base_pose()
        v_fwd = math.cos(yaw) * vx + math.sin(yaw) * vy
        wheel = max(abs(v_fwd + wz * HALF_TRACK_M), abs(v_fwd - wz * HALF_TRACK_M))
        centre = w.footprint().mean(axis=0)
        ext = w.arm_extension()
        held = self.held_object()
        state = {
            "task_phase": phase,
            "carrying_object": held is not None,
            "object_name": object_name or "none",
            "approaching_user": bool(
                g.closing_speed > APPROACH_SPEED_MPS and g.gap <= APPROACH_WITHIN_M
            ),
            "user_side": self.user_side(centre),
            "distance_to_user_m": round(min(g.gap, 20.0), 4),
            "arm_extended": bool(ext > ARM_EXTENDED_M),
            "base_moving": bool(wheel > BASE_MOVING_MPS),
            "in_user_view": self.in_view(centre),
        }
        measured = {
            "base_speed_mps": speed,
            "base_yaw_rate_rps": wz,
            "wheel_speed_mps": wheel,
            "closing_speed_mps": g.closing_speed,
            "arm_extension_m": ext,
            "arm_speed_mps": w.arm_velocity(),
            "lift_m": w.lift(),
            "lift_speed_mps": w.lift_velocity(),
            "base_x_m": x,
            "base_y_m": y,
            "base_yaw_rad": yaw,
        }
        ts = TaskState(stamp=w.time, seq=self.seq, state=state, measured=measured)
        self.seq += 1
        return ts


__all__ = [
    "APPROACH_WITHIN_M",
    "ARM_EXTENDED_M",
    "BASE_MOVING_MPS",
    "VIEW_HALF_ANGLE_DEG",
    "Gap",
    "Observer",
]
