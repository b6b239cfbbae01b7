"""QoS profiles as a bag stores them (rosbags ``Qos``), and what playback offers from them.

The recorder stores every publisher's offered profile per topic (rosbag2's
``offered_qos_profiles``); the player restores reliability and durability from them so a
latched topic is latched again. Pure: the rclpy conversions live in the nodes.
"""

from __future__ import annotations

from collections.abc import Sequence

from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)

#: rmw's "infinite" duration (Jazzy): INT64_MAX nanoseconds.
INFINITE_NS = 2**63 - 1
#: Deepest history the player keeps for a latched topic (late joiners get this many).
MAX_LATCHED_DEPTH = 1000


def qos_time(ns: int) -> QosTime:
    sec, nsec = divmod(int(ns), 1_000_000_000)
    return QosTime(sec, nsec)


def time_ns(t: QosTime) -> int:
    return t.sec * 1_000_000_000 + t.nsec


def make_qos(
    *,
    reliability: QosReliability = QosReliability.RELIABLE,
    durability: QosDurability = QosDurability.VOLATILE,
    history: QosHistory = QosHistory.KEEP_LAST,
    depth: int = 10,
) -> Qos:
    """A profile with rmw's defaults for everything but the four policies that matter here."""
    infinite = qos_time(INFINITE_NS)
    return Qos(
        history=history,
        depth=depth,
        reliability=reliability,
        durability=durability,
        deadline=infinite,
        lifespan=infinite,
        liveliness=QosLiveliness.AUTOMATIC,
        liveliness_lease_duration=infinite,
        avoid_ros_namespace_conventions=False,
    )


def is_latched(profiles: Sequence[Qos]) -> bool:
    """Every offering publisher was transient local (so a late subscriber got its history)."""
    return bool(profiles) and all(p.durability == QosDurability.TRANSIENT_LOCAL for p in profiles)


def is_reliable(profiles: Sequence[Qos]) -> bool:
    return bool(profiles) and all(p.reliability == QosReliability.RELIABLE for p in profiles)


def playback_qos(profiles: Sequence[Qos], message_count: int) -> Qos:
    """What a player offers for a recorded topic, as ``ros2 bag play`` does from the bag.

    Reliability and durability come from the recorded publishers (best effort if any was,
    transient local only if all were). A latched topic keeps every recorded message in its
    history (up to MAX_LATCHED_DEPTH), so a node that joins late still sees all of them.
    """
    reliability = (
        QosReliability.RELIABLE
        if not profiles or is_reliable(profiles)
        else QosReliability.BEST_EFFORT
    )
    if is_latched(profiles):
        depth = max(1, min(MAX_LATCHED_DEPTH, message_count))
        return make_qos(
            reliability=reliability, durability=QosDurability.TRANSIENT_LOCAL, depth=depth
        )
    return make_qos(reliability=reliability, depth=1000)


def describe(profile: Qos) -> str:
    """A short human form, e.g. ``reliable transient_local keep_last(10)``.

    A publisher's history is not announced over DDS, so recorded profiles usually have
    none ("unknown"); it is left out then.
    """
    words = [profile.reliability.name.lower(), profile.durability.name.lower()]
    if profile.history == QosHistory.KEEP_LAST:
        words.append(f"keep_last({profile.depth})")
    elif profile.history == QosHistory.KEEP_ALL:
        words.append("keep_all")
    return " ".join(words)


__all__ = [
    "INFINITE_NS",
    "MAX_LATCHED_DEPTH",
    "describe",
    "is_latched",
    "is_reliable",
    "make_qos",
    "playback_qos",
    "qos_time",
    "time_ns",
]
