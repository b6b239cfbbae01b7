"""Real multi-process graphs for tests: graph.sh starts them, a probe node talks to them.

Each graph gets its own ROS_DOMAIN_ID and run directory, localhost-only discovery, and is
stopped by pid (graph.sh down, then a check that no process it started is left).
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from collections import defaultdict
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import rclpy
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.subscription import Subscription
from std_msgs.msg import String

from stretch_pref.nodes.common import TOPICS, qos_of

REPO = Path(__file__).resolve().parents[2]
GRAPH_SH = REPO / "ros_ws" / "scripts" / "graph.sh"


def graph_env(domain: int) -> dict[str, str]:
    env = dict(os.environ)
    env.update(
        ROS_DOMAIN_ID=str(domain),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
        PYTHON=sys.executable,
        LITELLM_LOCAL_MODEL_COST_MAP="True",
        LITELLM_OFFLINE_MODE="true",
        STOP_GRACE_S="5",
    )
    return env


class Graph:
    """A graph.sh supervisor and its nodes, in the background."""

    def __init__(
        self,
        run_dir: Path,
        domain: int,
        nodes: Iterable[str],
        params: Iterable[str] = (),
        respawn: Iterable[str] = (),
        respawn_delay_s: float = 0.0,
    ) -> None:
        self.run_dir, self.domain, self.nodes = run_dir, domain, list(nodes)
        args = [
            str(GRAPH_SH),
            "up",
            "--run-dir",
            str(run_dir),
            "--domain",
            str(domain),
            "--nodes",
            " ".join(self.nodes),
        ]
        if respawn:
            args += ["--respawn", " ".join(respawn), "--respawn-delay", str(respawn_delay_s)]
        for p in params:
            args += ["-p", p]
        self.proc = subprocess.Popen(
            args, env=graph_env(domain), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
        )
        self._started_pids: set[int] = set()

    def wait_ready(self, timeout: float = 60.0) -> dict[str, Any]:
        deadline = time.monotonic() + timeout
        ready = self.run_dir / "ready"
        while not ready.exists():
            if self.proc.poll() is not None:
                raise RuntimeError(
                    f"graph.sh exited {self.proc.returncode}: {self.output()}\n{self.logs()}"
                )
            if time.monotonic() > deadline:
                raise TimeoutError(f"graph not ready in {timeout}s\n{self.logs()}")
            time.sleep(0.05)
        self._started_pids = {self.pid(n) for n in self.nodes}
        return json.loads(ready.read_text())

    def pid(self, node: str) -> int:
        return int((self.run_dir / "pids" / f"{node}.pid").read_text())

    def logs(self) -> str:
        out = []
        for log in sorted((self.run_dir / "logs").glob("*.log")):
            out.append(f"--- {log.name}\n{log.read_text()[-3000:]}")
        return "\n".join(out)

    def output(self) -> str:
        if self.proc.stdout is None or self.proc.poll() is None:
            return ""
        return self.proc.stdout.read()

    def stop(self) -> int:
        for node in self.nodes:
            with contextlib.suppress(OSError, ValueError):
                self._started_pids.add(self.pid(node))
        subprocess.run(
            [str(GRAPH_SH), "down", "--run-dir", str(self.run_dir)],
            env=graph_env(self.domain),
            capture_output=True,
            timeout=120,
        )
        try:
            code = self.proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            self.proc.send_signal(signal.SIGKILL)
            code = self.proc.wait()
        left = [p for p in self._started_pids if _alive(p)]
        for p in left:
            os.kill(p, signal.SIGKILL)
        assert not left, f"graph.sh left processes behind: {left}"
        return code


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie is not running
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split()[2] != "Z"
    except OSError:
        return False


class Probe:
    """An in-test rclpy node on the graph's domain: publish JSON, collect every topic."""

    def __init__(self, domain: int, topics: Iterable[str] = ()) -> None:
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = Node(f"probe_{os.getpid()}", context=self.context)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.received: dict[str, list[str]] = defaultdict(list)
        self.stamps: dict[str, list[float]] = defaultdict(list)
        self._pubs: dict[str, Any] = {}
        for topic in topics:
            self.listen(topic)

    def listen(self, topic: str, qos: QoSProfile | None = None) -> Subscription:
        """Keep every message on ``topic`` (and when it came), with the topic's QoS or ``qos``."""

        def on(msg: String, topic: str = topic) -> None:
            self.received[topic].append(msg.data)
            self.stamps[topic].append(time.monotonic())

        return self.node.create_subscription(String, topic, on, qos or qos_of(topic))

    def publish(self, topic: str, data: str) -> None:
        if topic not in self._pubs:
            self._pubs[topic] = self.node.create_publisher(String, topic, qos_of(topic))
        self._pubs[topic].publish(String(data=data))

    def wait_subscribers(self, topic: str, timeout: float = 10.0) -> None:
        if topic not in self._pubs:
            self._pubs[topic] = self.node.create_publisher(String, topic, qos_of(topic))
        self.spin_until(
            lambda: self._pubs[topic].get_subscription_count() > 0,
            timeout,
            f"a subscriber on {topic}",
        )

    def spin_until(self, done: Callable[[], bool], timeout: float, what: str = "condition") -> None:
        deadline = time.monotonic() + timeout
        while not done():
            if time.monotonic() > deadline:
                raise TimeoutError(f"timed out after {timeout}s waiting for {what}")
            self.executor.spin_once(timeout_sec=0.02)

    def spin_for(self, seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.02)

    def json(self, topic: str) -> list[Any]:
        """The valid JSON messages received on ``topic`` (malformed ones are skipped)."""
        out = []
        for d in self.received[topic]:
            try:
                out.append(json.loads(d))
            except ValueError:
                continue
        return out

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


__all__ = ["GRAPH_SH", "REPO", "TOPICS", "Graph", "Probe", "graph_env"]
