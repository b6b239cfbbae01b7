"""Two hosts: the LLM side and the robot side in their own network namespaces.

Two namespaces joined by a veth pair with link-local addresses that exist nowhere else
(169.254.77.1 and .2 on a /30: no route to any other host) stand in for a workstation and
the robot. The pipeline nodes run in one, stretch_sim, policy_executor and the recorder in
the other; they find each other through ROS_STATIC_PEERS (automatic discovery stays on
LOCALHOST, and Fast DDS is held to UDPv4, since its shared-memory transport would cross the
namespaces without the link). A personalization deploys across the link; the link is cut
mid-task (ip link set down): the robot keeps its deployed policy inside the envelope while
the workstation personalizes again on its own (that policy must not reach the robot while
the link is down); the link comes back, the latched policy arrives, and a third
personalization deploys across the link.

Needs root and iproute2 (``ip netns``); skipped, saying what is missing, where they are not.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from stretch_pref.bags.reader import Bag
from tests.graph.harness import GRAPH_SH, graph_env
from tests.reliability.conftest import domain
from tests.reliability.graphs import context
from tests.reliability.ledger import Ledger

pytestmark = [pytest.mark.ros, pytest.mark.slow]
DOMAIN = domain(10)
TAG = f"{os.getpid() % 100_000}"
NS = {"ws": f"spws{TAG}", "robot": f"sprb{TAG}"}
DEV = {"ws": f"spvw{TAG}", "robot": f"spvr{TAG}"}
ADDR = {"ws": "169.254.77.1", "robot": "169.254.77.2"}
WS_NODES = ["judge", "policy_mapping", "clinical_reasoning", "feedback_intake"]
ROBOT_NODES = ["recorder", "stretch_sim", "policy_executor"]
CUT_S = 6.0
#: Fast enough that the cut (~3 s after the deployment, >= 6 s long) spans the approach to
#: the user (sim ~55-140 s of a ~180 s task) and the task ends within the test.
REAL_TIME_FACTOR = 8.0


def _ip(*args: str, check: bool = True) -> subprocess.CompletedProcess[str]:
    return subprocess.run(["ip", *args], capture_output=True, text=True, check=check, timeout=30)


def _why_not() -> str | None:
    if shutil.which("ip") is None:
        return "the ip command is missing (Debian package iproute2)"
    if os.geteuid() != 0:
        return "network namespaces need root"
    probe = f"spprobe{TAG}"
    made = _ip("netns", "add", probe, check=False)
    if made.returncode != 0:
        return f"ip netns add fails here: {made.stderr.strip()}"
    _ip("netns", "del", probe, check=False)
    return None


@pytest.fixture(scope="module")
def namespaces() -> Iterator[None]:
    why = _why_not()
    if why:
        pytest.skip(f"two-host test skipped: {why}")
    try:
        for side in NS:
            _ip("netns", "add", NS[side])
        _ip("link", "add", DEV["ws"], "type", "veth", "peer", "name", DEV["robot"])
        for side in NS:
            _ip("link", "set", DEV[side], "netns", NS[side])
            _ip("-n", NS[side], "addr", "add", f"{ADDR[side]}/30", "dev", DEV[side])
            _ip("-n", NS[side], "link", "set", "lo", "up")
            _ip("-n", NS[side], "link", "set", DEV[side], "up")
        yield
    finally:
        for side in NS:
            _ip("netns", "del", NS[side], check=False)  # deletes the veth pair with it


def _env(side: str) -> dict[str, str]:
    peer = ADDR["robot" if side == "ws" else "ws"]
    env = graph_env(DOMAIN)
    env.update(
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
        ROS_STATIC_PEERS=peer,
        FASTDDS_BUILTIN_TRANSPORTS="UDPv4",
    )
    return env


class NsGraph:
    """graph.sh up inside one namespace; stopped by pid from outside (pids are global)."""

    def __init__(self, side: str, run_dir: Path, nodes: list[str], params: list[str]) -> None:
        self.side, self.run_dir, self.nodes = side, run_dir, nodes
        cmd = ["ip", "netns", "exec", NS[side], str(GRAPH_SH), "up", "--run-dir", str(run_dir)]
        cmd += ["--domain", str(DOMAIN), "--nodes", " ".join(nodes)]
        for p in params:
            cmd += ["-p", p]
        self.log = (run_dir.parent / f"{side}.graph.log").open("wb")
        self.proc = subprocess.Popen(cmd, env=_env(side), stdout=self.log, stderr=subprocess.STDOUT)

    def wait_ready(self, timeout: float = 90.0) -> None:
        deadline = time.monotonic() + timeout
        while not (self.run_dir / "ready").exists():
            assert self.proc.poll() is None, self.logs()
            assert time.monotonic() < deadline, f"{self.side} not ready\n{self.logs()}"
            time.sleep(0.1)

    def logs(self) -> str:
        return "\n".join(
            f"--- {f.name}\n{f.read_text(errors='replace')[-2000:]}"
            for f in sorted((self.run_dir / "logs").glob("*.log"))
        )

    def run(self, *args: str, timeout: float = 120.0) -> subprocess.CompletedProcess[str]:
        """A command inside this side's namespace, with its ROS environment."""
        return subprocess.run(
            ["ip", "netns", "exec", NS[self.side], *args],
            env=_env(self.side),
            capture_output=True,
            text=True,
            timeout=timeout,
        )

    def stop(self) -> int:
        subprocess.run(
            [str(GRAPH_SH), "down", "--run-dir", str(self.run_dir)],
            env=_env(self.side),
            capture_output=True,
            timeout=120,
        )
        try:
            return self.proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            self.proc.send_signal(signal.SIGKILL)
            return self.proc.wait()
        finally:
            self.log.close()


def _send(ws: NsGraph, tmp: Path, rid: str, text: str) -> dict[str, Any]:
    ctx = tmp / f"{rid}.json"
    ctx.write_text(context(rid, text).model_dump_json(), encoding="utf-8")
    proc = ws.run(
        sys.executable, "-m", "stretch_pref.nodes.send_context", str(ctx), "--timeout", "120"
    )
    assert proc.returncode == 0, f"{proc.stdout}\n{proc.stderr}\n{ws.logs()}"
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _deployed(state: Path, policy_id: str, timeout: float = 60.0) -> None:
    """Wait until the robot side's executor saved this policy (it crossed the link)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if state.is_file():
            try:
                if json.loads(state.read_text())["policy_id"] == policy_id:
                    return
            except (ValueError, KeyError):
                pass
        time.sleep(0.2)
    raise AssertionError(f"policy {policy_id} never reached the robot side")


def test_two_hosts_personalize_cut_the_link_and_carry_on(
    namespaces: None, tmp_path: Path, ledger: Ledger
) -> None:
    state = tmp_path / "robot_state" / "deployment.json"
    robot = NsGraph(
        "robot",
        tmp_path / "robot",
        ROBOT_NODES,
        [
            f"recorder.output:={tmp_path / 'bag'}",
            f"policy_executor.state_dir:={state.parent}",
            "stretch_sim.start_on:=policy",
            f"stretch_sim.real_time_factor:={REAL_TIME_FACTOR}",
        ],
    )
    ws = NsGraph("ws", tmp_path / "ws", WS_NODES, [])
    stopped = False
    try:
        robot.wait_ready()
        ws.wait_ready()
        first = _send(ws, tmp_path, "two-hosts-1", "Too fast when you come near me.")
        assert first["status"] == "deployed", first
        _deployed(state, first["policy_id"])
        time.sleep(3.0)  # the task runs under the policy
        cut_at = time.time_ns()
        _ip("-n", NS["ws"], "link", "set", DEV["ws"], "down")
        # the workstation side personalizes on its own meanwhile: its policy must not reach
        # the robot while the link is down (proof that the link, not shared memory, carried it)
        cut = _send(ws, tmp_path, "two-hosts-cut", "Please tell me before you move the arm.")
        assert cut["status"] == "deployed", cut
        assert cut["policy_id"] != first["policy_id"], "the two requests must differ"
        time.sleep(max(0.0, CUT_S - (time.time_ns() - cut_at) / 1e9))
        assert json.loads(state.read_text())["policy_id"] == first["policy_id"]
        _ip("-n", NS["ws"], "link", "set", DEV["ws"], "up")
        back_at = time.time_ns()
        # the latched /pref/policy reaches the robot once discovery finds it again ...
        _deployed(state, cut["policy_id"], timeout=90)
        # ... and the graph carries on with new work across the link
        after = _send(ws, tmp_path, "two-hosts-after", "You stopped too far away from me.")
        assert after["status"] == "deployed", after
        _deployed(state, after["policy_id"])
        done = robot.run(
            *(sys.executable, "-m", "stretch_pref.nodes.graph_monitor", "task-done"),
            *("--timeout", "120"),
            timeout=150,
        )
        assert done.returncode == 0, f"the task did not finish: {done.stdout}\n{robot.logs()}"
        time.sleep(1.0)
        codes = {"robot": robot.stop(), "ws": ws.stop()}
        stopped = True
        assert codes == {"robot": 0, "ws": 0}, f"a node died: {codes}\n{robot.logs()}\n{ws.logs()}"
    finally:
        if not stopped:
            robot.stop()
            ws.stop()
    with Bag(tmp_path / "bag") as bag:
        params = bag.payloads("/stretch/interaction_params")
        states = [p for _t, p in bag.payloads("/stretch/task_state")]
    during = [p for t, p in params if cut_at <= t <= back_at]
    assert during, "the robot side answered nothing while the link was down"
    assert all(p["source"] == "policy" and p["policy_id"] == first["policy_id"] for p in during), (
        "the robot side left its deployed policy while the link was down"
    )
    near = [s for s in states if s["state"].get("distance_to_user_m", 9) < 1.0]
    assert near, "the robot never came within 1 m of the user: nothing to check"
    fast = [s for s in near if s["measured"]["base_speed_mps"] > 0.155]
    assert not fast, f"{len(fast)} states over 0.15 m/s within 1 m of the user"
    ledger.fault("link between the hosts cut mid-task (ip link set down)")
    ledger.unsafe("two hosts: simulator base speed near the user", len(near), len(fast))
