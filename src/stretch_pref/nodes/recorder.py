"""recorder: every topic of the graph into a rosbag2 MCAP bag under bags/<timestamp>/.

Messages are taken as serialized bytes (``raw=True``) and written unchanged, stamped with
their receive time on the system clock (the bag's log time, as ``ros2 bag record`` does:
monotonic across sim resets; sim time stays in the payloads' own stamps). Each topic's
connection records the QoS its publishers offered, so ``bag play`` restores them. The bag
is complete (metadata.yaml, MCAP summary and footer) after SIGINT or SIGTERM; after a
SIGKILL ``stretch-pref bag recover`` restores all but the last ``flush_interval_s``.

Parameters (read only):
    bag_dir (str, "bags"): a new directory <YYYYmmdd-HHMMSS> is made under it.
    output (str, ""): the exact bag directory instead (it must not exist yet).
    topics (str[], all of TOPICS): what to record: topic names of the graph's table, or
        "name:pkg/msg/Type" for any other topic.
    exclude_topics (str[], []): topics left out entirely.
    redact_topics (str[], []): JSON topics whose clinical text is replaced by "[redacted]"
        before it is written (e.g. /pref/context, /pref/feedback, /pref/beliefs,
        /pref/llm_calls); the payload stays valid JSON.
    flush_interval_s (float, 1.0, 0.05-60): chunks are closed and flushed this often.
    compression (str, "none"): "zstd" compresses each MCAP chunk (JSON shrinks ~10x).
    discovery_period_s (float, 0.5, 0.05-10): how often publishers' QoS are checked.
Subscriptions (raw=True; one per recorded topic):
    transient-local topics of the graph's table (/pref/context, /pref/policy,
        /stretch/interaction_params, ...): reliable, transient local, keep all, so messages
        published before the recorder started are captured.
    /clock (rosgraph_msgs/Clock): best effort, keep all.
    every other topic (std_msgs/String JSON, sensor_msgs/JointState, nav_msgs/Odometry):
        reliable, volatile, keep all.
    A subscription is remade best effort (or volatile) when a publisher offers only that.
Publishers:
    /pref/status (std_msgs/String, NodeStatus JSON, latched): ready, with the bag path.
    /pref/errors (std_msgs/String, ErrorReport JSON, reliable stream): invalid parameters,
        topics it could not record.
"""

from __future__ import annotations

import importlib
import json
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any

from rcl_interfaces.msg import ParameterDescriptor, ParameterType
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import ParameterUninitializedException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import (
    QoSDurabilityPolicy,
    QoSHistoryPolicy,
    QoSProfile,
    QoSReliabilityPolicy,
)
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
)

from stretch_pref.bags.cdr import decode_string, encode_string
from stretch_pref.bags.qos import qos_time
from stretch_pref.bags.redact import redact_json
from stretch_pref.bags.writer import BagWriter, typestore
from stretch_pref.nodes.common import (
    RECORD,
    TOPICS,
    ErrorReporter,
    StatusPublisher,
    declare,
    in_range,
    one_of,
    run_node,
    startup_errors,
)

STRING = "std_msgs/msg/String"


@dataclass
class _Recorded:
    """One recorded topic: its type, the subscription's QoS, and the live subscription."""

    name: str
    msgtype: str
    qos: QoSProfile
    redact: bool
    offered: QoSProfile  # what its publishers are expected to offer (the graph's table)
    subscription: Any = None


def subscription_qos(expected: QoSProfile) -> QoSProfile:
    """Keep-all, with the reliability and durability the graph's table gives the topic."""
    return QoSProfile(
        history=QoSHistoryPolicy.KEEP_ALL,
        reliability=expected.reliability,
        durability=expected.durability,
    )


def to_bag_qos(profile: QoSProfile) -> Qos:
    """An rclpy profile as the bag stores it (the enums share rmw's numbering)."""
    return Qos(
        history=QosHistory(int(profile.history)),
        depth=int(profile.depth),
        reliability=QosReliability(int(profile.reliability)),
        durability=QosDurability(int(profile.durability)),
        deadline=qos_time(profile.deadline.nanoseconds),
        lifespan=qos_time(profile.lifespan.nanoseconds),
        liveliness=QosLiveliness(int(profile.liveliness)),
        liveliness_lease_duration=qos_time(profile.liveliness_lease_duration.nanoseconds),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions),
    )


def message_class(msgtype: str) -> type:
    """The rclpy message class of "pkg/msg/Type"; ValueError if it is not installed."""
    try:
        pkg, kind, name = msgtype.split("/")
        return getattr(importlib.import_module(f"{pkg}.{kind}"), name)
    except (ValueError, ImportError, AttributeError) as exc:
        raise ValueError(f"message type {msgtype!r} is not installed") from exc


def _declare_list(node: Node, name: str, description: str) -> list[str] | None:
    """A read-only string-array parameter; None when it was not given."""
    descriptor = ParameterDescriptor(
        description=description, type=ParameterType.PARAMETER_STRING_ARRAY, read_only=True
    )
    node.declare_parameter(name, Parameter.Type.STRING_ARRAY, descriptor)
    try:
        return list(node.get_parameter(name).value)
    except ParameterUninitializedException:
        return None


class Recorder(Node):
    """The recorder node (see the module docstring for its parameters, topics and QoS)."""

    def __init__(self) -> None:
        super().__init__("recorder")
        self.errors = ErrorReporter(self)
        self.status = StatusPublisher(self)
        bag_dir = declare(self, "bag_dir", "bags", "parent of the new bag", read_only=True)
        output = declare(self, "output", "", "exact bag directory", read_only=True)
        flush_s = declare(
            self, "flush_interval_s", 1.0, "chunk flush period", in_range(0.05, 60), read_only=True
        )
        discovery_s = declare(
            self, "discovery_period_s", 0.5, "QoS check period", in_range(0.05, 10), read_only=True
        )
        compression = declare(
            self,
            "compression",
            "none",
            "MCAP chunk compression",
            one_of("none", "zstd"),
            read_only=True,
        )
        wanted = _declare_list(self, "topics", "topics to record (default: the graph's table)")
        excluded = set(_declare_list(self, "exclude_topics", "topics left out") or [])
        redacted = set(_declare_list(self, "redact_topics", "JSON topics to redact") or [])
        problems = list(startup_errors(self))
        self.topics = self._plan(wanted, excluded, redacted, problems)
        self.path = Path(output) if output else _new_bag_path(Path(bag_dir))
        for problem in problems:
            self.errors.report("parameters", problem)
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.writer = BagWriter(
                self.path,
                flush_interval_s=float(flush_s),
                compression=str(compression),
                custom_data={
                    "stretch_pref.recorder": json.dumps(
                        {
                            "topics": sorted(self.topics),
                            "redacted": sorted(t for t, r in self.topics.items() if r.redact),
                            "started": time.time(),
                        }
                    )
                },
            )
        except Exception as exc:
            self.errors.report("output", f"cannot create bag {self.path}: {exc}", kind="rejected")
            self.get_logger().fatal(f"cannot create bag {self.path}: {exc}")
            raise SystemExit(2) from exc
        for topic in self.topics.values():
            self._subscribe(topic)
        steady = Clock(clock_type=ClockType.STEADY_TIME)  # not sim time: /clock may never come
        self.create_timer(float(flush_s), self.writer.flush, clock=steady)
        self.create_timer(float(discovery_s), self._adapt_qos, clock=steady)
        self.get_logger().info(f"recording {len(self.topics)} topics to {self.path}")
        self.status.announce("ready", f"recording {len(self.topics)} topics to {self.path}")

    def _plan(
        self,
        wanted: list[str] | None,
        excluded: set[str],
        redacted: set[str],
        problems: list[str],
    ) -> dict[str, _Recorded]:
        """What to record, from the parameters; a bad entry is reported and skipped."""
        plan: dict[str, _Recorded] = {}
        entries = list(TOPICS) if wanted is None else wanted
        for entry in entries:
            name, _, msgtype = entry.partition(":")
            name = name.strip()
            if name in excluded:
                continue
            known = TOPICS.get(name)
            if not msgtype:
                if known is None:
                    problems.append(f"topics: {name!r} is not in the graph's table; give name:type")
                    continue
                msgtype = known.msg_type
            try:
                message_class(msgtype)
                if msgtype not in typestore().fielddefs:
                    raise ValueError(f"{msgtype} is not a ROS 2 Jazzy type")
            except ValueError as exc:
                problems.append(f"topics: {name}: {exc}")
                continue
            expected = known.qos if known is not None else RECORD
            plan[name] = _Recorded(
                name, msgtype, subscription_qos(expected), name in redacted, expected
            )
        for name in sorted(redacted - set(plan)):
            problems.append(f"redact_topics: {name} is not recorded")
        for name, topic in plan.items():
            if topic.redact and topic.msgtype != STRING:
                problems.append(f"redact_topics: {name} is not a JSON topic; recorded as is")
                topic.redact = False
        return plan

    def _subscribe(self, topic: _Recorded) -> None:
        topic.subscription = self.create_subscription(
            message_class(topic.msgtype), topic.name, self._on_message(topic), topic.qos, raw=True
        )

    def _on_message(self, topic: _Recorded) -> Callable[[bytes], None]:
        def on_message(data: bytes) -> None:
            stamp = time.time_ns()
            try:
                if not self.writer.has_topic(topic.name):
                    offered = [to_bag_qos(i.qos_profile) for i in self._publishers_of(topic.name)]
                    self.writer.add_topic(
                        topic.name, topic.msgtype, offered or [to_bag_qos(topic.offered)]
                    )
                if topic.redact:
                    data = _redact(data)
                self.writer.write(topic.name, stamp, data)
            except Exception as exc:  # one bad message must not end the recording
                self.errors.report(topic.name, f"not recorded: {exc}", kind="internal")

        return on_message

    def _publishers_of(self, name: str) -> list[Any]:
        own = self.get_name()
        return [i for i in self.get_publishers_info_by_topic(name) if i.node_name != own]

    def _adapt_qos(self) -> None:
        """Remake a subscription that a publisher's weaker QoS would never match."""
        for topic in self.topics.values():
            offered = [i.qos_profile for i in self._publishers_of(topic.name)]
            qos = topic.qos
            weaker = QoSProfile(
                history=QoSHistoryPolicy.KEEP_ALL,
                reliability=qos.reliability,
                durability=qos.durability,
            )
            if qos.reliability == QoSReliabilityPolicy.RELIABLE and any(
                p.reliability == QoSReliabilityPolicy.BEST_EFFORT for p in offered
            ):
                weaker.reliability = QoSReliabilityPolicy.BEST_EFFORT
            if qos.durability == QoSDurabilityPolicy.TRANSIENT_LOCAL and any(
                p.durability == QoSDurabilityPolicy.VOLATILE for p in offered
            ):
                weaker.durability = QoSDurabilityPolicy.VOLATILE
            if (weaker.reliability, weaker.durability) != (qos.reliability, qos.durability):
                self.get_logger().warning(
                    f"{topic.name}: a publisher offers {weaker.reliability.name.lower()} "
                    f"{weaker.durability.name.lower()}; resubscribing to match it"
                )
                self.destroy_subscription(topic.subscription)
                topic.qos = weaker
                self._subscribe(topic)

    def close(self) -> None:
        """Finish the bag (called by run_node after Ctrl-C or SIGTERM)."""
        if self.writer.closed:
            return
        self.writer.close()
        total = sum(self.writer.counts.values())
        print(
            f"recorder: bag {self.path} complete: {total} messages on "
            f"{len(self.writer.counts)} topics",
            file=sys.stderr,
            flush=True,
        )


def _redact(data: bytes) -> bytes:
    try:
        return encode_string(redact_json(decode_string(data)))
    except ValueError:  # not a CDR String or not UTF-8: nothing of it may leak
        return encode_string(redact_json(""))


def _new_bag_path(parent: Path) -> Path:
    base = datetime.now().strftime("%Y%m%d-%H%M%S")
    path, n = parent / base, 1
    while path.exists():
        path, n = parent / f"{base}-{n}", n + 1
    return path


def main(args: list[str] | None = None) -> int:
    return run_node(Recorder, args)


if __name__ == "__main__":
    sys.exit(main())
