"""Fixtures for the gateway tests: a fake provider at the network boundary."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from stretch_pref.llm.fake import FakeProvider, install_fake
from stretch_pref.llm.lite import litellm


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """litellm's lazily built TypedDicts warn about ReadOnly (pydantic): not ours, hidden."""
    here = Path(__file__).parent
    for item in items:
        if here in item.path.parents:
            item.add_marker(pytest.mark.filterwarnings("ignore:.*ReadOnly.*:UserWarning"))
            # early stop cancels calls inside litellm's dispatch, before it awaits the handler
            item.add_marker(
                pytest.mark.filterwarnings("ignore:coroutine .* was never awaited:RuntimeWarning")
            )


@pytest.fixture
def fake() -> Iterator[FakeProvider]:
    """``fake/<model>`` answered by a FakeProvider; set ``.behaviour``/``.latency_s`` per test."""
    saved = list(litellm.custom_provider_map)
    provider = install_fake("fake")
    yield provider
    litellm.custom_provider_map = saved
