"""`stretch-pref decide` and `validate` as a user runs them: the real console script."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests.policy.trees import FULL_STATE, LOW, SLOW_NEAR_USER, decision, tree_with

CLI = [str(Path(sys.executable).with_name("stretch-pref"))]


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*CLI, *args], capture_output=True, text=True, timeout=120)


@pytest.fixture
def files(tmp_path: Path) -> dict[str, Path]:
    out = {}
    for name, data in {
        "policy": SLOW_NEAR_USER,
        "state": FULL_STATE,
        "faulty": tree_with(decision("robot_mood", "eq", True, LOW, {"level": "warp"})),
    }.items():
        out[name] = tmp_path / f"{name}.json"
        out[name].write_text(json.dumps(data))
    yaml_policy = tmp_path / "policy.yaml"
    yaml_policy.write_text(
        "trees:\n"
        + "".join(
            f"  - parameter: {p}\n    root: {{level: high}}\n"
            for p in ("movement_speed", "notification_frequency", "standoff_distance")
        )
    )
    out["yaml"] = yaml_policy
    return out


def test_decide_prints_the_levels(files: dict[str, Path]) -> None:
    proc = run("decide", str(files["policy"]), "--state", str(files["state"]))
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout) == {
        "movement_speed": "low",
        "notification_frequency": "medium",
        "standoff_distance": "high",
    }
    yaml_proc = run("decide", str(files["yaml"]), "--state", str(files["state"]))
    assert json.loads(yaml_proc.stdout)["movement_speed"] == "high"


def test_decide_explains_and_warns_on_missing_variables(
    files: dict[str, Path], tmp_path: Path
) -> None:
    partial = tmp_path / "partial.json"
    partial.write_text(json.dumps({"approaching_user": False}))
    proc = run("decide", str(files["policy"]), "--state", str(partial), "--explain")
    assert proc.returncode == 0
    out = json.loads(proc.stdout)
    assert (
        out["movement_speed"]["level"] == "low"
        and "lacks distance_to_user_m" in out["movement_speed"]["fallback"]
    )
    assert "warning: movement_speed: state lacks distance_to_user_m" in proc.stderr


def test_validate_json_report_and_exit_codes(files: dict[str, Path]) -> None:
    ok = run("validate", str(files["policy"]), "--json")
    assert ok.returncode == 0
    report = json.loads(ok.stdout)
    assert report["total"] == report["max"] == 45
    assert set(report["trees"]) == {"movement_speed", "notification_frequency", "standoff_distance"}
    bad = run("validate", str(files["faulty"]), "--json")
    assert bad.returncode == 1
    speed = json.loads(bad.stdout)["trees"]["movement_speed"]
    assert speed["c1"] == {"violations": 1, "score": 4} and speed["c3"] == {
        "violations": 1,
        "score": 4,
    }
    assert json.loads(bad.stdout)["total"] == 43


def test_a_personalize_style_result_is_accepted(files: dict[str, Path], tmp_path: Path) -> None:
    from stretch_pref.contracts import PersonalizationResult, PolicySet, SelectionResult
    from stretch_pref.contracts.result import LLMUsage
    from stretch_pref.defaults import default_vocabulary

    policy = PolicySet.model_validate(SLOW_NEAR_USER)
    result = PersonalizationResult(
        request_id="r1",
        user_id="P01",
        status="deployed",
        policy=policy,
        policy_id=policy.policy_id(),
        selection=SelectionResult(
            request_id="r1",
            status="deployed",
            selected=0,
            score=45,
            max=45,
            candidates=[],
            n_requested=1,
        ),
        vocabulary=default_vocabulary(),
        usage=LLMUsage(calls=0, prompt_tokens=0, completion_tokens=0),
        wall_time_s=0.1,
        generator="test",
    )
    path = tmp_path / "result.json"
    path.write_text(result.model_dump_json())
    assert (
        json.loads(run("decide", str(path), "--state", str(files["state"])).stdout)[
            "movement_speed"
        ]
        == "low"
    )
    assert run("validate", str(path)).returncode == 0


@pytest.mark.parametrize(
    ("content", "needle"),
    [
        (b'{"trees": [', "invalid JSON"),
        (b"\xff\xfe\x00garbage", "not UTF-8"),
        (b"trees: [unclosed", "invalid YAML"),
        (b"[1, 2, 3]", "must be an object"),
        (b'{"something": "else"}', "neither a policy set"),
        (b"", "empty"),
        (b"[" * 5000 + b"]" * 5000, "nested deeper"),
    ],
)
def test_malformed_policy_files_exit_2_with_one_line(
    files: dict[str, Path], tmp_path: Path, content: bytes, needle: str
) -> None:
    bad = tmp_path / "bad.json"
    bad.write_bytes(content)
    for command in (["decide", str(bad), "--state", str(files["state"])], ["validate", str(bad)]):
        proc = run(*command)
        assert proc.returncode == 2, proc.stderr
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
        if command[0] == "decide" or needle != "neither a policy set":
            assert needle in lines[0]


def test_a_tree_without_a_root_is_malformed_for_decide_but_scored_by_validate(
    files: dict[str, Path], tmp_path: Path
) -> None:
    rootless = tmp_path / "rootless.json"
    rootless.write_text(json.dumps({"trees": [{"parameter": "movement_speed"}]}))
    proc = run("decide", str(rootless), "--state", str(files["state"]))
    assert (
        proc.returncode == 2
        and "root" in proc.stderr
        and len(proc.stderr.strip().splitlines()) == 1
    )
    proc = run("validate", str(rootless), "--json")
    assert proc.returncode == 1
    assert json.loads(proc.stdout)["trees"]["movement_speed"]["c3"]["violations"] == 1


def test_missing_files_and_bad_states_exit_2(files: dict[str, Path], tmp_path: Path) -> None:
    proc = run("decide", str(tmp_path / "nope.json"), "--state", str(files["state"]))
    assert proc.returncode == 2 and "No such file" in proc.stderr
    nested = tmp_path / "nested_state.json"
    nested.write_text(json.dumps({"approaching_user": {"deep": True}}))
    proc = run("decide", str(files["policy"]), "--state", str(nested))
    assert proc.returncode == 2 and "not a scalar" in proc.stderr
    proc = run("decide", str(files["policy"]))
    assert proc.returncode == 2 and "--state" in proc.stderr


def test_schemas_check(repo: Path) -> None:
    proc = run("schemas", "--check", "--out", str(repo / "msg_schemas"))
    assert proc.returncode == 0, proc.stderr
