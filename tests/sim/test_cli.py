"""`stretch-pref simulate` as a user runs it: the real console script, a real MuJoCo run."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

CLI = str(Path(sys.executable).with_name("stretch-pref"))
PHASE_KEYS = {
    "phase",
    "duration_s",
    "max_base_speed",
    "max_arm_speed",
    "min_distance_to_user",
    "notifications",
    "levels",
}
RESULT_KEYS = {"phases", "completed", "object_placed", "collisions", "sim_time_s", "wall_time_s"}
PHASES = [
    "navigate_to_counter",
    "grasp_object",
    "transport_object",
    "approach_user",
    "place_object",
    "retreat",
    "return_home",
]


def simulate(*args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "MUJOCO_GL": "egl"}
    return subprocess.run(
        [CLI, "simulate", *args], capture_output=True, text=True, timeout=300, env=env
    )


def constant(tmp_path: Path, speed: str, standoff: str, notify: str) -> Path:
    policy = {
        "trees": [
            {"parameter": "movement_speed", "root": {"level": speed}},
            {"parameter": "standoff_distance", "root": {"level": standoff}},
            {"parameter": "notification_frequency", "root": {"level": notify}},
        ]
    }
    path = tmp_path / "policy.json"
    path.write_text(json.dumps(policy))
    return path


def egl_available() -> str | None:
    """None if an offscreen EGL context can be made here, else why not."""
    code = (
        "import os; os.environ['MUJOCO_GL'] = 'egl'; import mujoco; "
        "r = mujoco.Renderer(mujoco.MjModel.from_xml_string('<mujoco/>'), 8, 8); r.close()"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    if proc.returncode == 0:
        return None
    lines = (proc.stderr or proc.stdout).strip().splitlines()
    return lines[-1] if lines else "no EGL"


@pytest.mark.slow
def test_constant_levels_show_their_physical_values_and_snapshots(tmp_path: Path) -> None:
    out = tmp_path / "result.json"
    render = tmp_path / "png"
    no_egl = egl_available()
    args = ["--policy", str(constant(tmp_path, "high", "low", "medium")), "--out", str(out)]
    if no_egl is None:
        args += ["--render", str(render)]
    proc = simulate(*args)
    assert proc.returncode == 0, proc.stderr
    res = json.loads(out.read_text())
    assert set(res) == RESULT_KEYS
    assert res["completed"] is True and res["object_placed"] is True and res["collisions"] == 0
    assert [p["phase"] for p in res["phases"]] == PHASES
    for p in res["phases"]:
        assert set(p) == PHASE_KEYS
        assert set(p["levels"]) == {"movement_speed", "standoff_distance", "notification_frequency"}
        assert p["levels"]["movement_speed"] == {"high": pytest.approx(p["duration_s"], abs=0.05)}
    by = {p["phase"]: p for p in res["phases"]}
    # The physical values of high speed and low standoff, as the physics measured them.
    assert 0.29 <= by["transport_object"]["max_base_speed"] <= 0.305
    assert 0.11 <= by["grasp_object"]["max_arm_speed"] <= 0.125
    assert by["place_object"]["min_distance_to_user"] == pytest.approx(0.35, abs=0.05)
    assert by["approach_user"]["max_base_speed"] <= 0.155  # near the user: the envelope
    # Medium notifications: the task's start and end, and every phase start.
    spoken = [t for p in res["phases"] for t in p["notifications"]]
    assert len(spoken) == 2 + len(PHASES)
    assert sum(p["duration_s"] for p in res["phases"]) == pytest.approx(res["sim_time_s"], abs=0.1)
    assert res["sim_time_s"] > 5 * res["wall_time_s"]  # faster than real time, even loaded
    if no_egl is not None:
        pytest.skip(f"simulated fine; PNG snapshots skipped: EGL unavailable ({no_egl})")
    pngs = sorted(render.glob("*.png"))
    assert [p.name.split("_", 1)[1][:-4] for p in pngs] == PHASES
    from PIL import Image

    frames = [Image.open(p) for p in pngs]
    assert all(f.size == (1280, 480) for f in frames)
    # Not blank, and the scene changes from phase to phase (the robot moves).
    assert all(len(f.convert("L").getcolors(maxcolors=256) or range(257)) > 50 for f in frames)
    assert len({f.tobytes() for f in frames}) == len(frames)


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda d: ["--policy", str(d / "missing.json")], "cannot read"),
        (lambda d: ["--policy", str(_write(d, "bad.json", "{not json"))], "invalid JSON"),
        (
            lambda d: ["--policy", str(_write(d, "faulty.json", json.dumps(_faulty())))],
            "structural faults",
        ),
        (
            lambda d: ["--policy", str(constant(d, "low", "low", "low")), "--scene", "mars"],
            "neither a preset",
        ),
        (
            lambda d: ["--policy", str(constant(d, "low", "low", "low")), "--observe-hz", "0"],
            "observe-hz",
        ),
    ],
)
def test_bad_input_is_exit_2_with_one_line(tmp_path: Path, make: object, message: str) -> None:
    proc = simulate(*make(tmp_path), "--out", str(tmp_path / "r.json"))  # type: ignore[operator]
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], proc.stderr
    assert "Traceback" not in proc.stderr
    assert not (tmp_path / "r.json").exists()


def _write(d: Path, name: str, text: str) -> Path:
    path = d / name
    path.write_text(text)
    return path


def _faulty() -> dict:
    return {
        "trees": [
            {
                "parameter": "movement_speed",
                "root": {
                    "question": "Is the robot in a good mood?",
                    "variable": "robot_mood",
                    "op": "eq",
                    "value": True,
                    "yes": {"level": "high"},
                    "no": {"level": "low"},
                },
            }
        ]
    }
