"""Fixtures of the reliability suite: the ledger, the loopback fake model, domains 100-119.

Every graph of this suite runs on its own ROS_DOMAIN_ID in 100-119 (other suites own other
ranges), localhost-only discovery (except the two-host test, in its own namespaces), and
is stopped by pid.
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from tests.reliability.fake_openai import FakeOpenAI
from tests.reliability.ledger import Ledger

DOMAINS = range(100, 120)


def domain(n: int) -> int:
    """The n-th domain of this suite (each test module takes fixed ones)."""
    d = 100 + n
    assert d in DOMAINS, "the reliability tests own ROS_DOMAIN_ID 100-119"
    return d


@pytest.fixture
def ledger(request: pytest.FixtureRequest) -> Ledger:
    return Ledger(request.node.nodeid)


@pytest.fixture
def fake_openai() -> Iterator[FakeOpenAI]:
    with FakeOpenAI() as server:
        yield server
