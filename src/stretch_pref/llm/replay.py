"""Record and replay LLM calls: the same trace in gives the same policy out.

A call is keyed by a hash of (step, model, messages), so a replayed run must send exactly
the prompts the recorded one sent; any difference (another context, another prompt
version, another model) is a missing call, which is an error and never a new call.
Identical keys (the same prompt asked twice) are served in recorded order.
"""

from __future__ import annotations

import hashlib
import json
from collections import defaultdict, deque
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from stretch_pref.contracts import LLMCallTrace, one_line_error
from stretch_pref.errors import InputError
from stretch_pref.llm.errors import ReplayMissing

#: Outcomes whose response text is a real reply worth replaying (invalid ones too: the
#: re-ask that followed is part of the recorded conversation).
REPLAYABLE = ("ok", "invalid", "replayed")
MAX_TRACE_BYTES = 200 * 1024 * 1024


def call_key(step: str, model: str, messages: Sequence[Mapping[str, Any]]) -> str:
    """The replay key of one call: sha256 of the canonical JSON of step, model, messages."""
    body = {
        "step": step,
        "model": model,
        "messages": [{"role": m["role"], "content": m["content"]} for m in messages],
    }
    canon = json.dumps(body, sort_keys=True, separators=(",", ":"), ensure_ascii=False)
    return hashlib.sha256(canon.encode("utf-8")).hexdigest()


def read_traces(path: str | Path) -> list[LLMCallTrace]:
    """LLMCallTrace records from a JSONL file; a bad line is an InputError naming it."""
    p = Path(path)
    try:
        if p.stat().st_size > MAX_TRACE_BYTES:
            raise InputError(f"{p}: trace file is larger than {MAX_TRACE_BYTES} bytes")
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError as exc:
        raise InputError(f"{p}: no such trace file") from exc
    except UnicodeDecodeError as exc:
        raise InputError(f"{p}: trace file is not UTF-8") from exc
    except OSError as exc:
        raise InputError(f"{p}: cannot read trace file ({exc.strerror})") from exc
    out = []
    for n, line in enumerate(text.splitlines(), 1):
        if not line.strip():
            continue
        try:
            out.append(LLMCallTrace.model_validate_json(line))
        except ValidationError as exc:
            raise InputError(f"{p}:{n}: {one_line_error(exc, 'LLM call trace')}") from exc
    return out


def write_traces(path: str | Path, traces: Iterable[LLMCallTrace]) -> None:
    """Write traces as JSONL (one record a line, UTF-8)."""
    with Path(path).open("w", encoding="utf-8") as fh:
        for t in traces:
            fh.write(t.model_dump_json() + "\n")


class ReplayStore:
    """Recorded replies by call key, consumed in order."""

    def __init__(self, traces: Iterable[LLMCallTrace]) -> None:
        self._by_key: dict[str, deque[LLMCallTrace]] = defaultdict(deque)
        self.recorded = 0
        for t in traces:
            if t.outcome in REPLAYABLE and t.key:
                self._by_key[t.key].append(t)
                self.recorded += 1
        self.served = 0
        kept = [t for q in self._by_key.values() for t in q]
        self.request_ids = sorted({t.request_id for t in kept})
        #: The model each step was recorded with (a replay with no --model uses these).
        self.models: dict[str, list[str]] = {}
        for t in kept:
            models = self.models.setdefault(t.step, [])
            if t.model not in models:
                models.append(t.model)

    @classmethod
    def from_file(cls, path: str | Path) -> ReplayStore:
        store = cls(read_traces(path))
        if not store.recorded:
            raise InputError(f"{path}: trace file holds no replayable LLM call")
        return store

    def take(
        self, key: str, *, step: str, model: str, phase: str | None, candidate: int | None
    ) -> LLMCallTrace:
        """The next recorded call with this key, or ReplayMissing."""
        queue = self._by_key.get(key)
        if not queue:
            raise ReplayMissing(
                f"the trace has no recorded call with key {key[:12]} (the prompt, model or "
                "context differs from the recorded run)",
                step=step,
                model=model,
                phase=phase,
                candidate=candidate,
            )
        self.served += 1
        return queue.popleft()

    @property
    def unused(self) -> int:
        return sum(len(q) for q in self._by_key.values())
