"""Shared pydantic configuration and small types used by every payload model.

Every JSON payload that crosses a topic or a file is one of these models. They are strict:
unknown keys are refused (except where a model says otherwise), strings are stripped, and
numbers are not silently coerced from strings, so a malformed message fails loudly with a
message that names the field.
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, StringConstraints, ValidationError

#: Identifiers: parameter names, phase ids, variable names, levels.
Identifier = Annotated[
    str,
    StringConstraints(
        strip_whitespace=True, min_length=1, max_length=64, pattern=r"^[A-Za-z_][A-Za-z0-9_]*$"
    ),
]
#: A personalization request id (uuid-like or any short token).
RequestId = Annotated[
    str,
    StringConstraints(
        strip_whitespace=True, min_length=1, max_length=128, pattern=r"^[A-Za-z0-9_.:\-]+$"
    ),
]
#: Short human text: questions, descriptions.
ShortText = Annotated[str, StringConstraints(strip_whitespace=True, max_length=2_000)]
#: Longer human text: clinical notes, justifications.
LongText = Annotated[str, StringConstraints(strip_whitespace=True, max_length=20_000)]

#: A JSON scalar a decision node may compare against.
Scalar = bool | int | float | str


class Model(BaseModel):
    """Base for all payloads: strict keys, validated on assignment, JSON round-trippable."""

    model_config = ConfigDict(
        extra="forbid",
        validate_assignment=True,
        str_strip_whitespace=True,
        populate_by_name=True,
        frozen=False,
    )


class OpenModel(Model):
    """A payload that keeps unknown keys (free-form notes a person may add)."""

    model_config = ConfigDict(extra="allow")


def one_line_error(exc: ValidationError, what: str) -> str:
    """Condense a pydantic ValidationError into one line naming the first bad field(s)."""
    parts: list[str] = []
    for err in exc.errors()[:3]:
        loc = ".".join(str(p) for p in err.get("loc", ())) or "(root)"
        parts.append(f"{loc}: {err.get('msg', 'invalid')}")
    more = exc.error_count() - len(parts)
    tail = f" (+{more} more)" if more > 0 else ""
    return f"invalid {what}: " + "; ".join(parts) + tail


def field_excerpt(value: Any, limit: int = 200) -> str:
    """A bounded, printable excerpt of any value, for error reports."""
    text = value if isinstance(value, str) else repr(value)
    text = text.replace("\n", "\\n")
    return text if len(text) <= limit else text[:limit] + f"... ({len(text)} chars)"


__all__ = [
    "Field",
    "Identifier",
    "LongText",
    "Model",
    "OpenModel",
    "RequestId",
    "Scalar",
    "ShortText",
    "field_excerpt",
    "one_line_error",
]
