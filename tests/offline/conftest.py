"""Shared fixtures for the offline backend's tests: the example participants."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from stretch_pref.contracts import Context

REPO = Path(__file__).resolve().parents[2]
PARTICIPANTS = sorted((REPO / "examples" / "participants").glob("*.yaml"))
EXPECTATIONS = yaml.safe_load(
    (REPO / "tests" / "data" / "participant_expectations.yaml").read_text()
)


def load(path: Path) -> Context:
    return Context.model_validate(yaml.safe_load(path.read_text(encoding="utf-8")))


@pytest.fixture(scope="session")
def participants() -> dict[str, Context]:
    return {p.stem: load(p) for p in PARTICIPANTS}
