"""Keep API keys out of traces and error messages.

Whatever leaves the gateway (a trace, an exception text, a log line) goes through
``redact``: it replaces the values of key-like environment variables, any key passed in
explicitly, and strings shaped like well-known provider keys. Cheap enough to run on every
trace; no dependency on litellm.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable

MASK = "[REDACTED]"
#: Environment variable names whose values are secrets (OPENAI_API_KEY, HF_TOKEN, ...).
_SECRET_NAME = re.compile(r"(KEY|TOKEN|SECRET|PASSWORD|CREDENTIAL)", re.IGNORECASE)
#: Shapes of provider keys, caught even when they come from nowhere we know of.
_KEY_SHAPES = re.compile(
    r"(sk-[A-Za-z0-9_\-]{12,}|AIza[0-9A-Za-z_\-]{20,}|xai-[A-Za-z0-9]{20,}|"
    r"gsk_[A-Za-z0-9]{20,}|hf_[A-Za-z0-9]{20,}|(?i:bearer)\s+[A-Za-z0-9._\-]{16,})"
)
_MIN_SECRET = 8


def secret_values(extra: Iterable[str | None] = ()) -> list[str]:
    """Secrets to mask: key-like environment values and the given ones, longest first."""
    found = {v for k, v in os.environ.items() if _SECRET_NAME.search(k) and len(v) >= _MIN_SECRET}
    found.update(v for v in extra if v and len(v) >= _MIN_SECRET)
    return sorted(found, key=len, reverse=True)


def redact(text: str, secrets: Iterable[str] | None = None) -> str:
    """``text`` with every secret and key-shaped string replaced by ``[REDACTED]``."""
    if not text:
        return text
    for value in secret_values() if secrets is None else secrets:
        if value in text:
            text = text.replace(value, MASK)
    return _KEY_SHAPES.sub(MASK, text)
