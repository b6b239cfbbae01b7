"""Recovering a bag whose recorder was killed (SIGKILL, power loss): no metadata.yaml and
no MCAP summary or footer, so neither rosbags nor ``ros2 bag`` opens it.

The MCAP records are read in order with ``mcap``'s stream reader until the data runs out;
everything in complete chunks (schemas, channels with their QoS, messages) is written to
a new, complete bag. What is lost is the chunk that was being written: with the
recorder's periodic flush, at most its last ``flush_interval_s``.
"""

from __future__ import annotations

import json
import shutil
import struct
from dataclasses import dataclass, field
from pathlib import Path

from mcap.exceptions import McapError
from mcap.records import Channel, Footer, Message, Schema
from mcap.stream_reader import StreamReader
from rosbags.rosbag2.metadata import parse_qos

from stretch_pref.bags.writer import BagWriter
from stretch_pref.errors import InputError

#: Where the original MCAP goes after an in-place recovery (kept for forensics).
TRUNCATED_SUFFIX = ".truncated"


@dataclass
class Recovery:
    """What a recovery read and wrote."""

    source: list[Path]
    output: Path
    messages: int = 0
    topics: dict[str, int] = field(default_factory=dict)
    complete: bool = False  # the source had a footer: nothing was lost
    lost_bytes: int = 0  # trailing bytes that did not form a complete record
    skipped: list[str] = field(default_factory=list)

    def as_dict(self) -> dict[str, object]:
        return {
            "source": [str(p) for p in self.source],
            "output": str(self.output),
            "messages": self.messages,
            "topics": self.topics,
            "complete": self.complete,
            "lost_bytes": self.lost_bytes,
            "skipped": self.skipped,
        }


def needs_recovery(bag: Path) -> bool:
    """True when the bag has MCAP data but no metadata.yaml, or an MCAP without a footer."""
    mcaps = sorted(bag.glob("*.mcap"))
    if not mcaps:
        return False
    if not (bag / "metadata.yaml").is_file():
        return True
    return any(not _has_footer(m) for m in mcaps)


def _has_footer(path: Path) -> bool:
    magic = b"\x89MCAP0\r\n"
    with path.open("rb") as fh:
        fh.seek(0, 2)
        if fh.tell() < 2 * len(magic) + 29:
            return False
        fh.seek(-len(magic), 2)
        return fh.read(len(magic)) == magic


def recover(bag: str | Path, out: str | Path | None = None) -> Recovery:
    """Rewrite what is readable of ``bag`` as a complete bag.

    With ``out`` the recovered bag is written there (a new directory); without it the bag
    is repaired in place and each original MCAP is kept beside it as ``*.mcap.truncated``.
    """
    src = Path(bag)
    if not src.is_dir():
        raise InputError(f"{src}: no such bag directory")
    mcaps = sorted(src.glob("*.mcap"))
    if not mcaps:
        raise InputError(f"{src}: holds no .mcap file to recover")
    if out is not None and Path(out).exists():
        raise InputError(f"{out}: exists already, not overwriting")
    staging = Path(out) if out is not None else src / ".recovering" / src.name
    if staging.exists():
        shutil.rmtree(staging)
    staging.parent.mkdir(parents=True, exist_ok=True)
    result = Recovery(source=mcaps, output=Path(out) if out is not None else src)
    writer = BagWriter(staging, flush_interval_s=3600.0)
    try:
        result.complete = all([_copy(m, writer, result) for m in mcaps])
        writer.set_custom_data("stretch_pref.recovered", json.dumps(result.as_dict()))
    finally:
        writer.close()
    if out is None:
        for m in mcaps:
            m.rename(m.with_name(m.name + TRUNCATED_SUFFIX))
        (src / "metadata.yaml").unlink(missing_ok=True)
        for f in staging.iterdir():
            f.rename(src / f.name)
        shutil.rmtree(src / ".recovering")
    return result


def _copy(path: Path, writer: BagWriter, result: Recovery) -> bool:
    """Copy the complete records of one MCAP file; True if it ended with its footer."""
    schemas: dict[int, Schema] = {}
    channels: dict[int, tuple[str, str]] = {}  # id -> (topic, type)
    size = path.stat().st_size
    good_end = 0
    complete = False
    with path.open("rb") as fh:
        try:
            for record in StreamReader(fh, record_size_limit=size).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    _add_channel(record, schemas, channels, writer, result)
                elif isinstance(record, Message):
                    topic = channels.get(record.channel_id)
                    if topic is not None:
                        writer.write(topic[0], record.log_time, record.data)
                        result.messages += 1
                        result.topics[topic[0]] = result.topics.get(topic[0], 0) + 1
                elif isinstance(record, Footer):
                    complete = True
                good_end = fh.tell()
        except (McapError, struct.error, EOFError, ValueError, UnicodeDecodeError):
            pass  # the data ends inside a record: that record (a chunk) is what is lost
    result.lost_bytes += 0 if complete else max(0, size - good_end)
    return complete


def _add_channel(
    record: Channel,
    schemas: dict[int, Schema],
    channels: dict[int, tuple[str, str]],
    writer: BagWriter,
    result: Recovery,
) -> None:
    schema = schemas.get(record.schema_id)
    if schema is None or record.message_encoding != "cdr":
        result.skipped.append(f"{record.topic}: no ros2msg schema or not cdr")
        return
    if not writer.knows(schema.name):
        result.skipped.append(f"{record.topic}: type {schema.name} unknown to ROS 2 Jazzy")
        return
    try:
        qos = parse_qos(record.metadata.get("offered_qos_profiles", ""))
    except Exception:
        qos = []
    writer.add_topic(record.topic, schema.name, qos)
    channels[record.id] = (record.topic, schema.name)


__all__ = ["TRUNCATED_SUFFIX", "Recovery", "needs_recovery", "recover"]
