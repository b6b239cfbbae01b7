"""send_context: send a context file into a running graph and wait for the outcome.

``python -m stretch_pref.nodes.send_context CONTEXT [--timeout S] [--request-id ID]``
publishes the context as feedback messages on /pref/feedback (waiting for feedback_intake
to subscribe), then waits for this request's /pref/policy (exit 0), /pref/review_required
(exit 3) or an error about it on /pref/errors (exit 2). No answer in time: exit 1.
It prints one JSON line with the outcome.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import uuid

import rclpy
from rclpy.node import Node
from std_msgs.msg import String

from stretch_pref.contracts.runtime import Deployment, NodeStatus, ReviewRequired
from stretch_pref.contracts.trace import ErrorReport
from stretch_pref.errors import InputError
from stretch_pref.fileio import load_context
from stretch_pref.intake import messages_for_context
from stretch_pref.nodes.common import JsonPublisher, parse_json_message, qos_of


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="send_context", description=__doc__.splitlines()[0])
    ap.add_argument("context")
    ap.add_argument("--timeout", type=float, default=120.0, help="seconds to wait for the outcome")
    ap.add_argument("--request-id", default=None)
    ap.add_argument("--n-candidates", type=int, default=None)
    args = ap.parse_args(argv)
    try:
        context = load_context(args.context)
    except InputError as exc:
        print(f"send_context: {exc}", file=sys.stderr)
        return 2
    request_id = args.request_id or context.request_id or uuid.uuid4().hex[:16]
    context = context.model_copy(
        update={"request_id": request_id, "n_candidates": args.n_candidates or context.n_candidates}
    )
    rclpy.init()
    node = Node(f"send_context_{uuid.uuid4().hex[:6]}")
    outcome: dict[str, object] = {}

    def on_policy(msg: String) -> None:
        try:
            d = parse_json_message(msg.data, Deployment)
        except ValueError:
            return
        if d.request_id == request_id:
            outcome.update(
                status="deployed",
                policy_id=d.policy_id,
                candidate=d.candidate,
                score=d.score.total,
                max=d.score.max,
            )

    def on_review(msg: String) -> None:
        try:
            r = parse_json_message(msg.data, ReviewRequired)
        except ValueError:
            return
        if r.request_id == request_id:
            outcome.update(
                status="review_required", reasons=r.reasons[:5], candidate=r.best_candidate
            )

    def on_error(msg: String) -> None:
        try:
            e = parse_json_message(msg.data, ErrorReport)
        except ValueError:
            return
        if e.request_id == request_id and e.kind in ("invalid_input", "rejected"):
            outcome.update(status="rejected", node=e.node, error=e.message)

    node.create_subscription(String, "/pref/policy", on_policy, qos_of("/pref/policy"))
    node.create_subscription(
        String, "/pref/review_required", on_review, qos_of("/pref/review_required")
    )
    node.create_subscription(String, "/pref/errors", on_error, qos_of("/pref/errors"))
    intake_ready: list[int] = []

    def on_status(msg: String) -> None:
        try:
            s = parse_json_message(msg.data, NodeStatus)
        except ValueError:
            return
        if s.node == "feedback_intake" and s.state == "ready":
            intake_ready.append(s.pid)

    node.create_subscription(String, "/pref/status", on_status, qos_of("/pref/status"))
    pub = JsonPublisher(node, "/pref/feedback")
    try:
        deadline = time.monotonic() + args.timeout
        # the intake says it is ready (latched) and has matched us; /pref/feedback is kept
        # by this publisher, so an intake that matches a moment later still gets it all
        while (
            not (intake_ready and pub._pub.get_subscription_count()) and time.monotonic() < deadline
        ):
            rclpy.spin_once(node, timeout_sec=0.05)
        if not intake_ready:
            print(
                json.dumps(
                    {
                        "request_id": request_id,
                        "status": "timeout",
                        "error": "no feedback_intake on /pref/feedback",
                    }
                )
            )
            return 1
        for msg in messages_for_context(context):
            pub.publish(msg)
        while not outcome and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
    except KeyboardInterrupt:
        return 130
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    if not outcome:
        outcome = {"status": "timeout", "error": f"no outcome within {args.timeout} s"}
    print(json.dumps({"request_id": request_id, **outcome}))
    return {"deployed": 0, "review_required": 3, "rejected": 2}.get(str(outcome["status"]), 1)


if __name__ == "__main__":
    sys.exit(main())
