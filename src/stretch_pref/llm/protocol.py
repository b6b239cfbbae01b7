"""How a step's inputs travel inside a prompt, so any backend reads the same text.

Every user prompt ends with the step's inputs as JSON between ``<input_json>`` tags. A real
LLM reads them as part of the prompt; the offline backend decodes them with
``decode_inputs``. The JSON is written with ``<``, ``>`` and ``&`` escaped, so feedback text
can never close the tag or forge a second block: whatever a person says stays data.
"""

from __future__ import annotations

import json
import re
from typing import Any

from stretch_pref.errors import InputError

OPEN, CLOSE = "<input_json>", "</input_json>"
_BLOCK = re.compile(re.escape(OPEN) + r"\n?(.*?)\n?" + re.escape(CLOSE), re.DOTALL)
STEPS = ("profile", "belief", "mapping", "judge")


def encode_inputs(inputs: dict[str, Any]) -> str:
    """The inputs as one tagged, escaped JSON block (``step`` must name the step)."""
    if inputs.get("step") not in STEPS:
        raise ValueError(f"inputs need a step among {STEPS}")
    text = json.dumps(inputs, ensure_ascii=True, sort_keys=False, indent=1)
    text = text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")
    return f"{OPEN}\n{text}\n{CLOSE}"


def decode_inputs(prompt: str) -> dict[str, Any]:
    """The inputs of the last tagged block in ``prompt``."""
    blocks = _BLOCK.findall(prompt)
    if not blocks:
        raise InputError("prompt has no <input_json> block")
    try:
        data = json.loads(blocks[-1])
    except json.JSONDecodeError as exc:
        raise InputError(f"prompt's <input_json> block is not JSON: {exc.msg}") from exc
    if not isinstance(data, dict) or data.get("step") not in STEPS:
        raise InputError("prompt's <input_json> block names no known step")
    return data
