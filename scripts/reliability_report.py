#!/usr/bin/env python3
"""Run the reliability suite and print what it tried and measured (``make reliability``).

    scripts/reliability_report.py [--soak SECONDS] [--ledger PATH] [--no-run] [-- PYTEST ARGS]

Runs ``pytest tests/reliability`` with a fresh ledger (every test appends the facts it
established: inputs tried per surface, faults injected per kind, messages sent and
received, latencies, RSS at the start and end of a run, commands checked on the way to the
simulator, texts searched for planted secrets and clinical text), then prints one table
per kind. ``--soak`` makes the load test stream task
states at 200 Hz for that long instead of the CI's 20 s. ``--no-run`` only prints the
ledger. Exit status: pytest's, or 1 if any message was lost, any unsafe command reached
the simulator or a secret or clinical text was found where it must not be.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
LEDGER_ENV = "STRETCH_PREF_RELIABILITY_LEDGER"
SOAK_ENV = "STRETCH_PREF_SOAK_S"


def read(path: Path) -> list[dict[str, Any]]:
    if not path.is_file():
        return []
    return [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines() if line]


def table(title: str, header: list[str], rows: list[list[Any]]) -> str:
    """A plain-text table (Markdown pipes, readable in a terminal and in an issue)."""
    cells = [[str(c) for c in row] for row in rows] or [["(none)"] + [""] * (len(header) - 1)]
    widths = [max(len(h), *(len(r[i]) for r in cells)) for i, h in enumerate(header)]

    def line(values: list[str]) -> str:
        return "| " + " | ".join(v.ljust(w) for v, w in zip(values, widths, strict=True)) + " |"

    out = [f"\n{title}", line(header), "|" + "|".join("-" * (w + 2) for w in widths) + "|"]
    out += [line(r) for r in cells]
    return "\n".join(out)


def zero_target(
    facts: list[dict[str, Any]],
    kind: str,
    title: str,
    header: list[str],
    row: Callable[[dict[str, Any]], list[Any]],
) -> tuple[str, bool]:
    """The table of one kind whose last column must be 0 everywhere, and whether it is."""
    rows = [row(f) for f in facts if f["kind"] == kind]
    return table(title, header, rows), all(r[-1] == 0 for r in rows)


def report(facts: list[dict[str, Any]]) -> tuple[str, bool]:
    """The tables, and whether everything met its target (nothing lost, nothing unsafe)."""
    ok = True
    inputs: dict[str, list[int]] = defaultdict(lambda: [0, 0])
    faults: dict[str, list[int]] = defaultdict(lambda: [0, 0])
    for f in facts:
        if f["kind"] == "inputs":
            inputs[f["surface"]][0] += f["tried"]
            inputs[f["surface"]][1] += f["refused"]
        elif f["kind"] == "fault":
            faults[f["fault"]][0] += f["injected"]
            faults[f["fault"]][1] += f["handled"]
    parts = [
        table(
            "Inputs tried per surface",
            ["surface", "tried", "refused or handled"],
            [[k, v[0], v[1]] for k, v in sorted(inputs.items())]
            + [["TOTAL", sum(v[0] for v in inputs.values()), sum(v[1] for v in inputs.values())]],
        ),
        table(
            "Faults injected per kind",
            ["fault", "injected", "ended as it should"],
            [[k, v[0], v[1]] for k, v in sorted(faults.items())],
        ),
    ]
    text, zero = zero_target(
        facts,
        "lost",
        "Messages lost (target 0)",
        ["stream", "sent", "received", "lost"],
        lambda f: [f["stream"], f["sent"], f["received"], f["sent"] - f["received"]],
    )
    parts.append(text)
    ok = ok and zero
    parts.append(
        table(
            "Latency",
            ["path", "n", "p50 ms", "p99 ms", "max ms"],
            [
                [f["path"], f["n"], f"{f['p50']:.1f}", f"{f['p99']:.1f}", f"{f['max']:.1f}"]
                for f in facts
                if f["kind"] == "latency"
            ],
        )
    )
    mem_rows = []
    for f in facts:
        if f["kind"] == "memory":
            growth = f["end_kb"] - f["start_kb"]
            per_k = growth / max(1, f.get("messages", 0)) * 1000
            mem_rows.append(
                [
                    f["process"],
                    f"{f['start_kb'] / 1024:.1f}",
                    f"{f['end_kb'] / 1024:.1f}",
                    f"{growth / 1024:+.1f}",
                    f"{f['seconds']:.0f}",
                    f"{per_k:+.2f}",
                ]
            )
    parts.append(
        table(
            "Memory growth (RSS from /proc, after warm-up; target flat)",
            ["process", "start MB", "end MB", "growth MB", "seconds", "kB per 1k msgs"],
            mem_rows,
        )
    )
    for kind, title, header, row in (
        (
            "unsafe",
            "Unsafe commands reaching the simulator (target 0)",
            ["checked where", "messages checked", "unsafe"],
            lambda f: [f["where"], f["checked"], f["unsafe"]],
        ),
        (
            "leak",
            "Data protection: found where it must not be (target 0)",
            ["what", "searched", "found"],
            lambda f: [f["what"], f["searched"], f["found"]],
        ),
    ):
        text, zero = zero_target(facts, kind, title, header, row)
        parts.append(text)
        ok = ok and zero
    return "\n".join(parts), ok


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--soak", type=float, default=None, help="seconds of 200 Hz task state")
    ap.add_argument("--ledger", type=Path, default=REPO / "run" / "reliability" / "ledger.jsonl")
    ap.add_argument("--no-run", action="store_true", help="only print an existing ledger")
    ap.add_argument("pytest_args", nargs="*", help="extra pytest arguments (after --)")
    args = ap.parse_args(argv)
    code = 0
    if not args.no_run:
        args.ledger.parent.mkdir(parents=True, exist_ok=True)
        args.ledger.unlink(missing_ok=True)
        env = dict(os.environ, **{LEDGER_ENV: str(args.ledger)})
        env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        if args.soak:
            env[SOAK_ENV] = str(args.soak)
        cmd = [sys.executable, "-m", "pytest", "tests/reliability", "-q", *args.pytest_args]
        code = subprocess.run(cmd, cwd=REPO, env=env, check=False).returncode
    text, ok = report(read(args.ledger))
    print(text)
    print(f"\nledger: {args.ledger}")
    if code == 0 and not ok:
        print("reliability: a target was missed (lost messages, unsafe commands or a leak)")
        return 1
    return code


if __name__ == "__main__":
    sys.exit(main())
