"""`stretch-pref schemas [--out DIR] [--check]`: export the payload JSON Schemas."""

from __future__ import annotations

import argparse
import sys


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("schemas", help="export the JSON Schemas of every payload to msg_schemas/")
    p.add_argument("--out", default="msg_schemas", help="directory (default: msg_schemas)")
    p.add_argument("--check", action="store_true", help="exit 1 if the files on disk are stale")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from stretch_pref.contracts.schemas import stale_schemas, write_schemas

    if args.check:
        stale = stale_schemas(args.out)
        for name in stale:
            print(f"stale: {name}", file=sys.stderr)
        return 1 if stale else 0
    for path in write_schemas(args.out):
        print(path)
    return 0
