"""Supply chain: the lock is verified by hash, litellm is the vetted pin, sockets are guarded.

litellm 1.107.0 (and, reportedly, 1.82.7-1.82.8) were compromised releases: the installed
version must be exactly the vetted pin, and ``make setup`` must refuse any file whose hash
is not the locked one. The socket guard of tests/conftest.py is proven to block, so an
accidental network call in any test is a failure, not a request.
"""

from __future__ import annotations

import asyncio
import base64
import hashlib
import re
import socket
import subprocess
import sys
import zipfile
from importlib import metadata
from pathlib import Path

import pytest

from tests.conftest import NetworkBlocked, _allowed
from tests.reliability.ledger import Ledger

REPO = Path(__file__).resolve().parents[2]
VETTED_LITELLM = "1.111.0"


def _lock_entries(text: str) -> dict[str, tuple[str, list[str]]]:
    """name -> (version, hashes) of every requirement in a pip-compile lock."""
    out: dict[str, tuple[str, list[str]]] = {}
    joined = re.sub(r"\\\n\s*", " ", text)
    for line in joined.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line or line.startswith("-"):
            continue
        m = re.match(r"([A-Za-z0-9_.\-\[\],]+)==([^\s;]+)", line)
        assert m, f"a lock line that is not an exact pin: {line[:80]}"
        name = re.sub(r"\[.*\]", "", m.group(1)).lower().replace("_", "-")
        out[name] = (m.group(2), re.findall(r"--hash=sha256:([0-9a-f]{64})", line))
    return out


def test_installed_litellm_is_the_vetted_pin(ledger: Ledger) -> None:
    pyproject = (REPO / "pyproject.toml").read_text(encoding="utf-8")
    assert f'"litellm=={VETTED_LITELLM}"' in pyproject, "pyproject must pin the vetted litellm"
    version, hashes = _lock_entries((REPO / "requirements.lock").read_text(encoding="utf-8"))[
        "litellm"
    ]
    assert version == VETTED_LITELLM and hashes, "requirements.lock must pin it with hashes"
    installed = metadata.version("litellm")
    assert installed == VETTED_LITELLM, (
        f"installed litellm {installed} is not the vetted {VETTED_LITELLM}: run make setup"
    )
    ledger.inputs("supply chain: litellm pin", 1)


def test_every_lock_entry_is_pinned_with_hashes_and_setup_requires_them(ledger: Ledger) -> None:
    entries = _lock_entries((REPO / "requirements.lock").read_text(encoding="utf-8"))
    assert len(entries) > 50
    unhashed = [n for n, (_v, h) in entries.items() if not h]
    assert not unhashed, f"lock entries without a hash: {unhashed}"
    makefile = (REPO / "Makefile").read_text(encoding="utf-8")
    install = [ln for ln in makefile.splitlines() if "-r requirements.lock" in ln]
    assert install and all("--require-hashes" in ln for ln in install)
    ledger.inputs("supply chain: lock entries", len(entries))


def _tiny_wheel(folder: Path) -> Path:
    """A minimal, valid pure-Python wheel built by hand (no network, no build backend)."""
    name, version = "sp_tiny", "0.1"
    files = {
        f"{name}/__init__.py": b"VALUE = 1\n",
        f"{name}-{version}.dist-info/METADATA": (
            f"Metadata-Version: 2.1\nName: sp-tiny\nVersion: {version}\n".encode()
        ),
        f"{name}-{version}.dist-info/WHEEL": (
            b"Wheel-Version: 1.0\nGenerator: hand\nRoot-Is-Purelib: true\nTag: py3-none-any\n"
        ),
    }
    record_name = f"{name}-{version}.dist-info/RECORD"
    lines = []
    for path, data in files.items():
        digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()
        lines.append(f"{path},sha256={digest},{len(data)}")
    lines.append(f"{record_name},,")
    files[record_name] = ("\n".join(lines) + "\n").encode()
    wheel = folder / f"{name}-{version}-py3-none-any.whl"
    with zipfile.ZipFile(wheel, "w") as z:
        for path, data in files.items():
            z.writestr(path, data)
    return wheel


def _pip_install(lock: Path, wheels: Path, target: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--no-index",
            "--find-links",
            str(wheels),
            "--require-hashes",
            "--no-deps",
            "--disable-pip-version-check",
            "--no-cache-dir",
            "--target",
            str(target),
            "-r",
            str(lock),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_pip_refuses_a_lock_line_with_a_wrong_hash(tmp_path: Path, ledger: Ledger) -> None:
    wheels = tmp_path / "wheels"
    wheels.mkdir()
    wheel = _tiny_wheel(wheels)
    good = hashlib.sha256(wheel.read_bytes()).hexdigest()
    bad = hashlib.sha256(b"not the wheel").hexdigest()
    lock = tmp_path / "bad.lock"
    lock.write_text(f"sp-tiny==0.1 \\\n    --hash=sha256:{bad}\n", encoding="utf-8")
    refused = _pip_install(lock, wheels, tmp_path / "t1")
    assert refused.returncode != 0
    assert "DO NOT MATCH THE HASHES" in refused.stderr, refused.stderr[-2000:]
    assert not (tmp_path / "t1" / "sp_tiny").exists()
    # the same wheel with its true hash installs: the refusal was the hash, nothing else
    lock.write_text(f"sp-tiny==0.1 \\\n    --hash=sha256:{good}\n", encoding="utf-8")
    accepted = _pip_install(lock, wheels, tmp_path / "t2")
    assert accepted.returncode == 0, accepted.stderr[-2000:]
    assert (tmp_path / "t2" / "sp_tiny" / "__init__.py").is_file()
    # and an unpinned line is refused under --require-hashes as well
    lock.write_text("sp-tiny==0.1\n", encoding="utf-8")
    unhashed = _pip_install(lock, wheels, tmp_path / "t3")
    assert unhashed.returncode != 0 and "hash" in unhashed.stderr.lower()
    ledger.inputs("supply chain: tampered lock lines", 2, refused=2)


@pytest.mark.parametrize(
    "address",
    [("192.0.2.1", 443), ("8.8.8.8", 53), ("2001:db8::1", 443), ("api.openai.com", 443)],
)
def test_the_socket_guard_blocks_anything_beyond_loopback(
    address: tuple[str, int], ledger: Ledger
) -> None:
    family = socket.AF_INET6 if ":" in address[0] else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as s, pytest.raises(NetworkBlocked):
        s.connect(address)
    with socket.socket(family, socket.SOCK_STREAM) as s, pytest.raises(NetworkBlocked):
        s.connect_ex(address)
    ledger.inputs("socket guard: outbound connections", 2, refused=2)


def test_the_guard_also_stops_asyncio_and_http_clients(ledger: Ledger) -> None:
    """The clients litellm uses go through socket.connect too (asyncio, httpx)."""
    import httpx

    async def attempt() -> None:
        await asyncio.open_connection("192.0.2.1", 443)

    with pytest.raises(NetworkBlocked):
        asyncio.run(attempt())
    with pytest.raises((NetworkBlocked, httpx.ConnectError)) as info:
        httpx.get("http://192.0.2.1/", timeout=2)
    assert "only loopback" in str(info.value)
    ledger.inputs("socket guard: outbound connections", 2, refused=2)


def test_loopback_and_link_local_stay_allowed() -> None:
    with socket.socket() as server:
        server.bind(("127.0.0.1", 0))
        server.listen(1)
        with socket.socket() as client:
            client.connect(server.getsockname())
            conn, _ = server.accept()
            conn.close()
    # link-local (the two-host test's own veth namespaces) passes the guard
    assert _allowed(("169.254.77.2", 7400)) and _allowed(("fe80::1%veth0", 7400, 0, 0))
    assert not _allowed(("10.0.0.1", 7400)) and not _allowed(("example.org", 80))
