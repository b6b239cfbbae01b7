"""std_msgs/msg/String in CDR, by hand: the JSON topics' bytes without a typestore.

Every JSON payload of the graph travels as a String, so info, plot, replay-policy and
redaction read and write thousands of them; a direct codec is exact and several times
faster than a generic deserializer. Other types go through rosbags' typestore.
"""

from __future__ import annotations

import struct

#: CDR encapsulation headers: little-endian (what every rmw here writes) and big-endian.
_CDR_LE = b"\x00\x01\x00\x00"
_CDR_BE = b"\x00\x00\x00\x00"


def decode_string(raw: bytes | memoryview) -> str:
    """The ``data`` field of a serialized std_msgs/String; ValueError if it is not one."""
    raw = bytes(raw)
    if len(raw) < 8:
        raise ValueError(f"{len(raw)} bytes: too short for a CDR String")
    header = raw[:4]
    if header == _CDR_LE:
        (length,) = struct.unpack_from("<I", raw, 4)
    elif header == _CDR_BE:
        (length,) = struct.unpack_from(">I", raw, 4)
    else:
        raise ValueError(f"unknown CDR encapsulation {header.hex()}")
    end = 8 + length
    if length == 0 or end > len(raw) or raw[end - 1] != 0:
        raise ValueError("CDR String length does not match the message")
    return raw[8 : end - 1].decode("utf-8")


def encode_string(text: str) -> bytes:
    """A std_msgs/String serialized as little-endian CDR, as rclpy would publish it."""
    body = text.encode("utf-8") + b"\x00"
    return _CDR_LE + struct.pack("<I", len(body)) + body  # rclpy adds no trailing padding


__all__ = ["decode_string", "encode_string"]
