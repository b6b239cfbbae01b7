"""Writing a rosbag2 bag: version 9 metadata plus one MCAP file (ros2 profile, cdr, ros2msg).

``rosbags.rosbag2.Writer`` does the format; this adds what a live recorder needs: one
connection per topic with its publishers' offered QoS, and chunks closed and flushed to
the operating system at least every ``flush_interval_s``, so a SIGKILL loses at most that
much (``bags.recover`` reads back everything flushed).
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from rosbags.interfaces import Connection, Qos
from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore
from rosbags.typesys.store import Typestore

#: The message types a bag is written with: ROS 2 Jazzy's, as the graph runs.
STORE = Stores.ROS2_JAZZY
_TYPESTORE: Typestore | None = None


def typestore() -> Typestore:
    """The Jazzy typestore (built once: it is a few hundred type definitions)."""
    global _TYPESTORE
    if _TYPESTORE is None:
        _TYPESTORE = get_typestore(STORE)
    return _TYPESTORE


class BagWriter:
    """A bag open for writing; topics are added once, with the QoS their publishers offer."""

    def __init__(
        self,
        path: str | Path,
        *,
        flush_interval_s: float = 1.0,
        custom_data: Mapping[str, str] | None = None,
        compression: str = "none",
        store: Typestore | None = None,
    ) -> None:
        """``compression`` "zstd" compresses each MCAP chunk (readers decompress it)."""
        self.path = Path(path)
        self.flush_interval_s = flush_interval_s
        self._store = store or typestore()
        self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        if compression == "zstd":
            self._writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        elif compression != "none":
            raise ValueError(f"compression {compression!r} is not none or zstd")
        for key, value in (custom_data or {}).items():
            self._writer.set_custom_data(key, value)
        self._writer.open()
        self._connections: dict[str, Connection] = {}
        self.counts: dict[str, int] = {}
        self._last_flush = time.monotonic()
        self.closed = False

    @property
    def mcap_path(self) -> Path:
        return self.path / f"{self.path.name}.mcap"

    def set_custom_data(self, key: str, value: str) -> None:
        """A key of metadata.yaml's custom_data (written at close)."""
        self._writer.set_custom_data(key, value)

    def knows(self, msgtype: str) -> bool:
        return msgtype in self._store.fielddefs

    def has_topic(self, topic: str) -> bool:
        return topic in self._connections

    def add_topic(self, topic: str, msgtype: str, offered_qos: Sequence[Qos] = ()) -> None:
        """Register a topic; a type outside the Jazzy typestore is a ValueError."""
        if topic in self._connections:
            return
        if not self.knows(msgtype):
            raise ValueError(f"{topic}: type {msgtype} is not a ROS 2 Jazzy message type")
        self._connections[topic] = self._writer.add_connection(
            topic, msgtype, typestore=self._store, offered_qos_profiles=list(offered_qos)
        )
        self.counts[topic] = 0

    def write(self, topic: str, timestamp_ns: int, data: bytes | memoryview) -> None:
        self._writer.write(self._connections[topic], timestamp_ns, data)
        self.counts[topic] += 1
        if time.monotonic() - self._last_flush >= self.flush_interval_s:
            self.flush()

    def flush(self) -> bool:
        """Close the pending chunk and hand it to the OS; False if nothing was pending."""
        self._last_flush = time.monotonic()
        storage: Any = self._writer.storage
        chunk = getattr(storage, "chunk", None)
        if chunk is None or not getattr(chunk, "msgs", None):
            return False
        storage.close_chunk()
        storage.bio.flush()
        return True

    def close(self) -> None:
        """Finish the MCAP (summary, footer) and write metadata.yaml. Idempotent."""
        if self.closed:
            return
        self.closed = True
        self._writer.close()

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


__all__ = ["STORE", "BagWriter", "typestore"]
