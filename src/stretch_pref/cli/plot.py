"""`stretch-pref plot BAG --out FILE.png|svg`: a run's timeline as a picture."""

from __future__ import annotations

import argparse


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "plot", help="timeline of a bag: phase, levels, base speed, distance, notifications"
    )
    p.add_argument("bag", help="bag directory")
    p.add_argument("--out", required=True, help="output file, .png or .svg")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from stretch_pref.bags import open_bag
    from stretch_pref.bags.plot import plot_bag
    from stretch_pref.errors import InputError

    if not args.out.lower().endswith((".svg", ".png")):
        raise InputError(f"{args.out}: the output must end in .png or .svg")
    with open_bag(args.bag) as bag:
        canvas = plot_bag(bag)
    path = canvas.save(args.out)
    print(f"{path}: {canvas.width}x{canvas.height}")
    return 0
