"""`stretch-pref render POLICY --out FILE.svg|png`: the decision trees as diagrams."""

from __future__ import annotations

import argparse


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("render", help="draw a policy's decision trees (SVG or PNG)")
    p.add_argument(
        "policy", help="policy set JSON/YAML, bare {'trees': [...]} or a personalize output"
    )
    p.add_argument("--out", required=True, help="output file, .svg or .png")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from stretch_pref.bags.render import render_policy
    from stretch_pref.errors import InputError
    from stretch_pref.fileio import load_draft_file

    if not args.out.lower().endswith((".svg", ".png")):
        raise InputError(f"{args.out}: the output must end in .svg or .png")
    draft, vocab = load_draft_file(args.policy)
    levels = {p.name: list(p.levels) for p in vocab.parameters}
    canvas = render_policy(draft, levels)
    path = canvas.save(args.out)
    print(f"{path}: {len(draft.trees)} trees, {canvas.width}x{canvas.height}")
    return 0
