"""`bag rerun` on a bag holding a real personalization (offline backend, run in a real
rclpy process that publishes its context, LLM calls and deployment to the recorder)."""

from __future__ import annotations

import json
import signal
from pathlib import Path

import pytest

from stretch_pref.bags import open_bag
from stretch_pref.bags.rerun import canonical

from .conftest import HERE, PYTHON, Graph, run_cli

pytestmark = [pytest.mark.ros, pytest.mark.slow]

PARTICIPANT = HERE.parents[1] / "examples" / "participants" / "P01_als_slow_near.yaml"


@pytest.fixture(scope="module")
def personalized_bag(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    tmp = tmp_path_factory.mktemp("rerun")
    g = Graph(89, tmp)
    try:
        rec = g.recorder(tmp / "run", "redact_topics:=[]")
        pub = g.start(
            "personalize", [PYTHON, str(HERE / "personalize_publish.py"), str(PARTICIPANT)]
        )
        assert pub.wait(120) == 0, pub.text()
        rec.signal(signal.SIGINT)
        assert rec.wait(20) == 0
    finally:
        g.stop_all()
    return tmp / "run", pub.json_lines()[-1]


def test_rerun_reproduces_the_policy_byte_for_byte(personalized_bag, tmp_path: Path) -> None:
    bag, published = personalized_bag
    assert published["status"] == "deployed"
    out = tmp_path / "rerun.json"
    proc = run_cli("bag", "rerun", str(bag), "--json", "--out", str(out))
    assert proc.returncode == 0, proc.stderr + proc.stdout
    report = json.loads(proc.stdout)
    assert report["reproduced"] and report["mode"] == "replay"
    assert report["rerun"]["policy_id"] == report["recorded"]["policy_id"] == published["policy_id"]
    with open_bag(bag) as b:
        ((_, deployment),) = b.payloads("/pref/policy")
    rerun = json.loads(out.read_text())
    assert canonical(rerun["policy"]) == canonical(deployment["policy"])


def test_rerun_on_another_model_compares(personalized_bag) -> None:
    bag, _ = personalized_bag
    proc = run_cli("bag", "rerun", str(bag), "--model", "offline/otpf-rules", "--json")
    assert proc.returncode == 0, proc.stderr  # the offline backend is deterministic
    report = json.loads(proc.stdout)
    assert report["mode"] == "model offline/otpf-rules" and report["same_policy"]
    assert set(report["trees"].values()) == {"same"}


def test_rerun_refuses_bags_it_cannot_replay(scenario_bag, tmp_path: Path) -> None:
    bag, _ = scenario_bag  # its LLM calls are stand-ins: their prompts are not the pipeline's
    proc = run_cli("bag", "rerun", str(bag))
    assert proc.returncode == 2 and "replay" in proc.stderr, proc.stderr
    assert proc.stderr.count("\n") == 1
