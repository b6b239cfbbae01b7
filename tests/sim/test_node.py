"""The stretch_sim node as a real process (graph.sh), talked to by a probe node.

One graph runs stretch_sim with the real policy_executor and a deployed policy, as fast as
possible, to the end of the task; another runs stretch_sim alone, slowly, to exercise the
safe fallback, bad input and the services. Each has its own ROS_DOMAIN_ID (held by a lock
file while it runs), localhost-only discovery, and is stopped by pid.
"""

from __future__ import annotations

import json
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool, Trigger

from stretch_pref.contracts import PolicySet
from stretch_pref.defaults import default_vocabulary
from stretch_pref.nodes.common import qos_of
from stretch_pref.policy.checker import check
from tests.domain_lock import lock_domain
from tests.graph.harness import Graph, Probe

pytestmark = [pytest.mark.ros, pytest.mark.slow]
WITH_EXECUTOR, ALONE = 64, 65
DRIVER_JOINTS = {
    "joint_lift",
    "joint_arm_l0",
    "joint_arm_l1",
    "joint_arm_l2",
    "joint_arm_l3",
    "joint_wrist_yaw",
    "joint_wrist_pitch",
    "joint_wrist_roll",
    "joint_gripper_finger_left",
    "joint_gripper_finger_right",
    "joint_head_pan",
    "joint_head_tilt",
}


def _ready(g: Graph) -> None:
    """graph.sh's ready signal; Fast DDS may print shared-memory warnings into its file."""
    try:
        g.wait_ready(timeout=90)
    except json.JSONDecodeError:
        assert (g.run_dir / "ready").exists()


class SimProbe(Probe):
    """The harness probe, plus the simulator's non-JSON topics and the driver's services."""

    def __init__(self, domain: int) -> None:
        super().__init__(
            domain,
            ["/stretch/task_state", "/stretch/notification", "/pref/errors", "/pref/status"],
        )
        self.joints: list[JointState] = []
        self.odom: list[Odometry] = []
        self.clock: list[float] = []
        n = self.node
        n.create_subscription(
            JointState, "/stretch/joint_states", self.joints.append, qos_of("/stretch/joint_states")
        )
        n.create_subscription(Odometry, "/odom", self.odom.append, qos_of("/odom"))
        n.create_subscription(
            Clock,
            "/clock",
            lambda m: self.clock.append(m.clock.sec + m.clock.nanosec * 1e-9),
            qos_of("/clock"),
        )

    def states(self) -> list[dict[str, Any]]:
        return self.json("/stretch/task_state")

    def last_state(self) -> dict[str, Any]:
        self.spin_until(lambda: bool(self.received["/stretch/task_state"]), 30, "a task state")
        return self.states()[-1]

    def wait_state(self, ok: Any, timeout: float, what: str) -> dict[str, Any]:
        start = len(self.received["/stretch/task_state"])

        def found() -> bool:
            return any(ok(json.loads(m)) for m in self.received["/stretch/task_state"][start:])

        self.spin_until(found, timeout, what)
        return next(
            s for s in map(json.loads, self.received["/stretch/task_state"][start:]) if ok(s)
        )

    def answer_until(self, levels: dict[str, str], ok: Any, timeout: float) -> dict[str, Any]:
        """Answer each new task state with ActiveParameters of ``levels`` until ``ok``."""
        self.wait_subscribers("/stretch/interaction_params")
        seen = len(self.received["/stretch/task_state"])
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.01)
            fresh = self.received["/stretch/task_state"][seen:]
            seen += len(fresh)
            for raw in fresh:
                s = json.loads(raw)
                if ok(s):
                    return s
                answer = {
                    "stamp": s["stamp"],
                    "seq": s["seq"],
                    "source": "policy",
                    "levels": levels,
                }
                self.publish("/stretch/interaction_params", json.dumps(answer))
        raise TimeoutError(f"timed out after {timeout}s answering task states")

    def call(self, srv: Any, name: str, request: Any) -> Any:
        client = self.node.create_client(srv, name)
        self.spin_until(lambda: client.service_is_ready(), 15, f"service {name}")
        future = client.call_async(request)
        self.spin_until(future.done, 15, f"answer of {name}")
        return future.result()


@pytest.fixture
def executor_graph(tmp_path: Path) -> Iterator[tuple[Graph, SimProbe]]:
    lock = lock_domain(WITH_EXECUTOR, timeout_s=600)
    # The executor starts with a deployment it saved earlier: constant levels, in force from
    # the simulator's first task state on.
    state = tmp_path / "executor"
    state.mkdir()
    (state / "deployment.json").write_text(_deployment("high", "low", "low"))
    g = Graph(
        tmp_path / "run",
        WITH_EXECUTOR,
        ["policy_executor", "stretch_sim"],
        params=[
            "stretch_sim.real_time_factor:=0.0",
            "stretch_sim.rate:=5.0",
            "stretch_sim.objects:=[plate]",
            f"policy_executor.state_dir:={state}",
        ],
    )
    probe = SimProbe(WITH_EXECUTOR)
    try:
        _ready(g)
        yield g, probe
    finally:
        probe.close()
        assert g.stop() == 0, g.logs()
        lock.close()


@pytest.fixture
def sim_alone(tmp_path: Path) -> Iterator[tuple[Graph, SimProbe]]:
    lock = lock_domain(ALONE, timeout_s=600)
    probe = SimProbe(ALONE)  # listening before the simulator starts: its first words count
    g = Graph(
        tmp_path / "run",
        ALONE,
        ["stretch_sim"],
        params=["stretch_sim.real_time_factor:=3.0", "stretch_sim.params_timeout_s:=2.0"],
    )
    try:
        _ready(g)
        yield g, probe
    finally:
        probe.close()
        assert g.stop() == 0, g.logs()
        lock.close()


def _deployment(speed: str, standoff: str, notify: str) -> str:
    vocab = default_vocabulary()
    policy = PolicySet.model_validate(
        {
            "trees": [
                {"parameter": "movement_speed", "root": {"level": speed}},
                {"parameter": "standoff_distance", "root": {"level": standoff}},
                {"parameter": "notification_frequency", "root": {"level": notify}},
            ]
        }
    )
    return json.dumps(
        {
            "request_id": "sim-test",
            "candidate": 0,
            "policy_id": policy.policy_id(),
            "policy": policy.model_dump(mode="json"),
            "vocabulary": vocab.model_dump(mode="json"),
            "score": check(policy, vocab).model_dump(mode="json"),
        }
    )


def test_the_executors_levels_drive_the_simulated_task(executor_graph) -> None:
    _g, probe = executor_graph
    probe.wait_state(lambda s: s["measured"]["task_complete"] >= 1, 240, "the task to complete")
    states = probe.states()
    by_phase: dict[str, list[dict[str, Any]]] = {}
    for s in states:
        by_phase.setdefault(s["state"]["task_phase"], []).append(s)
    transport = by_phase["transport_object"]
    # The deployed high speed, measured: faster than the safe level could ever go...
    assert max(s["measured"]["base_speed_mps"] for s in transport) > 0.25
    # ...but never more than the level, nor the envelope's 0.15 m/s within 1 m of the user.
    for s in states:
        assert s["measured"]["base_speed_mps"] <= 0.305
        if s["state"]["distance_to_user_m"] < 1.0:
            assert s["measured"]["base_speed_mps"] <= 0.155
    placing = by_phase["place_object"]
    assert min(s["state"]["distance_to_user_m"] for s in placing) == pytest.approx(0.35, abs=0.05)
    assert any(
        s["state"]["carrying_object"] and s["state"]["object_name"] == "plate" for s in transport
    )
    seqs = [s["seq"] for s in states]
    assert seqs == sorted(seqs)
    # The real driver's names and frames, in sim time.
    assert set(probe.joints[-1].name) >= DRIVER_JOINTS
    assert probe.odom[-1].header.frame_id == "odom" and probe.odom[-1].child_frame_id == "base_link"
    # /clock is best effort (as rclpy's TimeSource subscribes): it may arrive out of order
    # while discovery settles, but it runs on and ends at the latest time.
    assert probe.clock[-1] == max(probe.clock) > 60.0
    # Low notifications once the policy ran: its start and end (and nothing in between).
    said = probe.json("/stretch/notification")
    assert said[-1]["reason"] == "task_end"
    assert not [n for n in said if n["level"] == "low" and n["reason"] == "phase_start"]


def test_safe_levels_bad_input_staleness_and_the_services(sim_alone) -> None:
    g, probe = sim_alone
    try:
        _safe_levels_bad_input_staleness_and_the_services(probe)
    except TimeoutError as exc:
        last = [(s["stamp"], s["state"]["task_phase"], s["measured"]) for s in probe.states()[-3:]]
        raise AssertionError(f"{exc}; last states {last}\n{g.logs()}") from None


def _safe_levels_bad_input_staleness_and_the_services(probe: SimProbe) -> None:
    # No interaction parameters: the safe levels, and the robot says so.
    first = probe.last_state()
    assert first["measured"]["safe_fallback"] == 1.0
    probe.spin_until(
        lambda: any(n["reason"] == "safety" for n in probe.json("/stretch/notification")),
        20,
        "the safe-levels notice",
    )
    notice = next(n for n in probe.json("/stretch/notification") if n["reason"] == "safety")
    assert "no interaction parameters" in notice["text"]
    # Invalid JSON is reported on /pref/errors and never applied.
    probe.wait_subscribers("/stretch/interaction_params")
    probe.publish("/stretch/interaction_params", '{"levels": {"movement_speed": "high"')
    probe.spin_until(
        lambda: any(
            e["node"] == "stretch_sim" and e["source"] == "/stretch/interaction_params"
            for e in probe.json("/pref/errors")
        ),
        20,
        "an error report",
    )
    assert probe.last_state()["measured"]["safe_fallback"] == 1.0
    # Fresh parameters are used: the probe answers every task state, as the executor would.
    levels = {"movement_speed": "high", "standoff_distance": "low", "notification_frequency": "low"}
    used = probe.answer_until(levels, lambda s: s["measured"]["safe_fallback"] == 0.0, 20)
    # When they stop coming, back to the safe levels after the timeout, said aloud.
    probe.wait_state(
        lambda s: s["measured"]["safe_fallback"] == 1.0 and s["stamp"] > used["stamp"] + 2.0,
        30,
        "the fallback after the timeout",
    )
    probe.spin_until(
        lambda: any("s old" in n["text"] for n in probe.json("/stretch/notification")),
        10,
        "the stale notice",
    )
    # Runstop: the robot holds; off: it carries on.
    assert probe.call(SetBool, "/runstop", SetBool.Request(data=True)).success
    held = probe.wait_state(
        lambda s: s["measured"]["stopped"] == 1.0 and s["measured"]["base_speed_mps"] < 1e-3,
        20,
        "a stopped robot",
    )
    assert probe.call(SetBool, "/runstop", SetBool.Request(data=False)).success
    probe.wait_state(lambda s: s["measured"]["stopped"] == 0.0, 20, "the robot carrying on")
    # Stow: the arm folds in (and the robot holds); home: back to the start.
    assert probe.call(Trigger, "/stow_the_robot", Trigger.Request()).success
    stowed = probe.wait_state(
        lambda s: s["measured"]["stopped"] == 1.0 and s["measured"]["arm_extension_m"] < 0.005,
        30,
        "a stowed arm",
    )
    assert stowed["stamp"] >= held["stamp"]
    res = probe.call(Trigger, "/home_the_robot", Trigger.Request())
    assert res.success and "home" in res.message
    home = probe.wait_state(
        lambda s: (
            s["state"]["task_phase"] == "navigate_to_counter"
            and abs(s["measured"]["base_x_m"]) < 0.05
            and s["measured"]["stopped"] == 0.0
        ),
        20,
        "the task starting again at home",
    )
    assert home["stamp"] > stowed["stamp"]  # simulated time never runs back
    assert probe.call(Trigger, "/stop_the_robot", Trigger.Request()).success
    probe.wait_state(lambda s: s["measured"]["stopped"] == 1.0, 20, "a stopped robot")
