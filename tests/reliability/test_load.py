"""Load: task state at 200 Hz, several personalizations in flight, the recorder under both.

A probe publishes /stretch/task_state at 200 Hz (20 s in CI; ``STRETCH_PREF_SOAK_S`` sets a
longer soak, e.g. ``make reliability``) while four personalizations with different
request_ids and different feedback run on the same graph. Measured and reported: task
states answered by the executor and recorded by the recorder (target: none lost), the
executor's latency (state out -> its interaction params in, p50/p99), and the RSS growth
of the executor, the recorder and the judge from /proc (target: flat). Each deployed
policy must be exactly the one the same context gives in-process (the offline backend is
deterministic): nothing mixed between requests.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Any

import pytest
from rclpy.qos import QoSDurabilityPolicy, QoSHistoryPolicy, QoSProfile, QoSReliabilityPolicy
from std_msgs.msg import String

from stretch_pref.bags.reader import Bag
from stretch_pref.intake import messages_for_context
from stretch_pref.pipeline.personalize import run_personalization
from stretch_pref.pipeline.settings import Settings
from tests.reliability.conftest import domain
from tests.reliability.graphs import PIPELINE, context, outcome, running_graph, wait_for_nodes
from tests.reliability.ledger import SOAK_ENV, Ledger, percentile, rss_kb
from tests.reliability.payloads import FULL_STATE

pytestmark = [pytest.mark.ros, pytest.mark.slow]
DOMAIN = domain(3)
RATE_HZ = 200.0
DURATION_S = float(os.environ.get(SOAK_ENV) or 20.0)
WARMUP_S = 3.0
FEEDBACK = [
    "It came at me too fast near the end; slow down when you come close.",
    "Please tell me before you move the arm, I like to know what is coming.",
    "You stopped too far away, I could not reach the cup. Come closer to hand it over.",
    "All good, maybe a bit quicker when you are far from me.",
]
#: Largest RSS growth accepted over the run after warm-up (a leak of one object per
#: message at 200 Hz would exceed it within the CI run).
MAX_GROWTH_KB = {"policy_executor": 15_000, "recorder": 60_000, "judge": 30_000}


def _listen_keep_all(probe: Any, topic: str, publisher_node: str) -> None:
    """Probe.listen, but keep-all: the measurement itself must not drop messages (the
    topic's own QoS is latched keep-last 200: the latest wins for the simulator). Returns
    once matched with ``publisher_node``'s publisher. Matching completes on each side
    separately; a volatile reader missed the answers to the first few states (4 of 4600 on
    a loaded 2-core machine) and counted them as lost. Transient local as well: answers the
    executor sent before its side of the match completed are still in its history."""
    qos = QoSProfile(
        history=QoSHistoryPolicy.KEEP_ALL,
        reliability=QoSReliabilityPolicy.RELIABLE,
        durability=QoSDurabilityPolicy.TRANSIENT_LOCAL,
    )
    sub = probe.listen(topic, qos)

    def matched() -> bool:
        infos = probe.node.get_publishers_info_by_topic(topic)
        names = {i.node_name for i in infos}
        return publisher_node in names and sub.get_publisher_count() >= len(infos)

    probe.spin_until(matched, 20, f"{publisher_node}'s publisher on {topic} matched")


def _state(seq: int) -> str:
    phase = ["approach_user", "transport_object", "place_object"][seq % 3]
    return json.dumps(
        {
            "stamp": seq / RATE_HZ,
            "seq": seq,
            "state": {**FULL_STATE, "task_phase": phase, "distance_to_user_m": (seq % 300) / 100},
        }
    )


def test_200hz_state_with_concurrent_personalizations(tmp_path: Path, ledger: Ledger) -> None:
    tmp = tmp_path
    contexts = [
        context(f"load-{i}", text, user_id=f"P-load-{i}", n_candidates=3)
        for i, text in enumerate(FEEDBACK)
    ]
    expected = {
        c.request_id: run_personalization(c, Settings(n_candidates=3)).policy for c in contexts
    }
    ids = {p.policy_id() for p in expected.values() if p is not None}
    assert len(ids) >= 2, "the requests must differ for a mix-up to show"
    params = [f"recorder.output:={tmp / 'bag'}", f"policy_executor.state_dir:={tmp / 'state'}"]
    nodes = ["recorder", "policy_executor", *PIPELINE]
    listen = ["/pref/policy", "/pref/review_required", "/pref/errors"]
    with running_graph(tmp / "run", DOMAIN, nodes, params=params, listen=listen) as g:
        probe = g.probe
        _listen_keep_all(probe, "/stretch/interaction_params", "policy_executor")
        pub = wait_for_nodes(probe, "/stretch/task_state", ["policy_executor", "recorder"])
        wait_for_nodes(probe, "/pref/feedback", ["feedback_intake"])
        pids = {n: g.pid(n) for n in MAX_GROWTH_KB}
        sent_at: dict[int, float] = {}
        feedback = [m for c in contexts for m in messages_for_context(c)]
        # interleave the four requests' messages: all four are in flight at once
        feedback.sort(key=lambda m: 0 if m.user_id else 1 if m.utterance else 2)
        seq, start = 0, time.monotonic()
        rss0: dict[str, int] = {}
        period = 1.0 / RATE_HZ
        next_t = start
        while (now := time.monotonic()) - start < DURATION_S + WARMUP_S:
            if now >= next_t:
                pub.publish(String(data=_state(seq)))
                sent_at[seq] = time.monotonic()
                seq += 1
                next_t += period
                if feedback and seq % 20 == 0 and now - start > 1.0:
                    probe.publish("/pref/feedback", feedback.pop(0).model_dump_json())
                if not rss0 and now - start > WARMUP_S:
                    rss0 = {n: rss_kb(p) for n, p in pids.items()}
            probe.executor.spin_once(timeout_sec=max(0.0, min(period, next_t - time.monotonic())))
        sent = seq
        probe.spin_until(
            lambda: all(outcome(probe, c.request_id or "") for c in contexts),
            120,
            f"every outcome ({len(feedback)} feedback messages unsent)",
        )
        deadline = time.monotonic() + 30
        while len(probe.received["/stretch/interaction_params"]) < sent:
            if time.monotonic() > deadline:
                break  # counted as lost below
            probe.executor.spin_once(timeout_sec=0.05)
        rss1 = {n: rss_kb(p) for n, p in pids.items()}
        outcomes = {c.request_id: outcome(probe, c.request_id or "") for c in contexts}
        busy_until = max(probe.stamps["/pref/policy"] + probe.stamps["/pref/review_required"])
        latencies, quiet, answered = [], [], set()
        for raw, t in zip(
            probe.received["/stretch/interaction_params"],
            probe.stamps["/stretch/interaction_params"],
            strict=True,
        ):
            s = json.loads(raw)["seq"]
            if s in sent_at and s not in answered:
                answered.add(s)
                latencies.append(1000 * (t - sent_at[s]))
                if sent_at[s] > busy_until:
                    quiet.append(latencies[-1])
        probe.spin_for(1.5)  # the recorder's last flush
    with Bag(tmp / "bag") as bag:
        recorded = sum(1 for _ in bag.messages(["/stretch/task_state"]))
        recorded_params = sum(1 for _ in bag.messages(["/stretch/interaction_params"]))
    lost_exec = sent - len(answered)
    ledger.lost("task_state -> executor -> interaction_params (200 Hz)", sent, len(answered))
    ledger.lost("recorder: /stretch/task_state (200 Hz)", sent, recorded)
    ledger.lost(
        "recorder: /stretch/interaction_params", len(answered), min(recorded_params, len(answered))
    )
    ledger.latency("executor: task_state -> interaction_params at 200 Hz", latencies)
    if quiet:
        ledger.latency("executor at 200 Hz, no personalization running", quiet)
    for n in MAX_GROWTH_KB:
        ledger.memory(n, rss0[n], rss1[n], DURATION_S, messages=sent)
    ledger.inputs("concurrent personalizations (one graph)", len(contexts), refused=0)
    missing = sorted(set(range(sent)) - answered)
    assert lost_exec == 0, (
        f"the executor left {lost_exec} of {sent} states unanswered: {missing[:20]}"
    )
    assert recorded == sent, f"the recorder lost {sent - recorded} of {sent} task states"
    for c in contexts:
        got = outcomes[c.request_id]
        assert got is not None and got["status"] == "deployed", got
        assert got["user_id"] == c.user_id
        want = expected[c.request_id]
        assert want is not None and got["policy_id"] == want.policy_id(), (
            f"{c.request_id} deployed another request's policy"
        )
    for n, limit in MAX_GROWTH_KB.items():
        assert rss1[n] - rss0[n] < limit, f"{n} grew {rss1[n] - rss0[n]} kB in {DURATION_S:.0f} s"
    # a bound for a shared 2-core machine; the report shows the measured p50 / p99
    assert percentile(latencies, 99) < 1000.0, "executor p99 latency over 1 s"
