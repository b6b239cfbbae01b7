"""Reading a bag back: topics with types, counts and QoS, raw messages, JSON payloads.

A thin layer over ``rosbags.rosbag2.Reader`` that the tools share. Every failure to open
is an InputError with one line; a bag whose recorder was killed (no metadata.yaml) says
so and names ``stretch-pref bag recover``.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from rosbags.interfaces import Connection, Qos
from rosbags.rosbag2 import Reader
from rosbags.rosbag2.errors import ReaderError

from stretch_pref.bags.cdr import decode_string
from stretch_pref.bags.writer import typestore
from stretch_pref.errors import InputError

STRING = "std_msgs/msg/String"


@dataclass(frozen=True)
class TopicInfo:
    """One recorded topic: its type, message count and the QoS its publishers offered."""

    name: str
    msgtype: str
    count: int
    qos: tuple[Qos, ...]


@dataclass(frozen=True)
class Message:
    """One recorded message: topic, log time (receive time, ns) and serialized bytes."""

    topic: str
    log_ns: int
    data: bytes


@dataclass(frozen=True)
class JsonMessage:
    """A std_msgs/String message's JSON; ``payload`` is None if it was not valid JSON."""

    log_ns: int
    text: str
    payload: Any = field(default=None)


class Bag:
    """A rosbag2 bag open for reading; use as a context manager or call close()."""

    def __init__(self, path: str | Path) -> None:
        p = Path(path)
        if p.is_file() and p.suffix == ".mcap":
            p = p.parent
        if not p.is_dir():
            raise InputError(f"{p}: no such bag directory")
        if not (p / "metadata.yaml").is_file():
            hint = (
                " (its recorder was killed?) run `stretch-pref bag recover`"
                if any(p.glob("*.mcap"))
                else ""
            )
            raise InputError(f"{p}: not a complete bag, no metadata.yaml{hint}")
        self.path = p
        try:
            self._reader = Reader(p)
            self._reader.open()
        except (ReaderError, OSError, ValueError, KeyError) as exc:
            msg = " ".join(str(exc).split())
            raise InputError(
                f"{p}: cannot read the bag: {msg}; try `stretch-pref bag recover`"
            ) from exc
        self._by_topic: dict[str, Connection] = {c.topic: c for c in self._reader.connections}
        self.topics: dict[str, TopicInfo] = {
            name: TopicInfo(
                name,
                info.msgtype or "",
                info.msgcount,
                tuple(
                    q for c in info.connections for q in getattr(c.ext, "offered_qos_profiles", [])
                ),
            )
            for name, info in self._reader.topics.items()
        }

    # -- summary ------------------------------------------------------------------------
    @property
    def message_count(self) -> int:
        return int(self._reader.message_count)

    @property
    def start_ns(self) -> int:
        return int(self._reader.start_time) if self.message_count else 0

    @property
    def end_ns(self) -> int:
        return int(self._reader.end_time) if self.message_count else 0

    @property
    def duration_s(self) -> float:
        return int(self._reader.duration) / 1e9 if self.message_count else 0.0

    @property
    def storage(self) -> str:
        return "mcap" if any(self.path.glob("*.mcap")) else "sqlite3"

    @property
    def files(self) -> list[Path]:
        return sorted(f for f in self.path.iterdir() if f.suffix in (".mcap", ".db3"))

    @property
    def size_bytes(self) -> int:
        return sum(f.stat().st_size for f in self.files)

    def custom_data(self) -> dict[str, str]:
        try:
            meta = yaml.safe_load((self.path / "metadata.yaml").read_text(encoding="utf-8"))
            data = meta["rosbag2_bagfile_information"].get("custom_data") or {}
            return {str(k): str(v) for k, v in data.items()}
        except (OSError, yaml.YAMLError, KeyError, TypeError, AttributeError):
            return {}

    # -- messages -----------------------------------------------------------------------
    def messages(
        self,
        topics: Iterable[str] | None = None,
        *,
        start_ns: int | None = None,
        stop_ns: int | None = None,
    ) -> Iterator[Message]:
        """Messages in log-time order, optionally of some topics and within [start, stop)."""
        if topics is None:
            conns: list[Connection] = list(self._by_topic.values())
        else:
            conns = [self._by_topic[t] for t in topics if t in self._by_topic]
            if not conns:
                return
        for conn, stamp, data in self._reader.messages(conns, start=start_ns, stop=stop_ns):
            yield Message(conn.topic, int(stamp), bytes(data))

    def json_messages(self, topic: str) -> Iterator[JsonMessage]:
        """The JSON payloads of one std_msgs/String topic (payload None where invalid)."""
        if topic not in self.topics:
            return
        for msg in self.messages([topic]):
            try:
                text = decode_string(msg.data)
            except ValueError:
                yield JsonMessage(msg.log_ns, "", None)
                continue
            try:
                payload = json.loads(text)
            except (ValueError, RecursionError):
                payload = None
            yield JsonMessage(msg.log_ns, text, payload)

    def payloads(self, topic: str) -> list[tuple[int, dict[str, Any]]]:
        """(log time, object) of the valid JSON objects on a topic."""
        return [
            (m.log_ns, m.payload) for m in self.json_messages(topic) if isinstance(m.payload, dict)
        ]

    def decode(self, msg: Message) -> Any:
        """A standard message deserialized by rosbags (fields as attributes)."""
        msgtype = self.topics[msg.topic].msgtype
        if msgtype == STRING:
            return decode_string(msg.data)
        return typestore().deserialize_cdr(msg.data, msgtype)

    def close(self) -> None:
        if self._reader.is_open:
            self._reader.close()

    def __enter__(self) -> Bag:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def open_bag(path: str | Path) -> Bag:
    return Bag(path)


__all__ = ["Bag", "JsonMessage", "Message", "TopicInfo", "open_bag"]
