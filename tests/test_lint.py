"""The code base stays ruff clean (check and format), as pyproject.toml configures."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

RUFF = str(Path(sys.executable).with_name("ruff"))
PATHS = ["src", "tests", "bench"]


def test_ruff_check(repo: Path) -> None:
    proc = subprocess.run(
        [RUFF, "check", "--output-format", "concise", *PATHS],
        cwd=repo,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_ruff_format(repo: Path) -> None:
    proc = subprocess.run(
        [RUFF, "format", "--check", *PATHS], cwd=repo, capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
