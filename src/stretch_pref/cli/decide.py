"""`stretch-pref decide POLICY --state STATE`: the levels the trees give for one state."""

from __future__ import annotations

import argparse
import json
import sys


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("decide", help="print the levels a policy gives for one task state")
    p.add_argument(
        "policy", help="policy set JSON/YAML, bare {'trees': [...]} or a personalize output"
    )
    p.add_argument("--state", required=True, help="task state JSON/YAML: {variable: value, ...}")
    p.add_argument("--explain", action="store_true", help="also print the path of questions taken")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from stretch_pref.fileio import load_policy_file_with_status, load_state
    from stretch_pref.policy.engine import CompiledPolicy

    policy, vocab, status = load_policy_file_with_status(args.policy)
    state = load_state(args.state)
    compiled = CompiledPolicy(policy, vocab, require_perfect=False)
    if status == "review_required":
        print("warning: this policy was flagged for human review, not deployed", file=sys.stderr)
    if not compiled.score.perfect:
        print(
            f"warning: structural score {compiled.score.total}/{compiled.score.max}: "
            "the executor would refuse this policy",
            file=sys.stderr,
        )
    outcomes = compiled.evaluate(state)
    for name, out in outcomes.items():
        if out.fallback:
            print(f"warning: {name}: {out.fallback}", file=sys.stderr)
    if args.explain:
        decisions = {n: d.model_dump(mode="json") for n, d in compiled.decide(state).items()}
        print(json.dumps(decisions, indent=2))
    else:
        print(json.dumps({name: out.level for name, out in outcomes.items()}))
    return 0
