"""graph_monitor: what the launch scripts wait on, as a short-lived rclpy process.

``python -m stretch_pref.nodes.graph_monitor ready NODE [NODE ...] [--timeout S]``
    waits until every named node announced "ready" on /pref/status (latched); prints how
    long it took. Exit 0 when all are ready, 1 on timeout (naming the missing ones).
``python -m stretch_pref.nodes.graph_monitor task-done [--timeout S]``
    waits until /stretch/task_state says the task completed (state ``task_complete``
    true, or ``measured.task_complete`` 1); exit 0, or 1 on timeout.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import rclpy
from rclpy.node import Node
from std_msgs.msg import String

from stretch_pref.contracts.runtime import NodeStatus, TaskState
from stretch_pref.nodes.common import parse_json_message, qos_of


def _spin_until(node: Node, done, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while not done():
        if time.monotonic() > deadline:
            return False
        rclpy.spin_once(node, timeout_sec=0.05)
    return True


def wait_ready(node: Node, names: list[str], timeout: float, out: str | None = None) -> int:
    ready: dict[str, int] = {}

    def on_status(msg: String) -> None:
        try:
            s = parse_json_message(msg.data, NodeStatus)
        except ValueError:
            return
        if s.state == "ready":
            ready[s.node] = s.pid

    node.create_subscription(String, "/pref/status", on_status, qos_of("/pref/status"))
    t0 = time.monotonic()
    ok = _spin_until(node, lambda: all(n in ready for n in names), timeout)
    elapsed = time.monotonic() - t0
    missing = [n for n in names if n not in ready]
    report = json.dumps(
        {"ready": ok, "seconds": round(elapsed, 3), "nodes": ready, "missing": missing}
    )
    if out:  # a file of its own: DDS may print warnings on stdout
        with open(out, "w", encoding="utf-8") as f:
            f.write(report + "\n")
    print(report)
    return 0 if ok else 1


def task_complete(state: TaskState) -> bool:
    return bool(state.state.get("task_complete")) or state.measured.get("task_complete", 0.0) >= 1.0


def wait_task_done(node: Node, timeout: float) -> int:
    last: list[TaskState] = []

    def on_state(msg: String) -> None:
        try:
            last[:] = [parse_json_message(msg.data, TaskState)]
        except ValueError:
            return

    node.create_subscription(String, "/stretch/task_state", on_state, qos_of("/stretch/task_state"))
    ok = _spin_until(node, lambda: bool(last) and task_complete(last[0]), timeout)
    stamp = last[0].stamp if last else None
    print(json.dumps({"task_complete": ok, "sim_time_s": stamp}))
    return 0 if ok else 1


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="graph_monitor", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="what", required=True)
    r = sub.add_parser("ready")
    r.add_argument("nodes", nargs="+")
    r.add_argument("--timeout", type=float, default=60.0)
    r.add_argument("--out", default=None, help="also write the JSON report to this file")
    t = sub.add_parser("task-done")
    t.add_argument("--timeout", type=float, default=600.0)
    args = ap.parse_args(argv)
    rclpy.init()
    import uuid

    node = Node(f"graph_monitor_{uuid.uuid4().hex[:6]}")
    try:
        if args.what == "ready":
            return wait_ready(node, args.nodes, args.timeout, args.out)
        return wait_task_done(node, args.timeout)
    except KeyboardInterrupt:
        return 130
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
