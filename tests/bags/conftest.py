"""Real processes for the bag tests: recorder, publisher and player, each on its own domain.

Every graph gets its own ROS_DOMAIN_ID from 80-89 and stays on loopback; every process is
started with subprocess and stopped by its pid. A graph holds a lock on its domain
(/tmp/stretch_pref_ros_domain_<N>.lock) while it lives, so two runs of this suite on one
machine take turns on a domain instead of hearing each other's messages.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.domain_lock import lock_domain

HERE = Path(__file__).resolve().parent
PYTHON = sys.executable
CLI = [PYTHON, "-m", "stretch_pref.cli.main"]


def ros_env(domain: int) -> dict[str, str]:
    assert 80 <= domain <= 89, "the bag tests own ROS_DOMAIN_ID 80-89"
    env = dict(os.environ)
    env.update(
        ROS_DOMAIN_ID=str(domain),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
        PYTHONUNBUFFERED="1",
    )
    return env


class Proc:
    """A child process with its output in a log file; stopped by pid, never by name."""

    def __init__(self, cmd: list[str], log: Path, env: dict[str, str]) -> None:
        self.log = log
        self._fh = log.open("wb")
        self.popen = subprocess.Popen(cmd, stdout=self._fh, stderr=subprocess.STDOUT, env=env)

    @property
    def pid(self) -> int:
        return self.popen.pid

    def text(self) -> str:
        return self.log.read_text(encoding="utf-8", errors="replace")

    def wait_for(self, needle: str, timeout: float = 20.0) -> None:
        deadline = time.monotonic() + timeout
        while needle not in self.text():
            if self.popen.poll() is not None:
                raise AssertionError(f"{self.log.name} exited early:\n{self.text()}")
            if time.monotonic() > deadline:
                raise AssertionError(f"no {needle!r} in {self.log.name}:\n{self.text()}")
            time.sleep(0.05)

    def json_lines(self) -> list[dict]:
        out = []
        for line in self.text().splitlines():
            if line.startswith("{"):
                with contextlib.suppress(ValueError):
                    out.append(json.loads(line))
        return out

    def signal(self, sig: int) -> None:
        if self.popen.poll() is None:
            os.kill(self.pid, sig)

    def wait(self, timeout: float = 20.0) -> int:
        try:
            return self.popen.wait(timeout)
        finally:
            self._fh.close()

    def stop(self) -> None:
        """SIGINT, then SIGKILL if it does not end."""
        if self.popen.poll() is None:
            self.signal(signal.SIGINT)
            try:
                self.popen.wait(10)
            except subprocess.TimeoutExpired:
                self.signal(signal.SIGKILL)
                self.popen.wait(5)
        self._fh.close()


class Graph:
    """Starts the processes of one test graph on one domain and stops them all after."""

    def __init__(self, domain: int, tmp: Path) -> None:
        self.domain = domain
        self.env = ros_env(domain)
        self.tmp = tmp
        self.procs: list[Proc] = []
        self._lock = lock_domain(domain)

    def start(self, name: str, cmd: list[str]) -> Proc:
        proc = Proc(cmd, self.tmp / f"{name}.log", self.env)
        self.procs.append(proc)
        return proc

    def recorder(self, out: Path, *params: str, name: str = "recorder") -> Proc:
        args = ["-p", f"output:={out}", "-p", "flush_interval_s:=0.25"]
        for p in params:
            args += ["-p", p]
        cmd = [PYTHON, "-m", "stretch_pref.nodes.recorder", "--ros-args", "-r", f"__node:={name}"]
        proc = self.start(name, cmd + args)
        proc.wait_for("recording ")
        return proc

    def publisher(self, *args: str, name: str = "publisher") -> Proc:
        return self.start(name, [PYTHON, str(HERE / "publish.py"), *args])

    def stop_all(self) -> None:
        for proc in reversed(self.procs):
            proc.stop()
        self._lock.close()  # type: ignore[attr-defined]  # releases the flock


@pytest.fixture
def graph_factory(tmp_path: Path) -> Iterator:
    graphs: list[Graph] = []

    def make(domain: int) -> Graph:
        g = Graph(domain, tmp_path)
        graphs.append(g)
        return g

    yield make
    for g in graphs:
        g.stop_all()


def run_cli(
    *args: str, env: dict[str, str] | None = None, timeout: float = 120
) -> subprocess.CompletedProcess:
    return subprocess.run(
        [*CLI, *args], capture_output=True, text=True, env=env, timeout=timeout, check=False
    )


@pytest.fixture(scope="session")
def scenario_bag(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, int]]:
    """A whole run (tests/bags/scenario.py) through the real recorder: (bag, published)."""
    tmp = tmp_path_factory.mktemp("scenario")
    g = Graph(80, tmp)
    try:
        rec = g.recorder(tmp / "run")
        run = g.start("scenario", [PYTHON, str(HERE / "scenario.py")])
        assert run.wait(90) == 0, run.text()
        rec.signal(signal.SIGINT)
        assert rec.wait(20) == 0, rec.text()
    finally:
        g.stop_all()
    return tmp / "run", run.json_lines()[-1]["published"]
