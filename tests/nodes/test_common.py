"""The shared node helpers, in-process with spin_once and deadlines (py_trees_ros style)."""

from __future__ import annotations

import os
import time
from collections.abc import Iterator

import pytest
import rclpy
from rclpy.node import Node
from std_msgs.msg import String

from stretch_pref.contracts import ErrorReport, TaskState
from stretch_pref.nodes.common import (
    ErrorReporter,
    declare,
    in_range,
    json_subscription,
    parse_json_message,
    qos_of,
    startup_errors,
)

DOMAIN = 71


@pytest.fixture
def context() -> Iterator[rclpy.context.Context]:
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx, domain_id=DOMAIN)
    yield ctx
    rclpy.try_shutdown(context=ctx)


def spin_until(nodes: list[Node], ctx: rclpy.context.Context, done, timeout: float = 5.0) -> None:
    executor = rclpy.executors.SingleThreadedExecutor(context=ctx)
    for n in nodes:
        executor.add_node(n)
    deadline = time.monotonic() + timeout
    while not done() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    executor.shutdown()


def test_valid_messages_reach_the_callback_and_invalid_ones_go_to_errors(context) -> None:
    node = Node("under_test", context=context)
    probe = Node("probe", context=context)
    got: list[TaskState] = []
    errors: list[ErrorReport] = []
    reporter = ErrorReporter(node)
    json_subscription(node, "/stretch/task_state", TaskState, got.append, reporter)
    probe.create_subscription(
        String,
        "/pref/errors",
        lambda m: errors.append(ErrorReport.model_validate_json(m.data)),
        qos_of("/pref/errors"),
    )
    pub = probe.create_publisher(String, "/stretch/task_state", qos_of("/stretch/task_state"))
    spin_until(
        [node, probe],
        context,
        lambda: pub.get_subscription_count() > 0 and reporter._pub.get_subscription_count() > 0,
    )
    for text in [
        '{"stamp": 1.0, "seq": 0, "state": {"base_moving": true}}',
        "not json",
        '{"stamp": -1, "seq": 0, "state": {}}',
        "[" * 10000,
    ]:
        pub.publish(String(data=text))
    spin_until([node, probe], context, lambda: len(got) + len(errors) >= 4)
    assert [s.seq for s in got] == [0]
    assert len(errors) == 3 and all(
        e.source == "/stretch/task_state" and e.node == "under_test" for e in errors
    )
    assert "Invalid JSON" in errors[0].message or "invalid" in errors[0].message.lower()
    node.destroy_node()
    probe.destroy_node()


def test_an_exception_in_a_callback_is_reported_not_raised(context) -> None:
    node = Node("fragile", context=context)
    reporter = ErrorReporter(node)
    calls = []

    def explode(state: TaskState) -> None:
        calls.append(state)
        raise RuntimeError("boom")

    sub = json_subscription(node, "/stretch/task_state", TaskState, explode, reporter)
    sub.callback(String(data='{"stamp": 0, "seq": 3, "state": {}}'))
    assert len(calls) == 1 and reporter.count == 1
    node.destroy_node()


def test_declared_parameters_are_validated(context) -> None:
    from rclpy.parameter import Parameter

    node = Node("params", context=context, parameter_overrides=[Parameter("rate_hz", value=-5.0)])
    assert declare(node, "rate_hz", 30.0, "state rate", in_range(1.0, 500.0)) == 30.0
    assert any("rate_hz" in e for e in startup_errors(node))
    refused = node.set_parameters([Parameter("rate_hz", value=9999.0)])[0]
    assert not refused.successful and "rate_hz" in refused.reason
    assert node.set_parameters([Parameter("rate_hz", value=100.0)])[0].successful
    node.destroy_node()


def test_parse_json_message_bounds() -> None:
    with pytest.raises(ValueError, match="more than"):
        parse_json_message("x" * 2_000_000, TaskState)
    with pytest.raises(ValueError, match="not UTF-8"):
        parse_json_message(b"\xff", TaskState)
