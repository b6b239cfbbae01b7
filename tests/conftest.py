"""Test-session guards shared by every suite.

No test may reach beyond loopback: Python sockets that connect elsewhere fail loudly, so an
accidental network LLM call (or a litellm cost-map fetch) is a test failure, not a bill.
litellm is told to stay offline before anything can import it.
"""

from __future__ import annotations

import ipaddress
import os
import socket
from pathlib import Path

import pytest

os.environ.setdefault("LITELLM_LOCAL_MODEL_COST_MAP", "True")
os.environ.setdefault("LITELLM_OFFLINE_MODE", "true")
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

REPO = Path(__file__).resolve().parents[1]
_real_connect = socket.socket.connect
_real_connect_ex = socket.socket.connect_ex


def _allowed(address: object) -> bool:
    if not isinstance(address, tuple) or not address:
        return True  # AF_UNIX paths and the like stay on this machine
    host = str(address[0])
    if host in ("localhost", ""):
        return True
    try:
        ip = ipaddress.ip_address(host.split("%")[0])
    except ValueError:
        return False  # a host name: resolving it would already leave the machine
    return ip.is_loopback or ip.is_link_local  # link-local: the tests' own veth namespaces


class NetworkBlocked(RuntimeError):
    pass


def _guarded_connect(self: socket.socket, address: object) -> None:
    if not _allowed(address):
        raise NetworkBlocked(f"test tried to connect to {address!r}: only loopback is allowed")
    return _real_connect(self, address)


def _guarded_connect_ex(self: socket.socket, address: object) -> int:
    if not _allowed(address):
        raise NetworkBlocked(f"test tried to connect to {address!r}: only loopback is allowed")
    return _real_connect_ex(self, address)


socket.socket.connect = _guarded_connect  # type: ignore[method-assign]
socket.socket.connect_ex = _guarded_connect_ex  # type: ignore[method-assign]


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO


#: Suites that drive litellm with the fake provider (their warnings are litellm's, not ours).
_LITELLM_SUITES = ("llm", "pipeline", "reliability")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """litellm's lazily built TypedDicts warn about ReadOnly (pydantic), and an early stop
    cancels calls inside litellm's dispatch before it awaits the handler: hidden there."""
    suites = [REPO / "tests" / name for name in _LITELLM_SUITES]
    for item in items:
        if any(s in item.path.parents for s in suites):
            item.add_marker(pytest.mark.filterwarnings("ignore:.*ReadOnly.*:UserWarning"))
            item.add_marker(
                pytest.mark.filterwarnings("ignore:coroutine .* was never awaited:RuntimeWarning")
            )


@pytest.fixture
def fake():
    """``fake/<model>`` answered by a FakeProvider; set ``.behaviour``/``.latency_s`` per test."""
    from stretch_pref.llm.fake import install_fake
    from stretch_pref.llm.lite import litellm

    saved = list(litellm.custom_provider_map)
    provider = install_fake("fake")
    yield provider
    litellm.custom_provider_map = saved
