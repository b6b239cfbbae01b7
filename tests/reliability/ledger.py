"""What the reliability tests tried and measured, for scripts/reliability_report.py.

Each test appends JSON lines (one fact each) to the file named by
``STRETCH_PREF_RELIABILITY_LEDGER``; without it the facts go to a per-session file that
nobody reads (plain ``make test``). Kinds of fact:

- ``inputs``: bad inputs thrown at one surface (a topic, a file type, a parameter, an
  LLM step) and how many were refused as they should be.
- ``fault``: faults injected of one kind and how many ended as they should.
- ``lost``: messages sent and received on one stream.
- ``latency``: p50 / p99 in milliseconds of one path.
- ``memory``: RSS of one process at the start and the end of a run.
- ``unsafe``: commands checked on the way to the simulator and how many were unsafe.
- ``leak``: texts searched for something that must not be there, and where it was found.
"""

from __future__ import annotations

import json
import os
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

ENV = "STRETCH_PREF_RELIABILITY_LEDGER"
#: Long soak runs (minutes at 200 Hz) only when this is set, e.g. by `make reliability`.
SOAK_ENV = "STRETCH_PREF_SOAK_S"

_lock = threading.Lock()


def ledger_path() -> Path:
    given = os.environ.get(ENV)
    if given:
        return Path(given)
    path = Path(tempfile.gettempdir()) / f"stretch_pref_reliability_{os.getpid()}.jsonl"
    os.environ[ENV] = str(path)  # the same file for the whole session
    return path


class Ledger:
    """Appends facts for one test (``test`` is its node id)."""

    def __init__(self, test: str) -> None:
        self.test = test
        self.path = ledger_path()

    def _write(self, kind: str, **fields: Any) -> None:
        line = json.dumps({"kind": kind, "test": self.test, "at": time.time(), **fields})
        with _lock:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            with self.path.open("a", encoding="utf-8") as f:
                f.write(line + "\n")

    def inputs(self, surface: str, tried: int, refused: int | None = None) -> None:
        self._write(
            "inputs", surface=surface, tried=tried, refused=tried if refused is None else refused
        )

    def fault(self, kind: str, injected: int = 1, handled: int | None = None) -> None:
        self._write(
            "fault", fault=kind, injected=injected, handled=injected if handled is None else handled
        )

    def lost(self, stream: str, sent: int, received: int) -> None:
        self._write("lost", stream=stream, sent=sent, received=received)

    def latency(self, path: str, samples_ms: list[float]) -> None:
        self._write(
            "latency",
            path=path,
            n=len(samples_ms),
            p50=percentile(samples_ms, 50),
            p99=percentile(samples_ms, 99),
            max=max(samples_ms) if samples_ms else 0.0,
        )

    def memory(
        self, process: str, start_kb: int, end_kb: int, seconds: float, **extra: Any
    ) -> None:
        self._write(
            "memory", process=process, start_kb=start_kb, end_kb=end_kb, seconds=seconds, **extra
        )

    def unsafe(self, where: str, checked: int, unsafe: int) -> None:
        self._write("unsafe", where=where, checked=checked, unsafe=unsafe)

    def leak(self, what: str, searched: int, found: int) -> None:
        self._write("leak", what=what, searched=searched, found=found)


def percentile(values: list[float], q: float) -> float:
    """The q-th percentile (nearest rank), 0.0 for no values."""
    if not values:
        return 0.0
    ordered = sorted(values)
    rank = max(0, min(len(ordered) - 1, round(q / 100 * len(ordered) + 0.5) - 1))
    return ordered[rank]


def rss_kb(pid: int) -> int:
    """Resident set size of a process from /proc (kB); 0 if it is gone."""
    try:
        with open(f"/proc/{pid}/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return 0


def read_ledger(path: Path) -> list[dict[str, Any]]:
    if not path.is_file():
        return []
    out = []
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.strip():
            out.append(json.loads(line))
    return out


__all__ = ["ENV", "SOAK_ENV", "Ledger", "ledger_path", "percentile", "read_ledger", "rss_kb"]
