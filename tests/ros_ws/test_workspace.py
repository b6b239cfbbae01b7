"""ros_ws builds with colcon as an ament_python package, and docker/ lints clean."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

BIN = Path(sys.executable).parent


def test_colcon_sees_an_ament_python_package_and_builds_every_node(
    repo: Path, tmp_path: Path
) -> None:
    ws = repo / "ros_ws"
    listed = subprocess.run(
        [str(BIN / "colcon"), "list", "-t"], cwd=ws, capture_output=True, text=True, check=True
    )
    assert "stretch_pref" in listed.stdout and "(ros.ament_python)" in listed.stdout, listed.stdout
    build = subprocess.run(
        [
            str(BIN / "colcon"),
            "--log-base", str(tmp_path / "log"),
            "build", "--symlink-install",
            "--build-base", str(tmp_path / "build"),
            "--install-base", str(tmp_path / "install"),
        ],
        cwd=ws, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert build.returncode == 0, build.stdout + build.stderr
    lib = tmp_path / "install" / "stretch_pref" / "lib" / "stretch_pref"
    nodes = {
        "feedback_intake",
        "clinical_reasoning",
        "policy_mapping",
        "judge",
        "policy_executor",
        "stretch_sim",
        "recorder",
    }
    assert nodes <= {p.name for p in lib.iterdir()}
    share = tmp_path / "install" / "stretch_pref" / "share"
    assert (share / "ament_index" / "resource_index" / "packages" / "stretch_pref").exists()
    assert (share / "stretch_pref" / "config" / "graph.yaml").exists()
    # the installed entry point starts a real node (what `ros2 run stretch_pref policy_executor` runs)
    # as a ROS team runs it: source the workspace, then the installed node
    env = {**os.environ, "ROS_DOMAIN_ID": "93", "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    script = f"source {tmp_path / 'install' / 'setup.bash'} && exec {lib / 'policy_executor'}"
    proc = subprocess.Popen(
        ["bash", "-c", script], env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )
    try:
        time.sleep(3.0)
        assert proc.poll() is None, proc.stdout.read() if proc.stdout else ""
    finally:
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=20) == 0


def test_the_dockerfile_lints_clean(repo: Path) -> None:
    hadolint = shutil.which("hadolint", path=str(BIN)) or shutil.which("hadolint")
    if hadolint is None:
        pytest.skip("hadolint is not installed (it comes with the dev extra: make setup)")
    proc = subprocess.run(
        [hadolint, str(repo / "docker" / "Dockerfile")], capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_the_docker_lock_pins_what_pyproject_pins(repo: Path) -> None:
    import tomllib

    pins = {}
    for dep in tomllib.loads((repo / "pyproject.toml").read_text())["project"]["dependencies"]:
        name, _, version = dep.partition("==")
        pins[name.split("[")[0].strip().lower()] = version.strip()
    docker = {}
    for line in (repo / "docker" / "requirements.lock").read_text().splitlines():
        if "==" in line and not line.startswith((" ", "#")):
            name, _, rest = line.partition("==")
            docker[name.strip().lower()] = rest.split()[0].strip(" \\;")
    for name, version in pins.items():
        if name.startswith("ros-jazzy-"):
            continue  # the image has ROS from apt
        assert docker.get(name) == version, (
            f"docker/requirements.lock pins {name} {docker.get(name)}, pyproject {version}"
        )
