"""A real rclpy process that personalizes one example participant (offline backend, in
process) and publishes what the graph would: the context, every LLM call, the selection
and the deployment (or the review flag). For `bag rerun` tests.

    python personalize_publish.py CONTEXT [-n N] [--request-id ID]
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import rclpy
from rclpy.node import Node
from std_msgs.msg import String

from stretch_pref.contracts import Deployment, ReviewRequired
from stretch_pref.fileio import load_context
from stretch_pref.nodes.common import qos_of
from stretch_pref.pipeline.personalize import run_personalization
from stretch_pref.pipeline.settings import Settings

TOPICS = (
    "/pref/context",
    "/pref/llm_calls",
    "/pref/selection",
    "/pref/policy",
    "/pref/review_required",
)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("context")
    ap.add_argument("-n", type=int, default=3)
    ap.add_argument("--request-id", default="req-rerun-1")
    args = ap.parse_args()
    context = load_context(args.context).model_copy(update={"request_id": args.request_id})
    traces: list = []
    result = run_personalization(context, Settings(n_candidates=args.n, on_trace=traces.append))
    rclpy.init()
    node = Node("personalize_publisher")
    pubs = {t: node.create_publisher(String, t, qos_of(t)) for t in TOPICS}
    deadline = time.monotonic() + 30
    while any(p.get_subscription_count() < 1 for p in pubs.values()):
        if time.monotonic() > deadline:
            return 1
        time.sleep(0.02)
    time.sleep(0.3)
    pubs["/pref/context"].publish(String(data=context.model_dump_json()))
    for t in traces:
        pubs["/pref/llm_calls"].publish(String(data=t.model_dump_json()))
    pubs["/pref/selection"].publish(String(data=result.selection.model_dump_json()))
    if result.policy is not None:
        winner = next(j for j in result.judgements if j.candidate == result.selection.selected)
        deployment = Deployment(
            request_id=result.request_id,
            user_id=context.user_id,
            candidate=result.selection.selected,
            policy_id=result.policy_id,
            policy=result.policy,
            vocabulary=result.vocabulary,
            score=winner.final,
        )
        pubs["/pref/policy"].publish(String(data=deployment.model_dump_json()))
    else:
        review = ReviewRequired(
            request_id=result.request_id, reasons=result.selection.reasons or ["not perfect"]
        )
        pubs["/pref/review_required"].publish(String(data=review.model_dump_json()))
    for p in pubs.values():
        p.wait_for_all_acked(rclpy.duration.Duration(seconds=5))
    print(
        json.dumps({"status": result.status, "policy_id": result.policy_id, "calls": len(traces)})
    )
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
