"""`stretch-pref validate POLICY [--json]`: the structural checker's score (exit 0 if perfect)."""

from __future__ import annotations

import argparse
import json


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "validate", help="score a policy's trees on c1, c2, c3 (exit 0 perfect, 1 not)"
    )
    p.add_argument(
        "policy", help="policy set JSON/YAML, bare {'trees': [...]} or a personalize output"
    )
    p.add_argument("--json", action="store_true", help="print the scores as JSON")
    p.add_argument("--findings", action="store_true", help="list every violation found")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from stretch_pref.fileio import load_draft_file
    from stretch_pref.policy.checker import check

    draft, vocab = load_draft_file(args.policy)
    score = check(draft, vocab)
    if args.json:
        report = score.as_report()
        if args.findings:
            report["findings"] = [
                {"parameter": t.parameter, **f.model_dump()}
                for t in score.trees
                for f in t.findings
            ]
        print(json.dumps(report, indent=2))
    else:
        for t in score.trees:
            crit = "  ".join(
                f"{c}={t.criterion(c).score}({t.criterion(c).violations})"
                for c in ("c1", "c2", "c3")
            )
            print(f"{t.parameter:<28} {crit}")
            if args.findings:
                for f in t.findings:
                    print(f"    {f.criterion} {f.rule} at {f.path}: {f.message}")
        for note in score.notes:
            print(f"note: {note}")
        print(
            f"total {score.total}/{score.max}: {'perfect' if score.perfect else 'NOT deployable'}"
        )
    return 0 if score.perfect else 1
