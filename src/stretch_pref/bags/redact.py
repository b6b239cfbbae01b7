"""Redacting the clinical text of JSON payloads before they reach a bag.

Background, feedback, occupational profiles, beliefs and LLM prompts hold health
information. A redacted payload stays valid JSON of the same shape: every string is
replaced by ``[redacted]`` except those under structural keys (ids, phases, parameters,
levels, variables, models, token counts...), so ``bag info`` and the replay tools still
work on it. Numbers stay, except personal ones (age) which become null.
"""

from __future__ import annotations

import json
from typing import Any

REDACTED = "[redacted]"

#: Keys whose values are structure, not clinical text: kept verbatim, with what is below them.
KEEP_KEYS = frozenset(
    {
        "request_id",
        "user_id",
        "candidate",
        "phase",
        "parameter",
        "level",
        "levels",
        "default",
        "then",
        "variable",
        "op",
        "value",
        "domain",
        "domains",
        "source",
        "id",
        "utterance_id",
        "backend",
        "model",
        "step",
        "attempt",
        "outcome",
        "key",
        "role",
        "node",
        "kind",
        "stamp",
        "seq",
        "policy_id",
        "status",
        "state",
        "reason",
        "started_at",
        "latency_s",
        "prompt_tokens",
        "completion_tokens",
    }
)
#: Numbers that are personal data themselves.
PERSONAL_NUMBERS = frozenset({"age"})


def redact_value(value: Any, key: str | None = None) -> Any:
    """``value`` with its free text replaced (``key`` is the key it sits under)."""
    if key in KEEP_KEYS:
        return value
    if key in PERSONAL_NUMBERS:
        return None
    if isinstance(value, str):
        return REDACTED
    if isinstance(value, dict):
        return {k: redact_value(v, k) for k, v in value.items()}
    if isinstance(value, list):
        return [redact_value(v, key) for v in value]
    return value


def redact_json(text: str) -> str:
    """A JSON payload's text with its clinical text redacted (still valid JSON).

    Text that is not JSON at all is replaced whole: it may hold the same information.
    """
    try:
        return json.dumps(redact_value(json.loads(text)), ensure_ascii=False, separators=(",", ":"))
    except (ValueError, RecursionError):
        return json.dumps({"_redacted": f"unparseable message of {len(text)} characters"})


__all__ = ["KEEP_KEYS", "PERSONAL_NUMBERS", "REDACTED", "redact_json", "redact_value"]
