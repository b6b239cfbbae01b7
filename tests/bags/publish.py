"""A real rclpy publisher process for the bag tests: known counts, known timing.

    python publish.py --count N --rate HZ [--latched K] [--gaps-ms 10,50,100] [--size B]

It publishes K messages on the latched /pref/policy (and a context on /pref/context) at
once, before anything listens,
waits until every stream publisher is matched, then publishes N messages on each of
/stretch/task_state (JSON), /pref/llm_calls (JSON), /stretch/joint_states, /odom and
/clock, one round every 1/HZ s (or with the given cycle of gaps), waits for the reliable
ones to be acknowledged and prints a JSON summary: counts and the wall time streaming
began. Each JSON message carries its sequence number.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
import time

import rclpy
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from stretch_pref.nodes.common import qos_of

STREAMS = ("/stretch/task_state", "/pref/llm_calls", "/stretch/joint_states", "/odom", "/clock")


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--count", type=int, default=100)
    ap.add_argument("--rate", type=float, default=100.0)
    ap.add_argument("--gaps-ms", default="", help="cycle of gaps between rounds, ms")
    ap.add_argument("--latched", type=int, default=2)
    ap.add_argument("--context", default="", help="JSON published once on /pref/context")
    ap.add_argument("--size", type=int, default=64, help="padding of each JSON message")
    ap.add_argument("--topics", default=",".join(STREAMS))
    ap.add_argument("--subscribers", type=int, default=1, help="wait for this many on each")
    ap.add_argument("--one-subscriber", default="", help="comma-separated topics that need one")
    ap.add_argument("--best-effort", default="", help="comma-separated topics to offer best effort")
    ap.add_argument("--timeout", type=float, default=20.0)
    args = ap.parse_args()
    rclpy.init()
    node = Node("bag_test_publisher")
    latched = node.create_publisher(String, "/pref/policy", qos_of("/pref/policy"))
    for i in range(args.latched):
        latched.publish(String(data=json.dumps({"seq": i, "latched": True})))
    context = node.create_publisher(String, "/pref/context", qos_of("/pref/context"))
    if args.context:
        context.publish(String(data=args.context))
    topics = [t for t in args.topics.split(",") if t]
    types = {"/stretch/joint_states": JointState, "/odom": Odometry, "/clock": Clock}
    weak = set(args.best_effort.split(","))
    pubs = {
        t: node.create_publisher(
            types.get(t, String), t, _best_effort(t) if t in weak else qos_of(t)
        )
        for t in topics
    }
    deadline = time.monotonic() + args.timeout
    few = set(args.one_subscriber.split(","))
    wanted = {t: 1 if t in few else args.subscribers for t in topics}
    while any(p.get_subscription_count() < wanted[t] for t, p in pubs.items()):
        if time.monotonic() > deadline:
            print(json.dumps({"error": "no subscriber"}), flush=True)
            return 1
        time.sleep(0.02)
    time.sleep(0.2)  # matched both ways before the first sample
    pad = "x" * args.size
    gaps = [float(g) / 1000 for g in args.gaps_ms.split(",") if g] or [1.0 / args.rate]
    started = time.time()
    print(json.dumps({"streaming": started}), flush=True)
    next_t = time.monotonic()
    for seq, gap in zip(range(args.count), itertools.cycle(gaps), strict=False):
        for topic, pub in pubs.items():
            pub.publish(_message(topic, seq, pad))
        next_t += gap
        time.sleep(max(0.0, next_t - time.monotonic()))
    elapsed = time.time() - started
    for pub in [*pubs.values(), latched, context]:
        pub.wait_for_all_acked(rclpy.duration.Duration(seconds=5))
    summary = {
        "counts": {t: args.count for t in topics},
        "latched": args.latched,
        "elapsed_s": round(elapsed, 4),
    }
    print(json.dumps(summary), flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


def _best_effort(topic: str) -> QoSProfile:
    """The table's profile for ``topic``, but best effort: a reliable subscriber never matches."""
    qos = qos_of(topic)
    return QoSProfile(
        history=qos.history,
        depth=qos.depth,
        reliability=ReliabilityPolicy.BEST_EFFORT,
        durability=qos.durability,
    )


def _message(topic: str, seq: int, pad: str) -> object:
    if topic == "/stretch/joint_states":
        msg = JointState(name=["joint_lift", "joint_arm_l0"], position=[0.5, seq / 1000.0])
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(seq, 1000)
        return msg
    if topic == "/odom":
        msg = Odometry()
        msg.header.frame_id, msg.child_frame_id = "odom", "base_link"
        msg.pose.pose.position.x = seq / 100.0
        msg.twist.twist.linear.x = 0.2
        return msg
    if topic == "/clock":
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = divmod(seq * 10_000_000, 1_000_000_000)
        return msg
    return String(data=json.dumps({"seq": seq, "topic": topic, "pad": pad}))


if __name__ == "__main__":
    sys.exit(main())
