"""LLM call traces (/pref/llm_calls) and error reports (/pref/errors)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from stretch_pref.contracts.base import Model, RequestId, ShortText

Step = Literal["profile", "belief", "mapping", "judge"]
Outcome = Literal["ok", "invalid", "error", "timeout", "rate_limited", "replayed", "cancelled"]


class ChatMessage(Model):
    role: Literal["system", "user", "assistant", "tool"]
    content: str = Field(max_length=400_000)


class LLMCallTrace(Model):
    """One LLM call, recorded so a run can be audited and replayed. Never holds API keys."""

    request_id: RequestId
    step: Step
    phase: str | None = None
    candidate: int | None = None
    attempt: int = Field(ge=1, default=1)
    backend: ShortText = Field(description="offline, local, litellm, replay, ...")
    model: ShortText
    messages: list[ChatMessage]
    response: str = Field(default="", max_length=400_000)
    latency_s: float = Field(ge=0)
    prompt_tokens: int = Field(ge=0, default=0)
    completion_tokens: int = Field(ge=0, default=0)
    outcome: Outcome
    error: ShortText = ""
    started_at: float = Field(ge=0, description="Unix time the call started.")
    key: str = Field(default="", description="Replay key: hash of model, step and messages.")


class ErrorReport(Model):
    """A rejected input and why, published on /pref/errors (the node keeps running)."""

    node: ShortText
    source: ShortText = Field(description="Topic, file, parameter or 'llm' the input came from.")
    kind: Literal[
        "invalid_input", "invalid_llm_reply", "llm_error", "internal", "timeout", "rejected"
    ]
    message: ShortText
    request_id: RequestId | None = None
    excerpt: ShortText = Field(default="", description="A bounded excerpt of the bad input.")
    stamp: float = Field(ge=0, default=0.0)


__all__ = ["ChatMessage", "ErrorReport", "LLMCallTrace", "Outcome", "Step"]
