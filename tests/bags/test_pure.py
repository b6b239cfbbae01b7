"""The pure parts of stretch_pref.bags: CDR strings, redaction, QoS for playback, and that
the package never imports rclpy."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from hypothesis import given
from hypothesis import strategies as st
from rosbags.interfaces import QosDurability, QosReliability

from stretch_pref.bags.cdr import decode_string, encode_string
from stretch_pref.bags.qos import make_qos, playback_qos
from stretch_pref.bags.redact import REDACTED, redact_json


@given(st.text())
def test_cdr_string_round_trip(text: str) -> None:
    assert decode_string(encode_string(text)) == text


def test_cdr_rejects_what_is_not_a_string() -> None:
    for raw in (
        b"",
        b"\x00\x01\x00\x00\xff\xff\x00\x00abc",
        b"\x07\x07\x00\x00\x01\x00\x00\x00\x00",
    ):
        with pytest.raises(ValueError):
            decode_string(raw)


def test_redaction_keeps_structure_and_drops_text() -> None:
    ctx = {
        "request_id": "r1",
        "user_id": "P01",
        "background": {
            "diagnosis": "ALS",
            "age": 61,
            "hobby": "chess",
            "input_methods": ["eye gaze"],
        },
        "feedback": [{"text": "too close to my face", "phase": "place_object"}],
    }
    out = json.loads(redact_json(json.dumps(ctx)))
    assert out["request_id"] == "r1" and out["user_id"] == "P01"
    assert out["background"] == {
        "diagnosis": REDACTED,
        "age": None,
        "hobby": REDACTED,
        "input_methods": [REDACTED],
    }
    assert out["feedback"] == [{"text": REDACTED, "phase": "place_object"}]
    assert json.loads(redact_json("not json {")) == {
        "_redacted": "unparseable message of 10 characters"
    }
    assert "x" not in redact_json("[" * 5000 + "]" * 5000).replace("unparseable", "")


def test_playback_qos_restores_latching_and_reliability() -> None:
    latched = make_qos(durability=QosDurability.TRANSIENT_LOCAL)
    q = playback_qos([latched], message_count=3)
    assert q.durability == QosDurability.TRANSIENT_LOCAL and q.depth == 3
    q = playback_qos([make_qos(), make_qos(reliability=QosReliability.BEST_EFFORT)], 10)
    assert q.reliability == QosReliability.BEST_EFFORT and q.durability == QosDurability.VOLATILE
    assert playback_qos([], 5).reliability == QosReliability.RELIABLE


def test_bags_package_is_free_of_rclpy() -> None:
    code = (
        "import sys, stretch_pref.bags, stretch_pref.bags.playback, stretch_pref.bags.plot;"
        "print('rclpy' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
