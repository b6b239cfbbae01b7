"""`stretch-pref personalize`: exit codes, output file, summary, progress, bad input."""

from __future__ import annotations

import io
import json
import subprocess
import sys
from pathlib import Path

import pytest

from stretch_pref.cli.main import main
from stretch_pref.llm.fake import FakeProvider

from .helpers import bad_level, mapping_with

CLI = str(Path(sys.executable).with_name("stretch-pref"))
GOOD = {
    "user_id": "P03",
    "background": {"diagnosis": "ALS", "age": 60, "input_methods": ["speech"]},
    "feedback": [{"text": "It was too quick coming to me.", "phase": "approach_user"}],
}


def write(tmp_path: Path, data: object, name: str = "ctx.json") -> Path:
    path = tmp_path / name
    path.write_text(json.dumps(data) if not isinstance(data, str) else data, encoding="utf-8")
    return path


def test_deployed_exits_0_and_writes_the_policy(
    fake: FakeProvider, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "policy.json"
    code = main(
        [
            "personalize",
            str(write(tmp_path, GOOD)),
            "--out",
            str(out),
            "--model",
            "fake/m",
            "-n",
            "3",
            "--seed",
            "7",
        ]
    )
    assert code == 0
    result = json.loads(out.read_text())
    assert result["status"] == "deployed" and result["policy"]["trees"]
    text = capsys.readouterr().out
    for needle in ("deployed candidate 0", "S = 45/45", "LLM calls: ", "tokens: ", "wall time"):
        assert needle in text
    assert {c.inputs["candidate"] for c in fake.stats.calls} <= {0, 1, 2}


def test_review_exits_3_and_still_writes_the_marked_result(
    fake: FakeProvider, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    fake.behaviour = mapping_with(bad_level, range(3))
    out = tmp_path / "policy.json"
    code = main(
        [
            "personalize",
            str(write(tmp_path, GOOD)),
            "--out",
            str(out),
            "--model",
            "fake/m",
            "-n",
            "3",
        ]
    )
    assert code == 3
    result = json.loads(out.read_text())
    assert result["status"] == "review_required" and result["policy"] is None
    assert result["best_draft"]["trees"] and result["selection"]["reasons"]
    assert "REVIEW REQUIRED" in capsys.readouterr().out


def test_trace_out_then_replay_gives_the_same_policy(fake: FakeProvider, tmp_path: Path) -> None:
    ctx = write(tmp_path, GOOD)
    first, second, trace = tmp_path / "a.json", tmp_path / "b.json", tmp_path / "t.jsonl"
    assert (
        main(
            [
                "personalize",
                str(ctx),
                "--out",
                str(first),
                "--model",
                "fake/m",
                "-n",
                "4",
                "--trace-out",
                str(trace),
                "--quiet",
            ]
        )
        == 0
    )
    lines = trace.read_text().splitlines()
    assert lines and all(json.loads(line)["backend"] == "litellm" for line in lines)
    fake.behaviour = lambda call: pytest.fail("replay called the model")
    assert (
        main(
            [
                "personalize",
                str(ctx),
                "--out",
                str(second),
                "--replay",
                str(trace),
                "-n",
                "4",
                "--quiet",
            ]
        )
        == 0
    )
    a, b = json.loads(first.read_text()), json.loads(second.read_text())
    assert a["policy"] == b["policy"] and a["policy_id"] == b["policy_id"]


def test_replay_that_does_not_fit_exits_2(
    fake: FakeProvider, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    trace = tmp_path / "t.jsonl"
    main(
        [
            "personalize",
            str(write(tmp_path, GOOD)),
            "--out",
            str(tmp_path / "a.json"),
            "--model",
            "fake/m",
            "-n",
            "2",
            "--trace-out",
            str(trace),
            "--quiet",
        ]
    )
    other = dict(GOOD, feedback=[{"text": "Something else entirely."}])
    code = main(
        [
            "personalize",
            str(write(tmp_path, other, "other.json")),
            "--out",
            str(tmp_path / "b.json"),
            "--replay",
            str(trace),
            "-n",
            "2",
        ]
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "no recorded call" in err[0]
    assert not (tmp_path / "b.json").exists()


def test_progress_only_on_a_terminal(
    fake: FakeProvider, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    class Tty(io.StringIO):
        def isatty(self) -> bool:
            return True

    args = [
        "personalize",
        str(write(tmp_path, GOOD)),
        "--out",
        str(tmp_path / "p.json"),
        "--model",
        "fake/m",
        "-n",
        "2",
        "--quiet",
    ]
    plain = io.StringIO()
    monkeypatch.setattr(sys, "stderr", plain)
    assert main(args) == 0
    assert plain.getvalue() == ""
    tty = Tty()
    monkeypatch.setattr(sys, "stderr", tty)
    assert main(args) == 0
    shown = tty.getvalue()
    assert "\r" in shown and "phase" in shown and "judged" in shown


BAD_CONTEXTS = {
    "missing feedback": ({"user_id": "P1", "background": {"diagnosis": "x"}}, "feedback"),
    "empty text": (dict(GOOD, feedback=[{"text": "   "}]), "feedback.0.text"),
    "unknown parameter": (dict(GOOD, parameterz=[]), "parameterz"),
    "parameter default not a level": (
        dict(
            GOOD,
            parameters=[{"name": "speed", "levels": ["a", "b"], "default": "c", "safe_level": "a"}],
        ),
        "default",
    ),
    "unknown phase": (dict(GOOD, feedback=[{"text": "hi", "phase": "dancing"}]), "dancing"),
}


@pytest.mark.parametrize("case", sorted(BAD_CONTEXTS))
def test_bad_contexts_exit_2_with_one_line(tmp_path: Path, case: str) -> None:
    data, needle = BAD_CONTEXTS[case]
    check_bad(write(tmp_path, data), tmp_path, needle)


def test_huge_feedback_exits_2(tmp_path: Path) -> None:
    huge = dict(GOOD, feedback=[{"text": "too fast " * 600_000}])  # about 5 MB
    check_bad(write(tmp_path, huge), tmp_path, "bytes")


def test_not_utf8_exits_2(tmp_path: Path) -> None:
    path = tmp_path / "ctx.json"
    path.write_bytes(json.dumps(GOOD).encode("utf-8").replace(b"quick", b"qu\xe9ck"))
    check_bad(path, tmp_path, "UTF-8")


def test_invalid_yaml_exits_2(tmp_path: Path) -> None:
    path = write(
        tmp_path, "user_id: P1\nbackground: {diagnosis: x\nfeedback:\n  - text: [oops\n", "ctx.yaml"
    )
    check_bad(path, tmp_path, "YAML")


def test_bad_options_exit_2(tmp_path: Path) -> None:
    check_bad(write(tmp_path, GOOD), tmp_path, "must be at least 1", extra=["-n", "0"])
    check_bad(
        write(tmp_path, GOOD),
        tmp_path,
        "not a model litellm can route",
        extra=["--model", "nosuchprovider/x"],
    )


def check_bad(path: Path, tmp_path: Path, needle: str, extra: list[str] | None = None) -> None:
    out = tmp_path / "out.json"
    proc = subprocess.run(
        [CLI, "personalize", str(path), "--out", str(out), *(extra or [])],
        capture_output=True,
        text=True,
        timeout=120,
    )
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2, proc.stderr
    assert len(lines) == 1 and "Traceback" not in proc.stderr
    assert needle in lines[0]
    assert not out.exists()


def offline_available() -> bool:
    import importlib.util

    return importlib.util.find_spec("stretch_pref.llm.offline") is not None and hasattr(
        __import__("stretch_pref.llm.offline", fromlist=["respond"]), "respond"
    )


@pytest.mark.skipif(
    not offline_available(),
    reason="the offline backend (stretch_pref.llm.offline) is not there yet",
)
def test_offline_backend_end_to_end(tmp_path: Path) -> None:
    out, trace = tmp_path / "policy.json", tmp_path / "t.jsonl"
    proc = subprocess.run(
        [
            CLI,
            "personalize",
            str(write(tmp_path, GOOD)),
            "--out",
            str(out),
            "--trace-out",
            str(trace),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode in (0, 3), proc.stderr
    result = json.loads(out.read_text())
    assert "not an LLM" in result["generator"]
    assert {json.loads(line)["backend"] for line in trace.read_text().splitlines()} == {"offline"}


def test_a_missing_local_model_exits_2_before_any_call(tmp_path: Path) -> None:
    from stretch_pref.llm import local

    needle = "no GGUF model file" if local.available() else "needs the xllamacpp package"
    check_bad(
        write(tmp_path, GOOD), tmp_path, needle, extra=["--model", "local//no/such/model.gguf"]
    )
