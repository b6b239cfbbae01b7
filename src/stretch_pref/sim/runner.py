"""Run the whole task without ROS: physics, observations, the policy, the controller.

The loop is pure (no I/O): at ``observe_hz`` it computes the task state, asks the policy for
levels and hands them to the controller; every control period it ticks the controller,
steps the physics and records what the physics measured (speeds, gaps, contacts) per phase.
Snapshots for rendering are physics states copied at each phase start and drawn after the run.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from stretch_pref.contracts.runtime import Notification, TaskState
from stretch_pref.sim.envelope import SafetyEnvelope, default_envelope
from stretch_pref.sim.geometry import point_in_polygon
from stretch_pref.sim.observe import Observer
from stretch_pref.sim.scene import OBJECTS, Scene, SceneConfig
from stretch_pref.sim.task import PHASES, TaskController
from stretch_pref.sim.world import World

#: A policy as the runner sees it: a task state's variables in, levels out.
LevelsFn = Callable[[Mapping[str, Any]], Mapping[str, str]]


def as_levels_fn(policy: object) -> LevelsFn:
    """A CompiledPolicy (anything with ``levels(state)``), a constant dict, or a function."""
    if policy is None:
        return lambda state: {}
    if isinstance(policy, Mapping):
        constant = dict(policy)
        return lambda state: constant
    levels = getattr(policy, "levels", None)
    if callable(levels):
        return levels  # type: ignore[no-any-return]
    if callable(policy):
        return policy  # type: ignore[return-value]
    raise TypeError(f"not a policy: {type(policy).__name__}")


@dataclass
class PhaseStats:
    """What the physics measured during one phase."""

    phase: str
    start: float
    end: float = math.nan
    max_base_speed: float = 0.0
    max_base_speed_near_user: float = 0.0  # within the envelope's near_user_m
    max_arm_speed: float = 0.0  # telescoping arm or lift, whichever was faster
    max_lift_speed: float = 0.0
    max_extension_speed: float = 0.0
    min_distance_to_user: float = math.inf
    notifications: list[str] = field(default_factory=list)
    levels: dict[str, dict[str, float]] = field(default_factory=dict)

    @property
    def duration(self) -> float:
        return self.end - self.start

    def to_json(self) -> dict[str, Any]:
        return {
            "phase": self.phase,
            "duration_s": round(self.duration, 3),
            "max_base_speed": round(self.max_base_speed, 4),
            "max_arm_speed": round(self.max_arm_speed, 4),
            "min_distance_to_user": round(self.min_distance_to_user, 4),
            "notifications": list(self.notifications),
            "levels": {p: {lv: round(s, 3) for lv, s in d.items()} for p, d in self.levels.items()},
        }


@dataclass
class RunResult:
    """The outcome of one task run; ``to_json`` is RESULT.json of ``stretch-pref simulate``."""

    phases: list[PhaseStats]
    completed: bool
    object_placed: bool
    collisions: int
    sim_time_s: float
    wall_time_s: float
    failure: str | None = None
    notifications: list[Notification] = field(default_factory=list)
    robot_contacts: int = 0  # robot against furniture: none in a collision-free run
    object_contacts: int = 0  # a carried object against furniture other than where it sits
    warnings: dict[str, int] = field(default_factory=dict)
    physics_steps: int = 0
    snapshots: list[tuple[str, np.ndarray]] = field(default_factory=list)
    object_final: list[float] = field(default_factory=list)
    world: World | None = field(default=None, repr=False)  # for rendering the snapshots

    def phase(self, name: str) -> PhaseStats:
        return next(p for p in self.phases if p.phase == name)

    def to_json(self) -> dict[str, Any]:
        return {
            "phases": [p.to_json() for p in self.phases],
            "completed": self.completed,
            "object_placed": self.object_placed,
            "collisions": self.collisions,
            "sim_time_s": round(self.sim_time_s, 3),
            "wall_time_s": round(self.wall_time_s, 3),
        }


class Runner:
    """One task run, advanced one control period at a time (the node drives it too)."""

    def __init__(
        self,
        scene: Scene | SceneConfig | str | None = None,
        *,
        object_name: str = "cup",
        observe_hz: float = 10.0,
        control_hz: float = 50.0,
        envelope: SafetyEnvelope | None = None,
        snapshots: bool = False,
        time_limit_s: float = 900.0,
        world: World | None = None,
        observer: Observer | None = None,
    ) -> None:
        self.world = world or World(scene, control_hz=control_hz)
        self.envelope = envelope or default_envelope()
        self.observer = observer or Observer(self.world)
        self.task = TaskController(
            self.world,
            object_name,
            envelope=self.envelope,
            observer=self.observer,
            time_limit_s=time_limit_s,
        )
        self.observe_every = max(1, round(1.0 / (observe_hz * self.world.dt)))
        self.ticks = 0
        self.stats: list[PhaseStats] = []
        self.collisions = 0
        self.robot_contacts = 0
        self.object_contacts = 0
        self.notifications: list[Notification] = []
        self.snapshots: list[tuple[str, np.ndarray]] = []
        self._want_snapshots = snapshots
        self._touching: set[tuple[str, str]] = set()
        self.last_state: TaskState | None = None
        self._near_m = self.envelope.env.near_user_m

    # The policy is asked at each observation; the levels hold until the next one.
    def observe(self) -> TaskState:
        t = self.task
        # before the first tick the robot is about to start its first phase; after the last, home
        phase = t.phase or (PHASES[-1] if t.done else PHASES[0])
        state = self.observer.observe(phase, self._object_handled())
        state.measured["task_complete"] = 1.0 if t.done and t.failed is None else 0.0
        state.measured["task_failed"] = 1.0 if t.failed is not None else 0.0
        state.measured["stopped"] = 1.0 if t.paused is not None else 0.0
        self.last_state = state
        return state

    def _object_handled(self) -> str | None:
        t = self.task
        if t.done or t.phase is None:
            return None
        return None if t.released else t.object_name

    def step(self, levels_fn: LevelsFn | None = None) -> TaskState | None:
        """One control period. Returns the task state when an observation was made."""
        state = None
        if self.ticks % self.observe_every == 0:
            state = self.observe()
            if levels_fn is not None:
                self.task.set_levels(dict(levels_fn(state.state)))
        phase_before = self.task.phase
        self.task.tick()
        if self.task.phase != phase_before and self.task.phase is not None:
            self._start_phase(self.task.phase)
        self.world.step()
        self.ticks += 1
        self._record()
        return state

    def _start_phase(self, phase: str) -> None:
        if self.stats:
            self.stats[-1].end = self.world.time
        self.stats.append(PhaseStats(phase, self.world.time))
        if self._want_snapshots:
            w = self.world
            size = mujoco.mj_stateSize(w.model, mujoco.mjtState.mjSTATE_INTEGRATION)
            buf = np.empty(size)
            mujoco.mj_getState(w.model, w.data, buf, mujoco.mjtState.mjSTATE_INTEGRATION)
            self.snapshots.append((phase, buf))

    def _record(self) -> None:
        w, t = self.world, self.task
        if not self.stats:
            return
        s = self.stats[-1]
        for n in t.drain_notifications():  # task start and end count with the first/last phase
            self.notifications.append(n)
            s.notifications.append(n.text)
        speed = w.base_speed()
        gap = self.observer.gap().gap
        s.max_base_speed = max(s.max_base_speed, speed)
        if gap < self._near_m:
            s.max_base_speed_near_user = max(s.max_base_speed_near_user, speed)
        lift_v, arm_v = abs(w.lift_velocity()), abs(w.arm_velocity())
        s.max_lift_speed = max(s.max_lift_speed, lift_v)
        s.max_extension_speed = max(s.max_extension_speed, arm_v)
        s.max_arm_speed = max(s.max_arm_speed, lift_v, arm_v)
        s.min_distance_to_user = min(s.min_distance_to_user, gap)
        for param, level in t.limits.levels.items():
            d = s.levels.setdefault(param, {})
            d[level] = d.get(level, 0.0) + w.dt
        touching = set()
        for kind, mine, other in w.contacts():
            if kind == "user":
                touching.add((mine, other))
            elif kind == "robot":
                self.robot_contacts += 1
            elif kind == "object" and not self._support_contact(other):
                self.object_contacts += 1
        self.collisions += len(touching - self._touching)
        self._touching = touching

    def _support_contact(self, other: str) -> bool:
        """A held object resting on the counter (grasp) or the table (place) is no collision."""
        phase = self.task.phase
        if phase == "grasp_object":
            return other.startswith("counter")
        if phase == "place_object":
            return other == "table_top"
        return False

    def finish(self, wall_time_s: float) -> RunResult:
        w, t = self.world, self.task
        if self.stats and math.isnan(self.stats[-1].end):
            self.stats[-1].end = w.time
        placed = self.object_on_table()
        pos = w.object_position(t.object_name)
        return RunResult(
            phases=self.stats,
            completed=t.done and t.failed is None and len(self.stats) == len(PHASES),
            object_placed=placed,
            collisions=self.collisions,
            sim_time_s=w.time,
            wall_time_s=wall_time_s,
            failure=t.failed,
            notifications=self.notifications,
            robot_contacts=self.robot_contacts,
            object_contacts=self.object_contacts,
            warnings=w.warnings(),
            physics_steps=self.ticks * w.substeps,
            snapshots=self.snapshots,
            object_final=[float(v) for v in pos],
            world=w,
        )

    def object_on_table(self) -> bool:
        """The object rests on the user's table: inside its top, at its height, let go."""
        w, t = self.world, self.task
        name = t.object_name
        if w.attached == name:
            return False
        pos = w.object_position(name)
        g = OBJECTS[name]
        info = w.info
        on_top = abs((pos[2] - g.height / 2) - info.table_height) < 0.02
        return bool(on_top and point_in_polygon(pos[:2], info.table_polygon))


def run_task(
    policy: object = None,
    scene: Scene | SceneConfig | str | None = None,
    *,
    object_name: str = "cup",
    observe_hz: float = 10.0,
    control_hz: float = 50.0,
    envelope: SafetyEnvelope | None = None,
    snapshots: bool = False,
    time_limit_s: float = 900.0,
    settle_s: float = 0.0,
) -> RunResult:
    """Run the task to its end (or failure) as fast as possible and measure it."""
    levels_fn = as_levels_fn(policy)
    runner = Runner(
        scene,
        object_name=object_name,
        observe_hz=observe_hz,
        control_hz=control_hz,
        envelope=envelope,
        snapshots=snapshots,
        time_limit_s=time_limit_s,
    )
    t0 = time.perf_counter()
    while not runner.task.done:
        runner.step(levels_fn)
    # Let the placed object settle so object_placed reads a resting object.
    for _ in range(round(settle_s / runner.world.dt)):
        runner.world.step()
    return runner.finish(time.perf_counter() - t0)


__all__ = ["LevelsFn", "PhaseStats", "RunResult", "Runner", "as_levels_fn", "run_task"]
