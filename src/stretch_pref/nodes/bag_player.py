"""bag_player: republishes a bag into a live graph, as ``ros2 bag play`` would.

Run by ``stretch-pref bag play BAG``. Serialized bytes go out unchanged on publishers
of the recorded types, with the recorded timing scaled by ``rate`` and the QoS the
recorded publishers offered (latched topics latched again, with every recorded message
in their history). With ``clock_hz`` it publishes the playback time on /clock (best
effort, like a simulator) so nodes with use_sim_time follow the bag's time.

Publishers:
    every played topic (its recorded type): reliable or best effort and transient local or
        volatile as recorded; keep last (1000, or all recorded messages when latched).
    /clock (rosgraph_msgs/Clock, best effort, keep last 1): only with ``clock_hz``.
Subscriptions: none.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import rclpy
from rclpy.node import Node
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    LivelinessPolicy,
    QoSProfile,
    ReliabilityPolicy,
)
from rosbags.interfaces import Qos
from rosgraph_msgs.msg import Clock

from stretch_pref.bags import open_bag
from stretch_pref.bags.playback import CLOCK_TOPIC, catch_up, plan, timeline
from stretch_pref.nodes.common import CLOCK
from stretch_pref.nodes.recorder import message_class

#: Longest single sleep, so Ctrl-C, SIGTERM and /clock ticks are served promptly.
MAX_SLEEP_S = 0.02
#: After a publisher sees its subscriber, the subscriber may not see it yet: wait this long.
SETTLE_S = 0.25


def to_rclpy_qos(profile: Qos) -> QoSProfile:
    """A bag's QoS as an rclpy profile (history, depth, reliability, durability)."""
    history = HistoryPolicy(profile.history.value)
    if history not in (HistoryPolicy.KEEP_LAST, HistoryPolicy.KEEP_ALL):
        history = HistoryPolicy.KEEP_LAST
    return QoSProfile(
        history=history,
        depth=max(1, profile.depth),
        reliability=ReliabilityPolicy(profile.reliability.value),
        durability=DurabilityPolicy(profile.durability.value),
        liveliness=LivelinessPolicy.AUTOMATIC,
    )


def play(
    bag_path: str | Path,
    *,
    rate: float = 1.0,
    topics: Sequence[str] | None = None,
    start_s: float = 0.0,
    loop: bool = False,
    clock_hz: float | None = None,
    delay_s: float = 1.0,
    wait_subscribers: int = 0,
    wait_timeout_s: float = 30.0,
    args: Sequence[str] | None = None,
) -> int:
    """Play a bag until its end (or Ctrl-C / SIGTERM with ``loop``); 0 when it stopped cleanly."""
    bag = open_bag(bag_path)
    schedule = plan(bag, topics=topics, start_s=start_s, clock=clock_hz is not None)
    rclpy.init(args=list(args) if args is not None else None)
    node = Node("bag_player")
    played = 0
    interrupted = False
    try:
        pubs = {
            t.name: node.create_publisher(message_class(t.msgtype), t.name, to_rclpy_qos(t.qos))
            for t in schedule.topics.values()
        }
        clock = _ClockTicker(node, clock_hz, rate) if clock_hz else None
        _sleep_until(time.monotonic() + delay_s, clock, None)
        if wait_subscribers > 0:
            _wait_for_subscribers(pubs, wait_subscribers, wait_timeout_s)
        while True:
            for msg in catch_up(bag, schedule):
                _publish(pubs[msg.topic], msg.data)
                played += 1
            wall0 = time.monotonic()
            if clock is not None:
                clock.start(wall0, schedule.start_ns)
            for msg in timeline(bag, schedule):
                due = wall0 + (msg.log_ns - schedule.start_ns) / 1e9 / rate
                if not _sleep_until(due, clock, node):
                    raise KeyboardInterrupt
                _publish(pubs[msg.topic], msg.data)
                played += 1
            if not loop:
                break
        for pub in pubs.values():  # let reliable subscribers catch up before we go
            if rclpy.ok():
                pub.wait_for_all_acked(rclpy.duration.Duration(seconds=2))
    except KeyboardInterrupt:
        interrupted = True
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        bag.close()
    how = "interrupted" if interrupted else "done"
    print(f"bag play: {how}, {played} messages published", file=sys.stderr, flush=True)
    return 0


class _ClockTicker:
    """Publishes the playback time on /clock at a fixed wall rate."""

    def __init__(self, node: Node, hz: float, rate: float) -> None:
        self._pub = node.create_publisher(Clock, CLOCK_TOPIC, CLOCK)
        self._period = 1.0 / hz
        self._rate = rate
        self._wall0 = time.monotonic()
        self._bag0 = 0
        self._next = self._wall0
        self.running = False

    def start(self, wall0: float, bag0_ns: int) -> None:
        self._wall0, self._bag0, self._next, self.running = wall0, bag0_ns, wall0, True

    def next_due(self) -> float:
        return self._next if self.running else float("inf")

    def tick(self, now: float) -> None:
        stamp = self._bag0 + int((now - self._wall0) * self._rate * 1e9)
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = divmod(stamp, 1_000_000_000)
        _publish(self._pub, msg)
        self._next += self._period
        if self._next < now:  # fell behind (a long pause): do not burst to catch up
            self._next = now + self._period


def _publish(pub: Any, data: Any) -> None:
    """Publish; a context shut down by SIGINT or SIGTERM ends the playback, cleanly."""
    if not rclpy.ok():
        raise KeyboardInterrupt
    try:
        pub.publish(data)
    except Exception:
        if rclpy.ok():
            raise
        raise KeyboardInterrupt from None


def _wait_for_subscribers(pubs: dict, count: int, timeout_s: float) -> None:
    """Block until every publisher is matched by ``count`` subscriptions (or time is up)."""
    deadline = time.monotonic() + timeout_s
    t0 = time.monotonic()
    while any(p.get_subscription_count() < count for p in pubs.values()):
        if time.monotonic() > deadline or not rclpy.ok():
            lonely = [t for t, p in pubs.items() if p.get_subscription_count() < count]
            print(f"bag play: still unmatched: {', '.join(lonely)}", file=sys.stderr)
            return
        time.sleep(0.01)
    time.sleep(SETTLE_S)
    print(f"bag play: matched after {time.monotonic() - t0:.2f} s", file=sys.stderr)


def _sleep_until(due: float, clock: _ClockTicker | None, node: Node | None) -> bool:
    """Sleep until ``due`` (monotonic), ticking /clock; False once rclpy is shut down."""
    while True:
        now = time.monotonic()
        if clock is not None and clock.next_due() <= now:
            clock.tick(now)
            continue
        if now >= due:
            return True
        if node is not None and not rclpy.ok():
            return False
        wake = min(due, clock.next_due() if clock else due, now + MAX_SLEEP_S)
        time.sleep(max(0.0, wake - now))


__all__ = ["play", "to_rclpy_qos"]
