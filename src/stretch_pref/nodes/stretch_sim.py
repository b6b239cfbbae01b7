"""stretch_sim: the simulated Stretch 3 doing the meal-preparation task, as a ROS 2 node.

Thin over :class:`stretch_pref.sim.session.Session` (pure MuJoCo): this node keeps time,
converts messages and offers the real driver's services.

Parameters:
    scene (str, "front"): a preset (front, left, right: the side the robot comes to) or a
        scene YAML/JSON file.
    objects (str[], ["cup"]): the objects to bring, in order (cup, plate, bowl).
    rate (float, 10.0): task states, joint states and odometry per simulated second.
    real_time_factor (float, 1.0): simulated seconds per wall second; 0 = as fast as possible:
        once interaction parameters have arrived, each task state waits for its answer (up
        to LOCKSTEP_WAIT_S of wall time), so the policy stays in the loop at any speed.
    headless (bool, true): false opens MuJoCo's viewer if a display allows it.
    params_timeout_s (float, 2.0): interaction parameters answering a task state older than
        this (simulated seconds) are stale: the robot then moves at the safe levels.
    start_delay_s (float, 1.0): wall seconds between start-up (or the start trigger) and
        the first task step, so the graph has discovered the node before the robot speaks.
    start_on (str, "delay"): when the task starts: "delay" (after start_delay_s), "policy"
        (once interaction parameters from a deployed policy arrive: the demo personalizes
        first, then runs the task under the result), or "service" (/stretch/start_task).
        While it waits the robot holds still at home and publishes its task state at
        ``rate`` (``measured.waiting_to_start`` = 1), so the executor already answers.
Publishers:
    /stretch/task_state (std_msgs/String, TaskState JSON): the state vocabulary, at ``rate``;
        ``measured`` adds speeds, pose, ``task_complete``, ``safe_fallback``, ``stopped``.
    /stretch/notification (std_msgs/String, Notification JSON): what the robot says.
    /stretch/joint_states (sensor_msgs/JointState): the real driver's joint names.
    /odom (nav_msgs/Odometry): odom -> base_link, from the start pose.
    /clock (rosgraph_msgs/Clock): simulated time.
    /pref/errors (std_msgs/String, ErrorReport JSON), /pref/status (NodeStatus, latched).
Subscriptions:
    /stretch/interaction_params (std_msgs/String, ActiveParameters JSON, latched): the levels
        in force. Invalid JSON is reported on /pref/errors and ignored. With none, or stale
        ones, the safe levels (slowest, farthest, most notifications) apply, and it says so.
Services:
    /stretch/start_task (std_srvs/Trigger): start a task that is waiting to start.
    /stop_the_robot, /stow_the_robot, /home_the_robot (std_srvs/Trigger), /runstop
    (std_srvs/SetBool): stop and hold; stop and fold the arm in; back to the start (robot
    at home, objects on the counter, the order from the top); runstop on / off (carry on).
"""

from __future__ import annotations

import contextlib
import math
import sys
import time
from typing import Any

from builtin_interfaces.msg import Time
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool, Trigger

from stretch_pref.contracts.runtime import ActiveParameters, Notification, TaskState
from stretch_pref.errors import InputError
from stretch_pref.nodes.common import (
    ErrorReporter,
    JsonPublisher,
    StatusPublisher,
    declare,
    in_range,
    json_subscription,
    one_of,
    qos_of,
    run_node,
    startup_errors,
    wall_timer,
)
from stretch_pref.sim.envelope import PARAMETERS, default_envelope
from stretch_pref.sim.scene import OBJECTS, scene_config
from stretch_pref.sim.session import Session

#: Wall period of the stepping timer; each callback advances the simulation to where the
#: real-time factor says it should be (or, as fast as possible, for SLICE_S of wall time).
TIMER_S = 0.01
SLICE_S = 0.02
MAX_TICKS_PER_CALLBACK = 200
LOCKSTEP_WAIT_S = 0.25
FALLBACK_REPEAT_S = 30.0


def _objects_ok(value: Any) -> str | None:
    if not isinstance(value, list | tuple) or not value:
        return "must be a non-empty list of object names"
    bad = [v for v in value if v not in OBJECTS]
    return f"unknown objects {bad}; choose from {sorted(OBJECTS)}" if bad else None


def _stamp(t: float) -> Time:
    sec = math.floor(t)
    return Time(sec=sec, nanosec=round((t - sec) * 1e9) % 1_000_000_000)


class StretchSim(Node):
    """The simulator node (interface in the module docstring)."""

    def __init__(self) -> None:
        super().__init__("stretch_sim")
        scene = declare(self, "scene", "front", "preset (front, left, right) or scene file")
        objects = declare(self, "objects", ["cup"], "objects to bring, in order", _objects_ok)
        self.rate = declare(
            self, "rate", 10.0, "task states per simulated second", in_range(0.5, 100.0)
        )
        self.rtf = declare(
            self,
            "real_time_factor",
            1.0,
            "sim seconds per wall second; 0 = as fast as possible",
            in_range(0.0, 1000.0),
        )
        headless = declare(self, "headless", True, "no viewer window")
        self.start_delay = declare(
            self, "start_delay_s", 1.0, "wall seconds before the task starts", in_range(0.0, 60.0)
        )
        start_on = declare(
            self,
            "start_on",
            "delay",
            "delay, policy or service",
            one_of("delay", "policy", "service"),
        )
        self.timeout = declare(
            self,
            "params_timeout_s",
            2.0,
            "stale interaction parameters, sim seconds",
            in_range(0.05, 3600.0),
        )
        self.errors = ErrorReporter(self)
        self.status = StatusPublisher(self)
        for problem in startup_errors(self):
            self.errors.report("parameters", problem)
        try:
            cfg = scene_config(scene)
        except InputError as exc:
            self.errors.report("parameter scene", f"{exc}; using the front preset")
            cfg = scene_config("front")
        self.envelope = default_envelope()
        self.session = Session(
            cfg, list(objects), observe_hz=float(self.rate), envelope=self.envelope
        )
        self.state_pub = JsonPublisher(self, "/stretch/task_state")
        self.say_pub = JsonPublisher(self, "/stretch/notification")
        self.joint_pub = self.create_publisher(
            JointState, "/stretch/joint_states", qos_of("/stretch/joint_states")
        )
        self.odom_pub = self.create_publisher(Odometry, "/odom", qos_of("/odom"))
        self.clock_pub = self.create_publisher(Clock, "/clock", qos_of("/clock"))
        self._params: ActiveParameters | None = None
        self._fallback: str | None = None
        self._fallback_said = 0.0
        self._awaiting: int | None = None  # seq of the task state whose answer we wait for
        self._awaited_since = 0.0
        self._reported_levels: set[tuple[str, str]] = set()
        json_subscription(
            self, "/stretch/interaction_params", ActiveParameters, self.on_params, self.errors
        )
        self.create_service(Trigger, "/stretch/start_task", self.on_start_task)
        self.create_service(Trigger, "/stop_the_robot", self.on_stop)
        self.create_service(Trigger, "/stow_the_robot", self.on_stow)
        self.create_service(Trigger, "/home_the_robot", self.on_home)
        self.create_service(SetBool, "/runstop", self.on_runstop)
        self.viewer = None if headless else self._open_viewer()
        self.start_on = str(start_on)
        self._waiting = self.start_on != "delay"
        self._held_at = 0.0
        self._start_at = time.monotonic() + float(self.start_delay)
        self._anchor()
        self.timer = wall_timer(self, TIMER_S, self.on_timer)
        self.status.announce(
            "ready",
            f"scene {cfg.name} ({cfg.approach}), objects {', '.join(objects)}, "
            f"real_time_factor {self.rtf:g}",
        )

    # ------------------------------------------------------------------------------------------
    # Interaction parameters (and the safe fallback)

    def on_params(self, params: ActiveParameters) -> None:
        """Keep the latest parameters; name (once each) any level the envelope will replace."""
        for name, level in params.levels.items():
            if name not in PARAMETERS:
                problem = f"{name!r} is not an interaction parameter; ignored"
            elif level not in self.envelope.config.levels_of(name):
                problem = f"{name}={level!r} is not a level of {name}; its safe level applies"
            else:
                continue
            if (name, level) not in self._reported_levels and len(self._reported_levels) < 1000:
                self._reported_levels.add((name, level))
                self.errors.report(
                    "/stretch/interaction_params",
                    problem,
                    kind="rejected",
                    request_id=params.request_id,
                )
        self._params = params
        if self._awaiting is not None and params.seq >= self._awaiting:
            self._awaiting = None
            if self.rtf == 0:
                self._run_free()  # the answer is in: on to the next task state at once

    def levels(self, _state: dict[str, Any]) -> dict[str, str]:
        """The levels for the session: the last parameters if fresh, else the safe levels."""
        p = self._params
        now = self.session.time
        if p is None:
            self._fall_back("no interaction parameters have arrived")
            return {}
        age = now - p.stamp
        if not math.isfinite(age) or age > self.timeout:
            self._fall_back(f"the last interaction parameters are {age:.1f} s old")
            return {}
        if age < -1.0:  # a latched answer to a state this simulator never published
            self._fall_back("the interaction parameters answer a state from another run")
            return {}
        if self._fallback is not None:
            self.get_logger().info("interaction parameters arrived: using them")
            self._fallback = None
        return dict(p.levels)

    def _fall_back(self, why: str) -> None:
        """Say so on entering the safe levels, and again every FALLBACK_REPEAT_S while in them."""
        now = self.session.time
        if self._fallback is not None and now - self._fallback_said < FALLBACK_REPEAT_S:
            return
        self._fallback = why
        self._fallback_said = now
        self.get_logger().warning(f"{why}: moving at the safe levels {self.envelope.safe_levels()}")
        self.say_pub.publish(
            Notification(
                stamp=self.session.time,
                text=(
                    f"I have no settings from you ({why}), so I'm moving at my safest: "
                    "slowly, keeping my distance, and telling you everything I do."
                ),
                phase=self.session.runner.task.phase,
                reason="safety",
                level=self.envelope.safe_levels()["notification_frequency"],
            )
        )

    # ------------------------------------------------------------------------------------------
    # Time

    def _anchor(self) -> None:
        self._wall0 = time.monotonic()
        self._sim0 = self.session.time
        self._behind_reported = False

    def on_timer(self) -> None:
        if self._waiting:
            self._wait_to_start()
            return
        if time.monotonic() < self._start_at:
            self._anchor()
            return
        s = self.session
        rtf = self.rtf if (self.rtf > 0 or not s.done) else 1.0  # idle in real time when done
        if rtf > 0:
            target = self._sim0 + rtf * (time.monotonic() - self._wall0)
            ticks = 0
            while s.time + 0.5 * s.world.dt < target and ticks < MAX_TICKS_PER_CALLBACK:
                self._tick()
                ticks += 1
            if ticks == MAX_TICKS_PER_CALLBACK:
                if not self._behind_reported:
                    self.get_logger().warning(f"cannot keep a real-time factor of {rtf:g}")
                    self._behind_reported = True
                self._anchor()
            if self.rtf == 0 and s.done:
                self._anchor()
        else:
            if (
                self._awaiting is not None
                and time.monotonic() - self._awaited_since > LOCKSTEP_WAIT_S
            ):
                self._awaiting = None  # no answer: carry on (staleness decides the levels)
            if self._awaiting is None:
                self._run_free()
            if s.done:
                self._anchor()
        self.clock_pub.publish(Clock(clock=_stamp(s.time)))
        if self.viewer is not None:
            self._sync_viewer()

    def _wait_to_start(self) -> None:
        """Hold still and show the executor where we are, until the start trigger."""
        p = self._params
        if self.start_on == "policy" and p is not None and p.source == "policy":
            self._begin("a deployed policy's parameters arrived")
            return
        now = time.monotonic()
        if now - self._held_at >= 1.0 / float(self.rate):
            self._held_at = now
            state = self.session.runner.observe()
            state.measured["waiting_to_start"] = 1.0
            self._publish_state(state)
        self._anchor()

    def _begin(self, why: str) -> None:
        self._waiting = False
        self._start_at = time.monotonic() + float(self.start_delay)
        self._anchor()
        self.get_logger().info(f"starting the task: {why}")

    def on_start_task(self, _req: Trigger.Request, res: Trigger.Response) -> Trigger.Response:
        if self._waiting:
            self._begin("/stretch/start_task")
            res.success, res.message = True, "starting the task"
        else:
            res.success, res.message = False, "the task has already started"
        return res

    def _run_free(self) -> None:
        """As fast as possible: step until a task state goes out to an executor that answers
        (then wait for its answer), or for SLICE_S of wall time."""
        deadline = time.monotonic() + SLICE_S
        s = self.session
        while time.monotonic() < deadline and not s.done and self._awaiting is None:
            published = self._tick()
            if published is not None and self._params is not None:
                self._awaiting = published
                self._awaited_since = time.monotonic()

    def _tick(self) -> int | None:
        """One control period; the seq of the task state published, if one was."""
        out = self.session.step(self.levels)
        for n in out.notifications:
            self.say_pub.publish(n)
        if out.state is not None:
            self._publish_state(out.state)
            return out.state.seq
        return None

    def _publish_state(self, state: TaskState) -> None:
        state.measured["safe_fallback"] = 1.0 if self._fallback is not None else 0.0
        self.state_pub.publish(state)
        w = self.session.world
        stamp = _stamp(state.stamp)
        js = w.joint_states()
        msg = JointState()
        msg.header.stamp = stamp
        msg.name = list(js.names)
        msg.position = list(js.position)
        msg.velocity = list(js.velocity)
        self.joint_pub.publish(msg)
        o = w.odometry()
        odom = Odometry()
        odom.header.stamp = stamp
        odom.header.frame_id = "odom"
        odom.child_frame_id = "base_link"
        odom.pose.pose.position.x, odom.pose.pose.position.y = o.x, o.y
        odom.pose.pose.orientation.z = math.sin(o.yaw / 2)
        odom.pose.pose.orientation.w = math.cos(o.yaw / 2)
        odom.twist.twist.linear.x, odom.twist.twist.linear.y = o.v_forward, o.v_lateral
        odom.twist.twist.angular.z = o.yaw_rate
        self.odom_pub.publish(odom)
        self.clock_pub.publish(Clock(clock=stamp))

    # ------------------------------------------------------------------------------------------
    # Services

    def on_stop(self, _req: Trigger.Request, res: Trigger.Response) -> Trigger.Response:
        self.session.stop()
        res.success, res.message = True, "stopped and holding; /runstop false carries on"
        return res

    def on_stow(self, _req: Trigger.Request, res: Trigger.Response) -> Trigger.Response:
        self.session.stow()
        res.success, res.message = (
            True,
            "stowing (arm in, wrist folded, lift low); /runstop false carries on",
        )
        return res

    def on_home(self, _req: Trigger.Request, res: Trigger.Response) -> Trigger.Response:
        self.session.home()
        res.success, res.message = (
            True,
            "back at home with the objects on the counter; the task starts again",
        )
        return res

    def on_runstop(self, req: SetBool.Request, res: SetBool.Response) -> SetBool.Response:
        self.session.runstop(bool(req.data))
        res.success = True
        res.message = "runstop on: holding" if req.data else "runstop off: carrying on"
        return res

    # ------------------------------------------------------------------------------------------
    # Viewer

    def _open_viewer(self) -> Any:
        try:
            import mujoco.viewer

            w = self.session.world
            return mujoco.viewer.launch_passive(w.model, w.data)
        except Exception as exc:  # no display, no GL: carry on headless
            self.errors.report(
                "parameter headless", f"no viewer ({exc}); running headless", kind="rejected"
            )
            return None

    def _sync_viewer(self) -> None:
        try:
            if self.viewer.is_running():
                self.viewer.sync()
        except Exception:
            self.viewer = None

    def close(self) -> None:
        if self.viewer is not None:
            with contextlib.suppress(Exception):
                self.viewer.close()
            self.viewer = None


def main(args: list[str] | None = None) -> int:
    return run_node(StretchSim, args)


if __name__ == "__main__":
    sys.exit(main())
