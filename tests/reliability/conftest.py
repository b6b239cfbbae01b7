"""Fixtures of the reliability suite: the ledger, the loopback fake model, domains 100-119.

Every graph of this suite runs on its own ROS_DOMAIN_ID in 100-119 (other suites own other
ranges), localhost-only discovery (except the two-host test, in its own namespaces), and
is stopped by pid.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.reliability.fake_openai import FakeOpenAI
from tests.reliability.ledger import Ledger

DOMAINS = range(100, 120)


def domain(n: int) -> int:
    """The n-th domain of this suite (each test module takes fixed ones)."""
    d = 100 + n
    assert d in DOMAINS, "the reliability tests own ROS_DOMAIN_ID 100-119"
    return d


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Third-party import noise (litellm's ReadOnly TypedDicts, lark's sre modules), hidden."""
    here = Path(__file__).parent
    for item in items:
        if here in item.path.parents:
            item.add_marker(pytest.mark.filterwarnings("ignore:.*ReadOnly.*:UserWarning"))
            item.add_marker(pytest.mark.filterwarnings("ignore:module 'sre_.*:DeprecationWarning"))
            item.add_marker(
                pytest.mark.filterwarnings("ignore:coroutine .* was never awaited:RuntimeWarning")
            )


@pytest.fixture
def ledger(request: pytest.FixtureRequest) -> Ledger:
    return Ledger(request.node.nodeid)


@pytest.fixture
def fake_openai() -> Iterator[FakeOpenAI]:
    with FakeOpenAI() as server:
        yield server
