"""`bag play` into a live graph, recorded again by a second recorder: the same messages in
the same order, with the recorded gaps scaled by --rate; latched topics stay latched."""

from __future__ import annotations

import itertools
import signal
import statistics
import time
from pathlib import Path

import pytest

from stretch_pref.bags import open_bag

from .conftest import CLI, Graph

pytestmark = [pytest.mark.ros, pytest.mark.slow]

GAPS_MS = "40,120,240,80"  # a cycle of uneven gaps: timing errors cannot hide in a steady rate
COUNT = 16
WAIT = ("--delay", "0.2", "--wait-subscribers", "1")  # start once the recorder is matched


@pytest.fixture(scope="module")
def source_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    tmp = tmp_path_factory.mktemp("play_source")
    g = Graph(85, tmp)
    try:
        rec = g.recorder(tmp / "source")
        pub = g.publisher(
            *("--count", str(COUNT), "--gaps-ms", GAPS_MS, "--latched", "2"),
            *("--topics", "/stretch/task_state,/odom"),
        )
        assert pub.wait(60) == 0, pub.text()
        rec.signal(signal.SIGINT)
        assert rec.wait(20) == 0
    finally:
        g.stop_all()
    return tmp / "source"


def _times(bag: Path, topics: tuple[str, ...]) -> list[tuple[str, int, bytes]]:
    with open_bag(bag) as b:
        return [(m.topic, m.log_ns, m.data) for m in b.messages(topics)]


@pytest.mark.parametrize(("rate", "domain"), [(1.0, 86), (5.0, 87)])
def test_play_reproduces_sequence_and_timing(
    source_bag: Path, graph_factory, tmp_path: Path, rate: float, domain: int
) -> None:
    g = graph_factory(domain)
    rec = g.recorder(tmp_path / "replayed")
    player = g.start(
        "player",
        [*CLI, "bag", "play", str(source_bag), "--rate", str(rate), *WAIT],
    )
    assert player.wait(60) == 0, player.text()
    time.sleep(0.3)
    rec.signal(signal.SIGINT)
    assert rec.wait(20) == 0
    streams = ("/stretch/task_state", "/odom")
    original = _times(source_bag, streams)
    replayed = _times(tmp_path / "replayed", streams)
    for topic in streams:  # each topic's messages, byte for byte, in order
        assert [d for t, _, d in replayed if t == topic] == [
            d for t, _, d in original if t == topic
        ]
    # across topics, order is what the rmw delivers: the same but for near-simultaneous pairs
    misplaced = sum(a != b for (a, _, _), (b, _, _) in zip(replayed, original, strict=True))
    assert misplaced <= len(original) // 5
    with open_bag(tmp_path / "replayed") as b:
        assert b.topics["/pref/policy"].count == 2  # the latched ones, re-latched
        assert b.topics["/pref/policy"].qos[0].durability.name == "TRANSIENT_LOCAL"
    # when each task state came, relative to the first, against the recording / rate. Arrival
    # times at the recorder carry the machine's scheduling noise (one message ~100 ms late on
    # a loaded 2-core CI runner), so judge the scale by a robust fit: the median of the
    # pairwise slopes (Theil-Sen) ignores a few late messages, a wrong --rate does not hide in
    # it (1/5 or 5x), and the player keeps absolute deadlines, so most messages stay on time.
    orig = [ns for t, ns, _ in original if t == "/stretch/task_state"]
    new = [ns for t, ns, _ in replayed if t == "/stretch/task_state"]
    want = [(ns - orig[0]) / 1e9 / rate for ns in orig]
    got = [(ns - new[0]) / 1e9 for ns in new]
    slopes = [
        (got[j] - got[i]) / (want[j] - want[i])
        for i, j in itertools.combinations(range(len(want)), 2)
        if want[j] - want[i] > 0.02
    ]
    assert 0.9 < statistics.median(slopes) < 1.1, slopes
    shift = statistics.median(x - w for w, x in zip(want, got, strict=True))  # the first may lag
    errors = sorted(abs(x - w - shift) for w, x in zip(want, got, strict=True))
    assert statistics.median(errors) < 0.01, errors  # most on their deadline


def test_play_stops_cleanly_on_ctrl_c_and_serves_clock(
    source_bag: Path, graph_factory, tmp_path: Path
) -> None:
    with open_bag(source_bag) as b:
        first = next(b.messages(["/stretch/task_state"])).log_ns
        start_s = (first - b.start_ns) / 1e9 - 0.01  # skip the wait before streaming began
    g = graph_factory(88)
    rec = g.recorder(tmp_path / "clocked", "topics:=[/clock, /stretch/task_state, /pref/policy]")
    player = g.start(
        "player",
        [
            *(*CLI, "bag", "play", str(source_bag), "--loop", "--clock", "50", *WAIT),
            *("--start", f"{start_s:.3f}", "--topics", "/stretch/task_state", "/pref/policy"),
        ],
    )
    player.wait_for("matched")
    time.sleep(4.0)  # a loop lasts ~1.9 s
    player.signal(signal.SIGINT)
    assert player.wait(10) == 0, player.text()
    assert "interrupted" in player.text()
    rec.signal(signal.SIGINT)
    assert rec.wait(20) == 0
    with open_bag(tmp_path / "clocked") as b:
        clocks = [b.decode(m).clock for m in b.messages(["/clock"])]
        states = b.topics["/stretch/task_state"].count
        latched = b.topics["/pref/policy"].count
    assert latched >= 2  # published before --start, caught up at the start of each loop
    assert states > COUNT  # it looped
    assert len(clocks) > 100  # ~50 Hz for more than 3.5 s
    stamps = [c.sec + c.nanosec / 1e9 for c in clocks]
    backwards = sum(1 for a, b in itertools.pairwise(stamps) if b < a)
    assert backwards <= states // COUNT  # monotonic, except where a new loop starts over
