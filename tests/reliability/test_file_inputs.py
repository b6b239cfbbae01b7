"""Every file the command line reads, fuzzed: exit 2 with one line, never a traceback.

The CLI's own ``main`` runs in-process (fast enough for hundreds of inputs per surface):
``personalize CONTEXT``, ``decide POLICY --state STATE``, ``validate POLICY`` and
``render POLICY``. Any exception escaping ``main`` fails the test, and so does an exit
code other than the documented ones or a bad-input message longer than one line. A few
inputs of the corpus also go through the real console script, to see the process itself
print no traceback. Each file read must also finish quickly: a small file that expands
(YAML aliases) must not hang the reader.
"""

from __future__ import annotations

import contextlib
import io
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings

from stretch_pref.cli.main import main
from stretch_pref.errors import InputError
from stretch_pref.fileio import load_context, load_draft_file, load_policy_file, load_state
from tests.reliability.ledger import Ledger
from tests.reliability.payloads import (
    CORPUS,
    FULL_STATE,
    VALID_CONTEXT,
    document_bytes,
    valid_policy,
)

CLI = [str(Path(sys.executable).with_name("stretch-pref"))]
#: Longest a single file read may take (the biggest accepted file parses in well under 1 s).
READ_BUDGET_S = 5.0
TRIED: dict[str, int] = {}
FUZZ = settings(
    max_examples=120,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    derandomize=True,
)


def _run_cli(argv: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse's own exit
            code = int(exc.code or 0)
    return code, err.getvalue()


def _check(code: int, err: str, allowed: set[int]) -> None:
    assert code in allowed, f"exit {code}: {err[-500:]}"
    if code == 2:
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert len(lines) == 1, f"bad input must be one line, got {len(lines)}: {err[:500]}"
        assert "Traceback" not in err


def _write(folder: Path, name: str, data: bytes) -> Path:
    path = folder / name
    path.write_bytes(data)
    return path


def _count(surface: str) -> None:
    TRIED[surface] = TRIED.get(surface, 0) + 1


@given(data=document_bytes(VALID_CONTEXT))
@FUZZ
def test_personalize_context_files(data: bytes) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        ctx = _write(Path(tmp), "ctx.yaml", data)
        t0 = time.monotonic()
        code, err = _run_cli(["personalize", str(ctx), "--out", f"{tmp}/out.json", "-n", "1"])
        _check(code, err, {0, 2, 3})
        assert time.monotonic() - t0 < READ_BUDGET_S * 4, "personalize took too long"
    _count("file: context (personalize)")


@given(policy=document_bytes(valid_policy()), state=document_bytes(FULL_STATE))
@FUZZ
def test_decide_policy_and_state_files(policy: bytes, state: bytes) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        p = _write(Path(tmp), "policy.json", policy)
        s = _write(Path(tmp), "state.json", state)
        t0 = time.monotonic()
        code, err = _run_cli(["decide", str(p), "--state", str(s), "--explain"])
        _check(code, err, {0, 2})
        assert time.monotonic() - t0 < READ_BUDGET_S
    _count("file: policy (decide)")
    _count("file: state (decide)")


@given(policy=document_bytes(valid_policy()))
@FUZZ
def test_validate_and_render_policy_files(policy: bytes) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        p = _write(Path(tmp), "policy.yaml", policy)
        t0 = time.monotonic()
        code, err = _run_cli(["validate", str(p), "--json", "--findings"])
        _check(code, err, {0, 1, 2})
        code, err = _run_cli(["render", str(p), "--out", f"{tmp}/trees.svg"])
        _check(code, err, {0, 2})
        assert time.monotonic() - t0 < READ_BUDGET_S * 2
    _count("file: policy (validate, render)")


@pytest.mark.parametrize("name", sorted(CORPUS))
def test_every_reader_refuses_the_corpus_quickly(name: str, tmp_path: Path, ledger: Ledger) -> None:
    """Each loader on each corpus entry: a model or one InputError, within the budget."""
    path = _write(tmp_path, "input", CORPUS[name])
    for loader in (load_context, load_policy_file, load_draft_file, load_state):
        t0 = time.monotonic()
        try:
            loader(path)
        except InputError as exc:
            assert "\n" not in str(exc) and len(str(exc)) < 2_000
        took = time.monotonic() - t0
        assert took < READ_BUDGET_S, f"{loader.__name__} took {took:.1f} s on {name!r}"
    ledger.inputs("file: corpus (all four readers)", 4)


def test_the_console_script_prints_one_line_for_the_worst_files(
    tmp_path: Path, ledger: Ledger
) -> None:
    worst = ["billion laughs in a context", "deep list", "not utf-8", "yaml python tag"]
    state = _write(tmp_path, "state.json", json.dumps(FULL_STATE).encode())
    tried = 0
    for name in worst:
        bad = _write(tmp_path, "bad.yaml", CORPUS[name])
        for argv in (
            ["personalize", str(bad), "--out", str(tmp_path / "o.json"), "-n", "1"],
            ["decide", str(bad), "--state", str(state)],
        ):
            proc = subprocess.run(
                [*CLI, *argv], capture_output=True, text=True, timeout=60, check=False
            )
            tried += 1
            assert proc.returncode == 2, (name, proc.returncode, proc.stderr[-800:])
            assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    ledger.inputs("file: console script (worst corpus)", tried)


def test_missing_unreadable_and_special_files(tmp_path: Path, ledger: Ledger) -> None:
    fifo = tmp_path / "fifo"
    import os

    os.mkfifo(fifo)
    cases = [tmp_path / "missing.json", tmp_path, fifo, Path("/dev/zero")]
    for path in cases:
        for argv in (
            ["personalize", str(path), "--out", str(tmp_path / "o.json")],
            ["decide", str(path), "--state", str(path)],
            ["validate", str(path)],
        ):
            code, err = _run_cli(argv)
            _check(code, err, {2})
    ledger.inputs("file: missing / directory / fifo / device", len(cases) * 3)


@pytest.fixture(scope="module", autouse=True)
def _report_counts() -> object:
    yield
    ledger = Ledger(__name__)
    for surface, n in TRIED.items():
        ledger.inputs(surface, n)
