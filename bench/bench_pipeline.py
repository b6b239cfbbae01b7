"""Wall time and LLM calls of one personalization against the paper's sequential schedule.

A fake provider (a litellm custom provider, so the real gateway path runs) sleeps a fixed
latency per call and answers with a valid reply. One personalization is 7 phases x
(profile + belief) + mapping = 15 calls per candidate, N = 10 candidates. Measured in one
run, printed as ratios; nothing about time is asserted:

- one candidate alone: its critical path (15 calls back to back);
- N candidates concurrently (the default: every candidate in flight), early stop off;
- the paper's schedule: every call one after the other, all N candidates;
- early stop with candidate 1 (index 0) perfect: the default window, then a window of 3;
- a window of 3 when only candidate 4 (index 3) is perfect: what the saving costs.

Run: .venv/bin/python bench/bench_pipeline.py [--latency 0.5] [--n 10] [--judge]
"""

from __future__ import annotations

import argparse
import asyncio
import copy
import time
from collections.abc import Callable
from typing import Any

from stretch_pref.contracts import Context
from stretch_pref.llm.fake import FakeCall, install_fake, valid_reply
from stretch_pref.pipeline.personalize import personalize
from stretch_pref.pipeline.settings import Settings

CONTEXT = {
    "user_id": "BENCH",
    "background": {"diagnosis": "C5 spinal cord injury", "age": 52, "mobility_aid": "power chair"},
    "feedback": [
        {"text": "It came at me too fast when it brought the plate.", "phase": "approach_user"},
        {"text": "I'd like it to tell me what it is doing in the kitchen."},
    ],
}


def perfect_from(first_perfect: int) -> Callable[[FakeCall], Any]:
    """A behaviour where candidates below ``first_perfect`` map a tree with a bad level."""

    def behaviour(call: FakeCall) -> Any:
        if call.step == "mapping" and (call.candidate or 0) < first_perfect:
            reply = copy.deepcopy(valid_reply(call.inputs))
            reply["trees"][0]["root"]["yes"]["level"] = "ludicrous"
            return reply
        return None

    return behaviour


def measure(label: str, latency: float, first_perfect: int = 0, **settings: Any) -> dict[str, Any]:
    fake = install_fake("benchfake", perfect_from(first_perfect), latency_s=latency)
    ctx = Context.model_validate(CONTEXT)
    started = time.perf_counter()
    run = asyncio.run(personalize(ctx, Settings(model="benchfake/m", **settings)))
    wall = time.perf_counter() - started
    r = run.result
    return {
        "label": label,
        "wall": wall,
        "calls": r.usage.calls,
        "candidates_called": len({c.candidate for c in fake.stats.calls}),
        "peak": fake.stats.peak,
        "selected": r.selection.selected,
        "status": r.status,
        "saved": run.calls_saved,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--latency", type=float, default=0.5, help="seconds per fake call (0.5)")
    ap.add_argument("--n", type=int, default=10, help="candidates N (10)")
    ap.add_argument("--judge", action="store_true", help="add an LLM judge call per candidate")
    args = ap.parse_args()
    lat, n = args.latency, args.n
    common: dict[str, Any] = {"judge_model": "benchfake/judge"} if args.judge else {}
    per_candidate = 15 + (1 if args.judge else 0)
    print(
        f"fake latency {lat:.3f} s per call, {per_candidate} calls per candidate, N = {n}"
        + (" (LLM judge on)" if args.judge else "")
    )
    measure("warm-up (litellm's lazy imports)", 0.0, n_candidates=1, **common)
    rows = [
        measure("one candidate (critical path)", lat, n_candidates=1, **common),
        measure(
            f"N={n} concurrent, early stop off", lat, n_candidates=n, early_stop=False, **common
        ),
        measure(
            "paper schedule: all calls sequential",
            lat,
            n_candidates=n,
            early_stop=False,
            candidate_window=1,
            max_concurrency=1,
            **common,
        ),
        measure(f"N={n}, #1 perfect, early stop, window N", lat, n_candidates=n, **common),
        measure(
            f"N={n}, #1 perfect, early stop, window 3",
            lat,
            n_candidates=n,
            candidate_window=3,
            **common,
        ),
        measure(
            f"N={n}, only #4 perfect, early stop, window 3",
            lat,
            first_perfect=3,
            n_candidates=n,
            candidate_window=3,
            **common,
        ),
    ]
    critical = rows[0]["wall"]
    print(
        f"\n{'schedule':<46} {'wall s':>8} {'x crit':>7} {'calls':>6} {'cands':>6} "
        f"{'saved':>6} {'peak':>5}  selected"
    )
    for r in rows:
        print(
            f"{r['label']:<46} {r['wall']:8.2f} {r['wall'] / critical:7.2f} {r['calls']:6d} "
            f"{r['candidates_called']:6d} {r['saved']:6d} {r['peak']:5d}  "
            f"{r['selected']} ({r['status']})"
        )
    par, seq = rows[1], rows[2]
    print(
        f"\nconcurrent N={n} vs one candidate's critical path: {par['wall'] / critical:.2f}x "
        "(target <= 1.5x)"
    )
    print(f"paper's sequential schedule vs concurrent: {seq['wall'] / par['wall']:.1f}x slower")
    print(
        f"early stop, #1 perfect, window 3: {rows[4]['calls']} calls for "
        f"{rows[4]['candidates_called']} of {n} candidates (vs {par['calls']} calls), "
        f"{rows[4]['wall'] / critical:.2f}x the critical path"
    )


if __name__ == "__main__":
    main()
