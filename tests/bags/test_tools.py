"""`bag info` and `bag replay-policy` on a bag recorded from a whole run played by a real
rclpy process (tests/bags/scenario.py) through the real recorder."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from stretch_pref.bags import BagWriter, format_info, open_bag, summarize
from stretch_pref.bags.cdr import encode_string
from stretch_pref.contracts import ReviewRequired
from stretch_pref.fileio import load_policy_file
from stretch_pref.policy.engine import CompiledPolicy

from .conftest import HERE, run_cli

pytestmark = [pytest.mark.ros, pytest.mark.slow]

POLICY_A = HERE / "data" / "policy_a.json"
POLICY_B = HERE / "data" / "policy_b.json"  # A with one leaf planted: see test below


def test_info_counts_match_what_was_published(scenario_bag) -> None:
    bag, published = scenario_bag
    proc = run_cli("bag", "info", str(bag), "--json")
    assert proc.returncode == 0, proc.stderr
    info = json.loads(proc.stdout)
    counts = {t["name"]: t["count"] for t in info["topics"]}
    for topic, n in published.items():
        assert counts[topic] == n, topic
    assert info["messages"] == sum(counts.values())
    (req,) = info["requests"]
    assert req["request_id"] == "req-sample-1" and req["feedback"] == 2
    assert req["candidates"] == [0, 1]
    assert req["judgements"]["0"]["score"] == 44 and req["judgements"]["1"]["score"] == 45
    policy_id = CompiledPolicy(*load_policy_file(POLICY_A)).policy_id
    assert req["outcome"]["status"] == "deployed" and req["outcome"]["policy_id"] == policy_id
    assert req["selection"]["early_stop"] is True
    assert info["llm"]["calls"] == published["/pref/llm_calls"] == 6
    assert info["llm"]["prompt_tokens"] == 2 * (900 + 700 + 1200)
    assert info["errors"]["count"] == 1
    phases = [p["phase"] for p in info["task"]["phases"]]
    assert phases[0] == "navigate_to_counter" and phases[-1] == "return_home" and len(phases) == 7
    assert info["task"]["interaction_params"] == {"policy": published["/stretch/task_state"]}
    text = run_cli("bag", "info", str(bag)).stdout
    assert "deployed: policy " + policy_id in text and "candidate   0: 44/45" in text
    assert "/stretch/joint_states" in text and "sensor_msgs/msg/JointState" in text


def test_replay_policy_same_policy_no_difference(scenario_bag) -> None:
    bag, _ = scenario_bag
    proc = run_cli("bag", "replay-policy", str(bag), "--policy", str(POLICY_A), "--json")
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)
    assert result["differing_states"] == 0 and result["compared"] == result["states"] > 0


def test_replay_policy_finds_exactly_the_planted_difference(scenario_bag) -> None:
    """B = A except standoff_distance while carrying asks one more question: away from the
    user (approaching_user false) it gives medium where A gave high. Nothing else changes."""
    bag, _ = scenario_bag
    with open_bag(bag) as b:
        states = {s["seq"]: s["state"] for _, s in b.payloads("/stretch/task_state")}
    planted = {
        seq for seq, s in states.items() if s["carrying_object"] and not s["approaching_user"]
    }
    assert planted and len(planted) < len(states)
    proc = run_cli("bag", "replay-policy", str(bag), "--policy", str(POLICY_B), "--json")
    assert proc.returncode == 1, proc.stderr
    result = json.loads(proc.stdout)
    assert result["differing_states"] == result["differences"] == len(planted)
    found = set()
    for span in result["spans"]:
        assert span["parameter"] == "standoff_distance"
        assert (span["recorded"], span["new"]) == ("high", "medium")
        assert span["recorded_path"] == "carrying_object eq true? yes > => high"
        assert span["new_path"].endswith("approaching_user eq true? no > => medium")
        found |= set(range(span["first_seq"], span["last_seq"] + 1))
    assert found == planted
    phases = {
        p for p, cells in result["by_phase"].items() if cells["standoff_distance"]["differing"]
    }
    assert phases == {states[s]["task_phase"] for s in planted}
    text = run_cli("bag", "replay-policy", str(bag), "--policy", str(POLICY_B)).stdout
    assert "standoff_distance" in text and "high -> medium" in text


def test_info_shows_the_review_flag(tmp_path: Path) -> None:
    review = ReviewRequired(
        request_id="r2", reasons=["no candidate reached 45/45"], best_candidate=3
    )
    with BagWriter(tmp_path / "flagged") as w:
        w.add_topic("/pref/review_required", "std_msgs/msg/String")
        w.write("/pref/review_required", 10, encode_string(review.model_dump_json()))
    with open_bag(tmp_path / "flagged") as b:
        info = summarize(b)
    assert info["requests"][0]["outcome"]["status"] == "review_required"
    assert "REVIEW REQUIRED: no candidate reached 45/45" in format_info(info)


def test_bad_bags_are_one_line_errors(tmp_path: Path) -> None:
    proc = run_cli("bag", "info", str(tmp_path / "missing"))
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1
    (tmp_path / "cut").mkdir()
    (tmp_path / "cut" / "cut.mcap").write_bytes(b"\x89MCAP0\r\n")
    proc = run_cli("bag", "info", str(tmp_path / "cut"))
    assert proc.returncode == 2 and "bag recover" in proc.stderr
    proc = run_cli("bag", "play", str(tmp_path / "cut"), "--rate", "0")
    assert proc.returncode == 2
