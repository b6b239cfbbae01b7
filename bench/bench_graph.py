"""Node graph figures: start-up until every node is ready, and the policy executor's
latency from a /stretch/task_state to the matching /stretch/interaction_params.

Start-up: `graph.sh up` with every node, timed until each announced ready on /pref/status
(the graph's own ready.json gives the monitor's figure too). Latency: a probe process
publishes task states at 30 Hz and at 200 Hz to a real policy_executor process running a
deployed policy, and times each answer (both clocks are the probe's). Prints p50, p99,
max and losses; asserts nothing about time.

Run: .venv/bin/python bench/bench_graph.py [--seconds S]
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from tests.graph.harness import Graph, Probe  # noqa: E402
from tests.policy.trees import FULL_STATE, SLOW_NEAR_USER  # noqa: E402

ALL = [
    "recorder",
    "stretch_sim",
    "policy_executor",
    "judge",
    "policy_mapping",
    "clinical_reasoning",
    "feedback_intake",
]


def percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, round(q * (len(ordered) - 1)))]


def startup(tmp: Path) -> None:
    nodes = [n for n in ALL if importlib.util.find_spec(f"stretch_pref.nodes.{n}") is not None]
    t0 = time.monotonic()
    g = Graph(tmp / "startup", 97, nodes, params=[f"recorder.output:={tmp / 'bag'}"])
    try:
        ready = g.wait_ready(timeout=180)
        wall = time.monotonic() - t0
    finally:
        g.stop()
    print(
        f"start-up of {len(nodes)} nodes ({', '.join(nodes)}): {wall:.1f} s until all ready "
        f"(monitor saw them within {ready['seconds']:.1f} s of starting to listen)"
    )


def latency(tmp: Path, rate_hz: float, seconds: float) -> None:
    from stretch_pref.contracts import Deployment, PolicySet
    from stretch_pref.defaults import default_vocabulary
    from stretch_pref.policy.checker import check

    vocab = default_vocabulary()
    policy = PolicySet.model_validate(SLOW_NEAR_USER)
    deployment = Deployment(
        request_id="bench",
        candidate=0,
        policy_id=policy.policy_id(),
        policy=policy,
        vocabulary=vocab,
        score=check(policy, vocab),
        decided_at=time.time(),
    )
    g = Graph(tmp / f"lat{int(rate_hz)}", 98, ["policy_executor"])
    g.wait_ready()
    probe = Probe(98, ["/stretch/interaction_params"])
    try:
        probe.wait_subscribers("/pref/policy")
        probe.publish("/pref/policy", deployment.model_dump_json())
        probe.wait_subscribers("/stretch/task_state")
        probe.spin_for(0.5)
        sent: dict[int, float] = {}
        n = int(rate_hz * seconds)
        period = 1.0 / rate_hz
        start = time.monotonic()
        for seq in range(n):
            due = start + seq * period
            while time.monotonic() < due:
                probe.executor.spin_once(timeout_sec=max(0.0, min(0.002, due - time.monotonic())))
            state = {**FULL_STATE, "distance_to_user_m": 0.5 + (seq % 50) / 10}
            sent[seq] = time.monotonic()
            probe.publish(
                "/stretch/task_state",
                json.dumps({"stamp": seq * period, "seq": seq, "state": state}),
            )
        probe.spin_until(
            lambda: len(probe.received["/stretch/interaction_params"]) >= n,
            10 + seconds,
            "all answers",
        )
    except TimeoutError:
        pass
    finally:
        got = {}
        for data, stamp in zip(
            probe.received["/stretch/interaction_params"],
            probe.stamps["/stretch/interaction_params"],
            strict=True,
        ):
            msg = json.loads(data)
            if msg["source"] == "policy":
                got[msg["seq"]] = stamp
        probe.close()
        g.stop()
    lat = [1000 * (got[s] - sent[s]) for s in sent if s in got]
    lost = len(sent) - len(lat)
    print(
        f"executor latency at {rate_hz:5.0f} Hz over {seconds:.0f} s: p50 {statistics.median(lat):.2f} ms, "
        f"p99 {percentile(lat, 0.99):.2f} ms, max {max(lat):.2f} ms; {len(lat)} answers, {lost} lost"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=10.0, help="seconds of task states per rate")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        startup(tmp)
        for rate in (30.0, 200.0):
            latency(tmp, rate, args.seconds)


if __name__ == "__main__":
    main()
