"""What every stretch_pref node shares: topics and their QoS, JSON messages, error reports,
validated parameters, readiness, and the Jazzy main() pattern.

Nodes stay thin: they convert std_msgs/String JSON to contract models here, hold their
declared parameters, and call the core. Anything that fails validation is reported on
/pref/errors (and the log) and dropped; the callback never sees it.
"""

from __future__ import annotations

import copy
import os
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

import rclpy
from pydantic import BaseModel, ValidationError
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import (
    QoSDurabilityPolicy,
    QoSHistoryPolicy,
    QoSProfile,
    QoSReliabilityPolicy,
)
from std_msgs.msg import String

from stretch_pref.contracts.base import field_excerpt, one_line_error
from stretch_pref.contracts.runtime import NodeStatus
from stretch_pref.contracts.trace import ErrorReport

M = TypeVar("M", bound=BaseModel)

#: Largest JSON message accepted on any topic (bigger ones are reported and dropped).
MAX_JSON_BYTES = 1_000_000

#: Latched: a late subscriber gets the last messages (transient local).
LATCHED = QoSProfile(
    history=QoSHistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=QoSReliabilityPolicy.RELIABLE,
    durability=QoSDurabilityPolicy.TRANSIENT_LOCAL,
)
#: /stretch/interaction_params: latched like LATCHED, but with a second of history at
#: 200 Hz. A reliable keep-last writer overwrites what a stalled reader has not yet
#: acknowledged, so depth 10 lost answers whenever a subscriber (the recorder, a probe)
#: paused for 50 ms on a busy 2-core machine. A late joiner gets up to 200 old answers in
#: order and ends on the newest; the simulator refuses stale ones by their stamp.
PARAMS = QoSProfile(
    history=QoSHistoryPolicy.KEEP_LAST,
    depth=200,
    reliability=QoSReliabilityPolicy.RELIABLE,
    durability=QoSDurabilityPolicy.TRANSIENT_LOCAL,
)
#: A stream that must not lose messages under bursts (candidates, traces, errors, states).
STREAM = QoSProfile(
    history=QoSHistoryPolicy.KEEP_LAST,
    depth=1000,
    reliability=QoSReliabilityPolicy.RELIABLE,
    durability=QoSDurabilityPolicy.VOLATILE,
)
#: The candidate stream: reliable, and kept by its publisher (transient local) so a node
#: restarted mid-personalization still gets the recent beliefs and candidates. Bounded
#: (KEEP_LAST 1000, i.e. 100 requests of N=10) rather than KEEP_ALL, so a long-running
#: publisher's memory stays flat.
DURABLE = QoSProfile(
    history=QoSHistoryPolicy.KEEP_LAST,
    depth=1000,
    reliability=QoSReliabilityPolicy.RELIABLE,
    durability=QoSDurabilityPolicy.TRANSIENT_LOCAL,
)
#: /pref/errors: reliable, and the last 200 kept by each publisher, so an operator tool or a
#: recorder that joins late still sees what was rejected (a node's start-up reports are
#: published before anyone has discovered it).
ERRORS = QoSProfile(
    history=QoSHistoryPolicy.KEEP_LAST,
    depth=200,
    reliability=QoSReliabilityPolicy.RELIABLE,
    durability=QoSDurabilityPolicy.TRANSIENT_LOCAL,
)
#: The recorder's subscriptions: keep everything it is sent.
RECORD = QoSProfile(
    history=QoSHistoryPolicy.KEEP_ALL,
    reliability=QoSReliabilityPolicy.RELIABLE,
    durability=QoSDurabilityPolicy.VOLATILE,
)
#: /clock as rclpy's own TimeSource subscribes to it.
CLOCK = QoSProfile(depth=1, reliability=QoSReliabilityPolicy.BEST_EFFORT)


@dataclass(frozen=True)
class Topic:
    name: str
    msg_type: str  # ros2 type name, e.g. std_msgs/msg/String
    qos: QoSProfile
    payload: str = ""  # contracts model name for JSON topics


#: Every topic of the graph: one table the nodes, the recorder and the tools agree on.
TOPICS: dict[str, Topic] = {
    t.name: t
    for t in (
        Topic("/pref/feedback", "std_msgs/msg/String", DURABLE, "FeedbackMessage"),
        Topic("/pref/context", "std_msgs/msg/String", LATCHED, "Context"),
        Topic("/pref/beliefs", "std_msgs/msg/String", DURABLE, "BeliefSet"),
        Topic("/pref/candidates", "std_msgs/msg/String", DURABLE, "Candidate"),
        Topic("/pref/judgements", "std_msgs/msg/String", STREAM, "Judgement"),
        Topic("/pref/policy", "std_msgs/msg/String", LATCHED, "Deployment"),
        Topic("/pref/review_required", "std_msgs/msg/String", LATCHED, "ReviewRequired"),
        Topic("/pref/selection", "std_msgs/msg/String", LATCHED, "SelectionResult"),
        Topic("/pref/cancel", "std_msgs/msg/String", LATCHED, "Cancel"),
        Topic("/pref/llm_calls", "std_msgs/msg/String", STREAM, "LLMCallTrace"),
        Topic("/pref/errors", "std_msgs/msg/String", ERRORS, "ErrorReport"),
        Topic("/pref/status", "std_msgs/msg/String", LATCHED, "NodeStatus"),
        Topic("/stretch/task_state", "std_msgs/msg/String", STREAM, "TaskState"),
        Topic("/stretch/interaction_params", "std_msgs/msg/String", PARAMS, "ActiveParameters"),
        Topic("/stretch/notification", "std_msgs/msg/String", STREAM, "Notification"),
        Topic("/stretch/joint_states", "sensor_msgs/msg/JointState", STREAM),
        Topic("/odom", "nav_msgs/msg/Odometry", STREAM),
        Topic("/clock", "rosgraph_msgs/msg/Clock", CLOCK),
    )
}


def qos_of(topic: str) -> QoSProfile:
    return TOPICS[topic].qos


class ErrorReporter:
    """Publishes ErrorReports on /pref/errors and logs them; never raises."""

    def __init__(self, node: Node) -> None:
        self._node = node
        self._pub = node.create_publisher(String, "/pref/errors", qos_of("/pref/errors"))
        self.count = 0

    def report(
        self,
        source: str,
        message: str,
        *,
        kind: str = "invalid_input",
        request_id: str | None = None,
        excerpt: Any = "",
    ) -> None:
        self.count += 1
        line = " ".join(str(message).split())[:1_900]
        try:
            report = ErrorReport(
                node=self._node.get_name(),
                source=source[:200],
                kind=kind,  # type: ignore[arg-type]
                message=line,
                request_id=request_id if request_id and len(request_id) <= 128 else None,
                excerpt=field_excerpt(excerpt) if excerpt != "" else "",
                stamp=time.time(),
            )
            self._pub.publish(String(data=report.model_dump_json()))
        except Exception as exc:
            self._node.get_logger().error(f"could not publish an error report: {exc}")
        self._node.get_logger().warning(f"[{source}] {line}")


def parse_json_message(data: str | bytes, model: type[M]) -> M:
    """A String message's JSON as ``model``; ValueError with one line if it is not one."""
    if isinstance(data, bytes):
        try:
            data = data.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise ValueError(f"not UTF-8 (byte {exc.start})") from exc
    if len(data) > MAX_JSON_BYTES:
        raise ValueError(f"{len(data)} bytes, more than {MAX_JSON_BYTES}")
    try:
        return model.model_validate_json(data)
    except ValidationError as exc:
        raise ValueError(one_line_error(exc, model.__name__)) from exc
    except RecursionError as exc:  # pragma: no cover - pydantic-core guards nesting itself
        raise ValueError("nested too deep") from exc


class JsonPublisher:
    """Publishes contract models as std_msgs/String JSON on a topic of TOPICS."""

    def __init__(self, node: Node, topic: str, qos: QoSProfile | None = None) -> None:
        self.topic = topic
        self._pub = node.create_publisher(String, topic, qos or qos_of(topic))

    def publish(self, payload: BaseModel) -> None:
        self._pub.publish(String(data=payload.model_dump_json()))

    def publish_raw(self, text: str) -> None:
        self._pub.publish(String(data=text))


def json_subscription(
    node: Node,
    topic: str,
    model: type[M],
    callback: Callable[[M], None],
    errors: ErrorReporter,
    qos: QoSProfile | None = None,
    callback_group: Any = None,
) -> Any:
    """Subscribe to a JSON topic; invalid messages go to /pref/errors, never to ``callback``.

    An exception inside ``callback`` is reported too (kind "internal") and the node keeps
    running: one bad message must not take a node down.
    """

    def on_message(msg: String) -> None:
        try:
            payload = parse_json_message(msg.data, model)
        except ValueError as exc:
            errors.report(topic, str(exc), excerpt=msg.data)
            return
        try:
            callback(payload)
        except Exception as exc:
            request_id = getattr(payload, "request_id", None)
            errors.report(
                topic, f"{type(exc).__name__}: {exc}", kind="internal", request_id=request_id
            )

    return node.create_subscription(
        String, topic, on_message, qos or qos_of(topic), callback_group=callback_group
    )


class StatusPublisher:
    """Announces the node's state on /pref/status (latched), so scripts can wait for it."""

    def __init__(self, node: Node) -> None:
        self._node = node
        self._pub = JsonPublisher(node, "/pref/status")

    def announce(self, state: str, detail: str = "") -> None:
        self._pub.publish(
            NodeStatus(
                node=self._node.get_name(),
                state=state,
                pid=os.getpid(),
                stamp=time.time(),
                detail=detail,
            )  # type: ignore[arg-type]
        )


def declare(
    node: Node,
    name: str,
    default: Any,
    description: str,
    check: Callable[[Any], str | None] | None = None,
    *,
    read_only: bool = False,
) -> Any:
    """Declare a parameter with a description and a validator, and return its value.

    ``check(value)`` returns an error message or None. An invalid value given at start-up
    falls back to ``default`` (reported on /pref/errors by the caller via ``startup_errors``);
    a later invalid ``ros2 param set`` is refused.
    """
    # read-only only once the value is checked: a refused start-up value of a read-only
    # parameter must still be replaced by the default in what the parameter reports
    descriptor = ParameterDescriptor(description=description)
    try:
        node.declare_parameter(name, default, descriptor)
    except (InvalidParameterTypeException, InvalidParameterValueException) as exc:
        # e.g. `-p rate:=hello` for a number: refuse it, keep the default, say so
        node.declare_parameter(name, default, descriptor, ignore_override=True)
        reason = " ".join(str(exc).split())[:300]
        node.__dict__.setdefault("_stretch_startup_errors", []).append(
            f"parameter {name}: {reason}; using {default!r}"
        )
    value = node.get_parameter(name).value
    checks: dict[str, Callable[[Any], str | None]] = node.__dict__.setdefault("_stretch_checks", {})
    if check is not None:
        checks[name] = check
        problem = check(value)
        if problem is not None:
            node.__dict__.setdefault("_stretch_startup_errors", []).append(
                f"parameter {name}: {problem}; using {default!r}"
            )
            node.set_parameters([Parameter(name, value=default)])
            value = default
    if read_only:
        final = copy.deepcopy(node.describe_parameter(name))  # not the node's own object
        final.read_only = True
        node.set_descriptor(name, final)
    if not node.__dict__.get("_stretch_guard"):
        node.__dict__["_stretch_guard"] = True

        def guard(params: list[Parameter]) -> SetParametersResult:
            for p in params:
                fn = checks.get(p.name)
                problem = fn(p.value) if fn else None
                if problem is not None:
                    return SetParametersResult(successful=False, reason=f"{p.name}: {problem}")
            return SetParametersResult(successful=True)

        node.add_on_set_parameters_callback(guard)
    return value


def wall_timer(node: Node, period_s: float, callback: Callable[[], None]) -> Any:
    """A timer on the steady clock: it fires with use_sim_time too, even with no /clock
    (node bookkeeping such as timeouts must not wait for the simulator)."""
    return node.create_timer(period_s, callback, clock=Clock(clock_type=ClockType.STEADY_TIME))


def startup_errors(node: Node) -> list[str]:
    return list(node.__dict__.get("_stretch_startup_errors", []))


def one_of(*allowed: Any) -> Callable[[Any], str | None]:
    return lambda v: None if v in allowed else f"{v!r} is not one of {list(allowed)}"


def in_range(lo: float, hi: float) -> Callable[[Any], str | None]:
    def check(v: Any) -> str | None:
        if isinstance(v, bool) or not isinstance(v, int | float) or not lo <= v <= hi:
            return f"{v!r} is not a number in [{lo}, {hi}]"
        return None

    return check


def run_node(
    factory: Callable[[], Node],
    args: Sequence[str] | None = None,
    *,
    threads: int = 1,
) -> int:
    """The Jazzy main(): init, spin, and a clean shutdown on Ctrl-C or SIGTERM.

    (rclpy.init as a context manager is rolling-only; this is the jazzy branch of ros2/examples.)
    """
    rclpy.init(args=list(args) if args is not None else sys.argv)
    node = None
    try:
        node = factory()
        executor = (
            MultiThreadedExecutor(num_threads=threads) if threads > 1 else SingleThreadedExecutor()
        )
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        if rclpy.ok():
            raise
        # SIGINT/SIGTERM shut the context down while a callback was publishing: a clean stop
    finally:
        if node is not None:
            closer = getattr(node, "close", None)
            if callable(closer):
                closer()
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


__all__ = [
    "CLOCK",
    "DURABLE",
    "ERRORS",
    "LATCHED",
    "MAX_JSON_BYTES",
    "PARAMS",
    "RECORD",
    "STREAM",
    "TOPICS",
    "ErrorReporter",
    "JsonPublisher",
    "StatusPublisher",
    "Topic",
    "declare",
    "in_range",
    "json_subscription",
    "one_of",
    "parse_json_message",
    "qos_of",
    "run_node",
    "startup_errors",
    "wall_timer",
]
