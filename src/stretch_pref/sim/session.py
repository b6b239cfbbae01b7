"""A simulated Stretch 3 serving objects one after another: the stretch_sim node's core.

Pure (no rclpy): the node converts messages and keeps time; everything the robot does,
including what the real driver's services mean here, is decided in this class so it can be
tested without ROS.

- ``runstop(True)`` / ``stop()``: stop at once and hold; ``runstop(False)`` carries on.
- ``stow()``: stop, fold the arm in, hold (``runstop(False)`` carries on with the task).
- ``home()``: back to the start: robot stowed at home, objects on the counter, the object
  order from the top (the simulator's equivalent of homing the real robot's joints).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from stretch_pref.contracts.runtime import Notification, TaskState
from stretch_pref.sim.envelope import SafetyEnvelope, default_envelope
from stretch_pref.sim.observe import Observer
from stretch_pref.sim.runner import LevelsFn, Runner, RunResult
from stretch_pref.sim.scene import Scene, SceneConfig
from stretch_pref.sim.world import World


@dataclass
class SessionStep:
    """What one control period produced: a task state (at the observation rate) and speech."""

    state: TaskState | None
    notifications: list[Notification] = field(default_factory=list)


class Session:
    """Runs the task for each object in ``objects``, in order, on one world."""

    def __init__(
        self,
        scene: Scene | SceneConfig | str | None = None,
        objects: list[str] | tuple[str, ...] = ("cup",),
        *,
        observe_hz: float = 10.0,
        control_hz: float = 50.0,
        envelope: SafetyEnvelope | None = None,
    ) -> None:
        if not objects:
            raise ValueError("a session needs at least one object")
        self.world = World(scene, control_hz=control_hz)
        unknown = [o for o in objects if o not in self.world.info.object_bodies]
        if unknown:
            raise ValueError(
                f"no {', '.join(unknown)} in this scene "
                f"(it has {', '.join(self.world.info.object_bodies)})"
            )
        self.objects = list(objects)
        self.observe_hz = observe_hz
        self.envelope = envelope or default_envelope()
        self.observer = Observer(self.world)
        self.results: list[RunResult] = []
        self._start()

    def _start(self) -> None:
        self.index = 0
        self.failed: str | None = None
        self.runner = self._runner(0)
        self._said = 0
        self._wall0 = time.perf_counter()

    def _runner(self, i: int) -> Runner:
        return Runner(
            world=self.world,
            observer=self.observer,
            object_name=self.objects[i],
            observe_hz=self.observe_hz,
            envelope=self.envelope,
        )

    @property
    def done(self) -> bool:
        """Every object served, or the task failed: the robot idles at home (or where it stopped)."""
        return self.failed is not None or self.index >= len(self.objects)

    @property
    def time(self) -> float:
        return self.world.time

    def step(self, levels_fn: LevelsFn) -> SessionStep:
        """One control period."""
        r = self.runner
        if self.done:
            r.task.tick()  # holds the base
            self.world.step()
            r.ticks += 1
            state = r.observe() if r.ticks % r.observe_every == 0 else None
            return SessionStep(self._mark(state))
        state = r.step(levels_fn)
        said = r.notifications[self._said :]
        self._said = len(r.notifications)
        if r.task.done:
            self.results.append(r.finish(time.perf_counter() - self._wall0))
            self._wall0 = time.perf_counter()
            if r.task.failed is not None:
                self.failed = r.task.failed
            else:
                self.index += 1
                if self.index < len(self.objects):
                    self.runner = self._runner(self.index)
                    self._said = 0
        return SessionStep(self._mark(state), list(said))

    def _mark(self, state: TaskState | None) -> TaskState | None:
        if state is not None:
            state.measured["task_complete"] = 1.0 if self.done and self.failed is None else 0.0
            state.measured["objects_served"] = float(min(self.index, len(self.objects)))
        return state

    # The real driver's services, as the simulator means them.

    def runstop(self, on: bool) -> None:
        if on:
            self.runner.task.interrupt("runstop")
        else:
            self.runner.task.resume()

    def stop(self) -> None:
        self.runner.task.interrupt("stop")

    def stow(self) -> None:
        self.runner.task.stow()

    def home(self) -> None:
        self.world.reset(keep_time=True)
        self.results.clear()
        self._start()

    @property
    def stopped(self) -> str | None:
        return self.runner.task.paused


__all__ = ["Session", "SessionStep"]
