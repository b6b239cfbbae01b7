"""`stretch-pref`: the console entry point.

Each subcommand is a module of this package exposing ``add_parser(subparsers)`` and
``run(args) -> int``; modules import their heavy dependencies inside ``run`` so that
``stretch-pref decide`` never pays for litellm or MuJoCo. Bad input of any kind ends with
exit code 2 and one line on stderr, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import sys
from collections.abc import Sequence

from stretch_pref.errors import InputError

#: Subcommand modules, in the order `--help` lists them.
COMMANDS = ("personalize", "decide", "validate", "simulate", "bag", "plot", "render", "schemas")
EXIT_BAD_INPUT = 2


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2, as for any bad input
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(EXIT_BAD_INPUT)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="stretch-pref",
        description="Personalize a Stretch 3 from natural-language feedback: pipeline, checker, simulator, bags.",
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name in COMMANDS:
        module_name = f"{__package__}.{name}"
        if importlib.util.find_spec(module_name) is None:
            continue
        importlib.import_module(module_name).add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except InputError as exc:
        print(f"stretch-pref {args.command}: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"stretch-pref {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":
    sys.exit(main())
