"""The committed sample bag (scripts/make_sample_bag.sh) stays readable by every tool, and
the Foxglove layout names only topics of the graph."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from stretch_pref.bags import open_bag
from stretch_pref.nodes.common import TOPICS

from .conftest import run_cli

REPO = Path(__file__).resolve().parents[2]
SAMPLE = REPO / "bags" / "samples" / "meal_P01"


def test_sample_bag_info_and_replay_policy(tmp_path: Path) -> None:
    info = json.loads(run_cli("bag", "info", str(SAMPLE), "--json").stdout)
    assert info["storage"] == "mcap" and info["messages"] > 400
    (req,) = info["requests"]
    assert req["outcome"]["status"] == "deployed" and info["llm"]["calls"] > 0
    assert [p["phase"] for p in info["task"]["phases"]][-1] == "return_home"
    with open_bag(SAMPLE) as b:
        ((_, deployment),) = b.payloads("/pref/policy")
        assert b.topics["/stretch/joint_states"].msgtype == "sensor_msgs/msg/JointState"
    policy = tmp_path / "deployed.json"
    policy.write_text(json.dumps({"trees": deployment["policy"]["trees"]}))
    same = run_cli("bag", "replay-policy", str(SAMPLE), "--policy", str(policy), "--json")
    assert same.returncode == 0, same.stderr
    assert json.loads(same.stdout)["differing_states"] == 0
    out = tmp_path / "t.png"
    assert run_cli("plot", str(SAMPLE), "--out", str(out)).returncode == 0 and out.stat().st_size


def test_sample_is_small() -> None:
    size = sum(f.stat().st_size for f in SAMPLE.iterdir())
    assert size < 1_000_000


def test_foxglove_layout_names_graph_topics() -> None:
    layout = json.loads((REPO / "ros_ws" / "foxglove_layout.json").read_text())
    text = json.dumps(layout)
    named = set(re.findall(r'"(/(?:pref|stretch|odom|clock)[a-z_/]*)', text))
    named |= set(re.findall(r"(/(?:pref|stretch)/[a-z_]+)", text))
    assert named, "the layout shows no topic"
    assert {n.split(".")[0] for n in named} <= set(TOPICS)
    for script in layout["userNodes"].values():
        assert "export default function script" in script["sourceCode"]


def test_foxglove_readers_decode_the_sample() -> None:
    """Opt-in (no npm packages in the lock): FOXGLOVE_NODE_MODULES names a node_modules
    holding @mcap/core, @foxglove/rosmsg, @foxglove/rosmsg2-serialization, @foxglove/wasm-zstd."""
    import os
    import shutil
    import subprocess

    modules = os.environ.get("FOXGLOVE_NODE_MODULES")
    if not modules or not shutil.which("node"):
        pytest.skip("set FOXGLOVE_NODE_MODULES (and have node) to read the bag as Foxglove does")
    script = Path(modules).parent / "foxglove_read.mjs"  # ESM resolves beside node_modules
    shutil.copy(Path(__file__).with_name("foxglove_read.mjs"), script)
    out = subprocess.run(
        ["node", str(script), str(SAMPLE / "meal_P01.mcap")],
        capture_output=True,
        text=True,
        check=True,
        timeout=60,
    )
    profile, counts, _ = out.stdout.splitlines()
    with open_bag(SAMPLE) as b:
        assert json.loads(counts) == {t: i.count for t, i in b.topics.items()}
    assert profile == "profile ros2"
