"""What `bag play` publishes, in which order, at what offsets, with which QoS.

Pure planning over a Bag: the rclpy player (``stretch_pref.nodes.bag_player``) only
creates the publishers and keeps the time. Starting part-way (``start_s``), the latched
topics' messages from before the start are published first, at once, so a node under
debug sees the policy and parameters that were in force then, as it would have live.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass

from rosbags.interfaces import Qos

from stretch_pref.bags.qos import is_latched, playback_qos
from stretch_pref.bags.reader import Bag, Message
from stretch_pref.errors import InputError

CLOCK_TOPIC = "/clock"
#: Not replayed unless asked for by name: a recorded "ready" would fool launch scripts.
SKIPPED_BY_DEFAULT = ("/pref/status",)


@dataclass(frozen=True)
class PlayTopic:
    name: str
    msgtype: str
    qos: Qos
    latched: bool


@dataclass(frozen=True)
class PlayPlan:
    """The topics to offer and where the playback starts (log time, ns)."""

    topics: dict[str, PlayTopic]
    start_ns: int
    end_ns: int

    @property
    def duration_s(self) -> float:
        return max(0, self.end_ns - self.start_ns) / 1e9


def plan(
    bag: Bag,
    *,
    topics: Iterable[str] | None = None,
    start_s: float = 0.0,
    clock: bool = False,
) -> PlayPlan:
    """Topics with their playback QoS; InputError for a topic the bag does not hold."""
    if topics is None:
        names = [n for n in bag.topics if n not in SKIPPED_BY_DEFAULT]
    else:
        names = list(dict.fromkeys(topics))
    missing = [n for n in names if n not in bag.topics]
    if missing:
        raise InputError(f"{bag.path}: no topic {', '.join(missing)} in this bag")
    if clock:
        names = [n for n in names if n != CLOCK_TOPIC]  # the player's own /clock replaces it
    chosen = {
        n: PlayTopic(
            n,
            bag.topics[n].msgtype,
            playback_qos(bag.topics[n].qos, bag.topics[n].count),
            is_latched(bag.topics[n].qos),
        )
        for n in names
    }
    start_ns = bag.start_ns + int(start_s * 1e9)
    if bag.message_count and start_ns > bag.end_ns:
        raise InputError(f"--start {start_s}: the bag lasts only {bag.duration_s:.3f} s")
    return PlayPlan(chosen, start_ns, bag.end_ns)


def catch_up(bag: Bag, play: PlayPlan) -> list[Message]:
    """The latched topics' messages logged before the start (each topic's last ``depth``)."""
    latched = [t for t in play.topics.values() if t.latched]
    if not latched or play.start_ns <= bag.start_ns:
        return []
    kept: dict[str, list[Message]] = {t.name: [] for t in latched}
    for msg in bag.messages(kept, stop_ns=play.start_ns):
        kept[msg.topic] = (kept[msg.topic] + [msg])[-play.topics[msg.topic].qos.depth :]
    return sorted((m for ms in kept.values() for m in ms), key=lambda m: m.log_ns)


def timeline(bag: Bag, play: PlayPlan) -> Iterator[Message]:
    """The messages to play from the start, in log-time order."""
    if play.topics:
        yield from bag.messages(play.topics, start_ns=play.start_ns)


__all__ = [
    "CLOCK_TOPIC",
    "SKIPPED_BY_DEFAULT",
    "PlayPlan",
    "PlayTopic",
    "catch_up",
    "plan",
    "timeline",
]
