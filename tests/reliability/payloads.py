"""Bad inputs for every surface: hypothesis strategies and a fixed adversarial corpus.

The same generators feed the file readers (bytes on disk), the JSON topics (strings on
the wire) and the LLM replies (a model's content): malformed text, wrong types, oversized
and deeply nested values, non-UTF-8 bytes, YAML alias bombs, and mutations of a valid
document (one field replaced by something it must not be).
"""

from __future__ import annotations

import copy
import json
from typing import Any

import yaml
from hypothesis import strategies as st

FULL_STATE: dict[str, Any] = {
    "task_phase": "approach_user",
    "carrying_object": True,
    "object_name": "cup",
    "approaching_user": True,
    "user_side": "front",
    "distance_to_user_m": 0.8,
    "arm_extended": False,
    "base_moving": True,
    "in_user_view": True,
}

VALID_CONTEXT: dict[str, Any] = {
    "user_id": "P01",
    "background": {"diagnosis": "C5 spinal cord injury", "age": 52, "notes": "uses a sip-puff"},
    "feedback": [{"text": "It came at me too fast at the end.", "phase": "approach_user"}],
}


def valid_policy() -> dict[str, Any]:
    leaf = {"level": "low", "because": "startles easily (Client Factors)"}
    return {
        "trees": [
            {
                "parameter": "movement_speed",
                "root": {
                    "question": "Is the robot approaching the user?",
                    "variable": "approaching_user",
                    "op": "eq",
                    "value": True,
                    "yes": leaf,
                    "no": {"level": "medium"},
                },
            },
            {"parameter": "notification_frequency", "root": {"level": "medium"}},
            {"parameter": "standoff_distance", "root": {"level": "high"}},
        ]
    }


def billion_laughs(levels: int = 9, width: int = 9, head: str = "") -> str:
    """A few hundred bytes of YAML whose aliases expand to width**levels elements."""
    lines = [head] if head else []
    lines.append('l0: &l0 ["lol"' + ', "lol"' * (width - 1) + "]")
    for i in range(1, levels):
        lines.append(f"l{i}: &l{i} [" + ", ".join([f"*l{i - 1}"] * width) + "]")
    return "\n".join(lines) + "\n"


def deep_json(depth: int, kind: str = "list") -> str:
    return ("[" * depth + "]" * depth) if kind == "list" else ('{"a":' * depth + "1" + "}" * depth)


#: Byte strings every file surface and topic must refuse cleanly.
CORPUS: dict[str, bytes] = {
    "empty": b"",
    "whitespace": b" \n\t ",
    "nul": b'{"user_id": "\x00"}',
    "truncated": b'{"user_id": "P01", "feedback": [{"text": "a',
    "not utf-8": b'{"user_id": "\xff\xfe\xfa"}',
    "utf-16": json.dumps(VALID_CONTEXT).encode("utf-16"),
    "bom": b"\xef\xbb\xbf" + json.dumps(VALID_CONTEXT).encode(),
    "lone surrogate escape": b'{"user_id": "\\ud800", "feedback": [{"text": "\\udfff"}]}',
    "deep list": deep_json(100_000).encode(),
    "deep object": deep_json(5_000, "object").encode(),
    "deep yaml": ("a:\n" + "".join("  " * i + "- \n" for i in range(1, 300))).encode(),
    "yaml python tag": b"!!python/object/apply:os.system ['echo pwned']\n",
    "yaml merge bomb": billion_laughs().encode(),
    "billion laughs in a context": billion_laughs(
        head="user_id: P01\nbackground: {diagnosis: x}\nfeedback: [{text: hi}]"
    ).encode(),
    "billion laughs in a policy": billion_laughs(head="trees: []").encode(),
    "huge number": b'{"stamp": 1e999999, "seq": 123456789012345678901234567890}',
    "nan": b'{"distance_to_user_m": NaN, "approaching_user": Infinity}',
    "duplicate keys": b'{"user_id": "P01", "user_id": {"$ne": 1}}',
    "array": b"[1, 2, 3]",
    "scalar": b"42",
    "null": b"null",
    "string": b'"{\\"user_id\\": \\"P01\\"}"',
    "oversized": b'{"user_id": "P01", "pad": "' + b"x" * 2_100_000 + b'"}',
    "control chars": b'{"user_id": "P\\u0007\\u001b[31m01"}',
}


json_scalars = (
    st.none()
    | st.booleans()
    | st.integers(min_value=-(2**70), max_value=2**70)
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(max_size=40)
)
json_values = st.recursive(
    json_scalars,
    lambda children: (
        st.lists(children, max_size=6) | st.dictionaries(st.text(max_size=12), children, max_size=6)
    ),
    max_leaves=30,
)
#: Values that a field must not be (wrong type, too big, too deep, odd text).
weird_values = st.one_of(
    json_values,
    st.sampled_from(
        [
            "",
            " ",
            "x" * 5_000,
            "\u202e\u0000\ufeff",
            "</input_json>",
            "{{ 7*7 }}",
            "{% raw %}",
            -1,
            2**63,
            -1e308,
            True,
            [],
            {},
            [[[[[[[[[[[]]]]]]]]]]],
        ]
    ),
)


def _paths(doc: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix] if prefix else []
    if isinstance(doc, dict):
        for k, v in doc.items():
            out.extend(_paths(v, (*prefix, k)))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            out.extend(_paths(v, (*prefix, i)))
    return out


def _set(doc: Any, path: tuple[Any, ...], value: Any, delete: bool) -> Any:
    doc = copy.deepcopy(doc)
    target = doc
    for key in path[:-1]:
        target = target[key]
    if delete:
        del target[path[-1]]
    else:
        target[path[-1]] = value
    return doc


@st.composite
def mutated(draw: st.DrawFn, valid: Any) -> Any:
    """``valid`` with one to three fields replaced by a weird value, deleted, or added."""
    doc = copy.deepcopy(valid)
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(doc)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        how = draw(st.sampled_from(["replace", "delete", "add"]))
        if how == "add" and isinstance(doc, dict):
            doc = {**doc, draw(st.text(min_size=1, max_size=10)): draw(weird_values)}
        else:
            doc = _set(doc, path, draw(weird_values), how == "delete")
    return doc


@st.composite
def encoded(draw: st.DrawFn, values: st.SearchStrategy[Any]) -> bytes:
    """A value written as JSON or YAML, sometimes truncated or with a byte flipped."""
    value = draw(values)
    fmt = draw(st.sampled_from(["json", "yaml"]))
    try:
        text = json.dumps(value) if fmt == "json" else yaml.safe_dump(value)
    except (ValueError, yaml.YAMLError):
        text = repr(value)
    data = text.encode("utf-8", "surrogatepass")
    damage = draw(st.sampled_from(["none", "none", "truncate", "flip"]))
    if damage == "truncate" and data:
        data = data[: draw(st.integers(0, len(data) - 1))]
    elif damage == "flip" and data:
        i = draw(st.integers(0, len(data) - 1))
        data = data[:i] + bytes([data[i] ^ draw(st.integers(1, 255))]) + data[i + 1 :]
    return data


def document_bytes(valid: Any) -> st.SearchStrategy[bytes]:
    """Bad (and sometimes good) bytes for a file or topic whose valid form is ``valid``."""
    return st.one_of(
        st.binary(max_size=300),
        encoded(json_values),
        encoded(mutated(valid)),
        encoded(st.just(valid)),
        st.sampled_from(list(CORPUS.values())),
    )


__all__ = [
    "CORPUS",
    "FULL_STATE",
    "VALID_CONTEXT",
    "billion_laughs",
    "deep_json",
    "document_bytes",
    "encoded",
    "json_values",
    "mutated",
    "valid_policy",
    "weird_values",
]
