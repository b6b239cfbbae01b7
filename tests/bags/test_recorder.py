"""The recorder on real bags from real processes: round trip, signals, SIGKILL + recover,
redaction. Readers: rosbags, and the mcap library's ROS 2 decoder."""

from __future__ import annotations

import json
import signal
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.interfaces import QosDurability, QosReliability
from rosbags.rosbag2 import Reader

from stretch_pref.bags import open_bag, recover
from stretch_pref.bags.cdr import decode_string

from .conftest import run_cli

pytestmark = [pytest.mark.ros, pytest.mark.slow]

STREAMS = ["/stretch/task_state", "/pref/llm_calls", "/stretch/joint_states", "/odom", "/clock"]
CONTEXT = {
    "user_id": "P07",
    "request_id": "req-7",
    "background": {"diagnosis": "C4 spinal cord injury", "age": 52, "notes": "startles easily"},
    "feedback": [{"text": "It came at me too fast.", "phase": "approach_user"}],
}


def _seqs(bag: Path, topic: str) -> list[int]:
    with open_bag(bag) as b:
        return [m.payload["seq"] for m in b.json_messages(topic)]


def test_round_trip_counts_qos_latched_and_redaction(graph_factory, tmp_path: Path) -> None:
    g = graph_factory(81)
    pub = g.publisher(
        *(
            "--count",
            "300",
            "--rate",
            "300",
            "--latched",
            "3",
            "--subscribers",
            "2",
            "--one-subscriber",
            "/clock",
        ),
        *("--context", json.dumps(CONTEXT), "--best-effort", "/odom"),
    )  # /odom best effort: the recorders must notice and resubscribe to match it
    time.sleep(1.0)  # the latched messages are out before any recorder exists
    plain, redacted = tmp_path / "plain", tmp_path / "redacted"
    rec = g.recorder(plain, name="recorder")
    rec2 = g.recorder(
        redacted,
        "redact_topics:=[/pref/context, /pref/llm_calls, /odom]",  # /odom: refused, kept
        "exclude_topics:=[/clock]",
        name="recorder_redacting",
    )
    assert pub.wait(60) == 0, pub.text()
    for r in (rec, rec2):
        r.signal(signal.SIGINT)
        assert r.wait(20) == 0, r.text()
    summary = pub.json_lines()[-1]
    assert summary["counts"] == {t: 300 for t in STREAMS}

    # rosbags: every message, in order, with the offered QoS
    with Reader(plain) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        qos = {c.topic: c.ext.offered_qos_profiles for c in reader.connections}
    for topic in STREAMS:
        assert counts[topic] == 300, (topic, counts)
    assert counts["/pref/policy"] == 3 and counts["/pref/context"] == 1
    assert _seqs(plain, "/stretch/task_state") == list(range(300))
    assert _seqs(plain, "/pref/policy") == [0, 1, 2]
    assert qos["/pref/policy"][0].durability == QosDurability.TRANSIENT_LOCAL
    assert qos["/stretch/task_state"][0].durability == QosDurability.VOLATILE
    assert qos["/clock"][0].reliability == QosReliability.BEST_EFFORT
    assert qos["/odom"][0].reliability == QosReliability.BEST_EFFORT
    best_effort = ("/clock", "/odom")
    assert all(
        q[0].reliability == QosReliability.RELIABLE for t, q in qos.items() if t not in best_effort
    )

    # the mcap library's ROS 2 decoder: ros2 profile, ros2msg schemas, cdr
    with (plain / "plain.mcap").open("rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        summary_ = reader.get_summary()
        assert {s.encoding for s in summary_.schemas.values()} == {"ros2msg"}
        assert {c.message_encoding for c in summary_.channels.values()} == {"cdr"}
        odom = [m for _, _, _, m in reader.iter_decoded_messages(topics=["/odom"])]
        assert len(odom) == 300
        assert odom[5].pose.pose.position.x == pytest.approx(0.05)
        joints = [m for *_, m in reader.iter_decoded_messages(topics=["/stretch/joint_states"])]
        assert list(joints[0].name) == ["joint_lift", "joint_arm_l0"]

    # the redacting recorder: same counts, /clock left out, no clinical text, valid JSON
    with open_bag(redacted) as b:
        assert "/clock" not in b.topics
        assert b.topics["/stretch/task_state"].count == 300
        ((_, context),) = b.payloads("/pref/context")
        assert context["user_id"] == "P07" and context["request_id"] == "req-7"
        assert context["background"]["diagnosis"] == "[redacted]"
        assert context["background"]["age"] is None
        assert context["feedback"][0] == {"text": "[redacted]", "phase": "approach_user"}
        assert all(m.payload["pad"] == "[redacted]" for m in b.json_messages("/pref/llm_calls"))
        raw = b"".join(m.data for m in b.messages())
    assert b"spinal" not in raw and b"startles" not in raw and b"too fast" not in raw
    with open_bag(plain) as b:
        ((_, context),) = b.payloads("/pref/context")
        assert context["background"]["diagnosis"] == "C4 spinal cord injury"
    # the invalid parameter entry was reported (on /pref/errors and in the log) and skipped
    assert "redact_topics: /odom is not a JSON topic" in rec2.text()
    with open_bag(redacted) as b:
        assert b.topics["/odom"].count == 300


def test_sigint_sigterm_complete_and_sigkill_recovered(graph_factory, tmp_path: Path) -> None:
    """Three recorders on one stream: SIGINT and SIGTERM after it leave complete bags with
    every message; SIGKILL in the middle leaves a bag that `bag recover` makes readable,
    losing at most the last flush interval."""
    g = graph_factory(82)
    by_int, by_term, killed = tmp_path / "int", tmp_path / "term", tmp_path / "killed"
    rec_int = g.recorder(by_int, name="rec_int")
    rec_term = g.recorder(by_term, name="rec_term")
    rec_kill = g.recorder(killed, name="rec_kill")  # flush_interval_s 0.25
    rate = 250
    pub = g.publisher(
        *("--count", "1000", "--rate", str(rate), "--subscribers", "3"),
        *("--topics", "/stretch/task_state,/odom"),
    )
    pub.wait_for("streaming")
    started = pub.json_lines()[0]["streaming"]
    time.sleep(2.0)
    rec_kill.signal(signal.SIGKILL)
    killed_at = time.time()
    rec_kill.wait(10)
    assert pub.wait(60) == 0, pub.text()
    rec_int.signal(signal.SIGINT)
    rec_term.signal(signal.SIGTERM)
    for rec, bag in ((rec_int, by_int), (rec_term, by_term)):
        assert rec.wait(20) == 0, rec.text()
        assert (bag / "metadata.yaml").is_file()
        with Reader(bag) as reader:
            counts = {c.topic: c.msgcount for c in reader.connections}
            assert reader.message_count == sum(counts.values())
        assert counts["/stretch/task_state"] == 1000 and counts["/odom"] == 1000
        assert counts["/pref/policy"] == 2

    assert not (killed / "metadata.yaml").exists()
    with pytest.raises(Exception):  # noqa: B017 - rosbags' own error for a footless bag
        Reader(killed).open()
    proc = run_cli("bag", "recover", str(killed), "--json")
    assert proc.returncode == 0, proc.stderr
    report = json.loads(proc.stdout)
    assert not report["complete"]  # no footer; the unflushed chunk was only in memory
    seqs = _seqs(killed, "/stretch/task_state")
    sent = (killed_at - started) * rate
    assert seqs == list(range(len(seqs))), "the recovered messages are an unbroken prefix"
    # lost: at most one flush interval (0.25 s) of messages, plus scheduling slack
    assert len(seqs) >= sent - rate * (0.25 + 0.35), (len(seqs), sent)
    assert (killed / "killed.mcap.truncated").is_file()
    with Reader(killed) as reader:  # readable by rosbags again, QoS kept
        conn = next(c for c in reader.connections if c.topic == "/pref/policy")
        assert conn.ext.offered_qos_profiles[0].durability == QosDurability.TRANSIENT_LOCAL
    # recovering a complete bag again changes nothing
    again = run_cli("bag", "recover", str(killed))
    assert again.returncode == 0 and "complete" in again.stdout


def test_recover_api_on_a_truncated_copy(tmp_path: Path) -> None:
    """Cut a complete bag at every region of its file: recovery never fails, never invents."""
    from stretch_pref.bags.writer import BagWriter

    src = tmp_path / "src"
    with BagWriter(src, flush_interval_s=1e9) as w:
        w.add_topic("/stretch/task_state", "std_msgs/msg/String")
        from stretch_pref.bags.cdr import encode_string

        for i in range(3000):
            w.write("/stretch/task_state", i * 1000, encode_string(json.dumps({"seq": i})))
            if i % 500 == 499:
                w.flush()
    data = (src / "src.mcap").read_bytes()
    previous = -1
    for cut in (len(data) // 7, len(data) // 3, len(data) // 2, len(data) - 100):
        broken = tmp_path / f"cut{cut}"
        broken.mkdir()
        (broken / f"cut{cut}.mcap").write_bytes(data[:cut])
        result = recover(broken)
        with open_bag(broken) as b:
            seqs = [decode_string(m.data) for m in b.messages()]
        assert len(seqs) == result.messages and len(seqs) % 500 == 0 and len(seqs) >= previous
        previous = len(seqs)
