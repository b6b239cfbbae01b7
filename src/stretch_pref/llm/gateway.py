"""The one door to every model: litellm.acompletion with structured output, retries,
re-asks, a concurrency limit and a trace of every call.

Every backend goes through it the same way: a network model ("gemini/gemini-2.5-flash"),
a local OpenAI-compatible server (``api_base``), the in-process GGUF model ("local/..."),
and the offline reasoner ("offline/otpf-rules", a litellm custom provider that is not an
LLM). Only replay skips litellm: it serves recorded replies by call key, and they are
parsed and validated exactly like live ones.

litellm (about 2 s to import) comes through ``stretch_pref.llm.lite``, which sets its
offline switches first so importing it opens no network connection.
"""

from __future__ import annotations

import asyncio
import json
import logging
import random
import re
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, TypeVar

from pydantic import BaseModel, ValidationError

from stretch_pref.contracts import ChatMessage, LLMCallTrace, one_line_error
from stretch_pref.contracts.base import field_excerpt
from stretch_pref.llm.errors import (
    LLMCallError,
    LLMConfigError,
    LLMRateLimited,
    LLMReplyInvalid,
    LLMTimeout,
    LLMUnavailable,
    ReplayMissing,
)
from stretch_pref.llm.limiter import PriorityLimiter
from stretch_pref.llm.lite import litellm
from stretch_pref.llm.redact import redact, secret_values
from stretch_pref.llm.replay import ReplayStore, call_key

log = logging.getLogger(__name__)

T = TypeVar("T", bound=BaseModel)
Messages = list[dict[str, str]]
TraceSink = Callable[[LLMCallTrace], None]

OFFLINE_MODEL = "offline/otpf-rules"
MAX_TRACE_TEXT = 400_000
MAX_ERROR_IN_REASK = 2_000


@dataclass(frozen=True)
class ModelSpec:
    """Which model to call and how: a litellm model string plus transport settings."""

    model: str = OFFLINE_MODEL
    api_base: str | None = None
    timeout_s: float = 120.0
    temperature: float | None = None
    seed: int | None = None
    max_tokens: int | None = None

    @property
    def backend(self) -> str:
        """offline (not an LLM), local (in-process GGUF) or litellm (any other model)."""
        prefix = self.model.split("/", 1)[0]
        return prefix if prefix in ("offline", "local") else "litellm"


@dataclass(frozen=True)
class RetryPolicy:
    """Bounded persistence: transport retries with backoff, and re-asks on bad replies."""

    max_retries: int = 3
    max_reasks: int = 2
    backoff_s: float = 0.5
    backoff_max_s: float = 8.0


@dataclass
class GatewayStats:
    """What the gateway sent: calls (attempts that reached a backend) and tokens."""

    calls: int = 0
    prompt_tokens: int = 0
    completion_tokens: int = 0
    by_outcome: dict[str, int] = field(default_factory=dict)
    backends: set[str] = field(default_factory=set)
    models: set[str] = field(default_factory=set)


class ReplyError(ValueError):
    """A reply that is not the JSON the step asked for (the text goes back as a re-ask)."""


_FENCE = re.compile(r"^\s*```(?:json|JSON)?\s*\n(.*?)\n\s*```\s*$", re.DOTALL)


def parse_reply(content: str | None, output: type[T]) -> T:
    """The reply as ``output``; JSON in a code fence or with prose around it is accepted."""
    if content is None or not content.strip():
        raise ReplyError("the reply is empty; send the JSON object")
    text = content.strip()
    fenced = _FENCE.match(text)
    if fenced:
        text = fenced.group(1)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        start, end = text.find("{"), text.rfind("}")
        data = None
        if 0 <= start < end:
            try:
                data = json.loads(text[start : end + 1])
            except json.JSONDecodeError:
                data = None
        if data is None:
            raise ReplyError(
                f"the reply is not JSON ({exc.msg} at character {exc.pos}); it began "
                f"{field_excerpt(content, 120)}"
            ) from exc
    try:
        return output.model_validate(data)
    except ValidationError as exc:
        raise ReplyError(one_line_error(exc, output.__name__)) from exc


def reask_message(error: str) -> str:
    """The user message that sends a validation error back to the model."""
    return (
        "Your previous reply could not be used: "
        + error[:MAX_ERROR_IN_REASK]
        + "\nReply again with only the corrected JSON object for the same inputs, matching the "
        "required schema. No prose, no code fence."
    )


def _classify(exc: BaseException) -> tuple[type[LLMCallError], bool, str]:
    """(error type, retryable, trace outcome) of a transport exception."""
    if isinstance(exc, asyncio.TimeoutError | litellm.Timeout):
        return LLMTimeout, True, "timeout"
    if isinstance(exc, litellm.RateLimitError):
        return LLMRateLimited, True, "rate_limited"
    if isinstance(
        exc, litellm.AuthenticationError | litellm.PermissionDeniedError | litellm.NotFoundError
    ):
        return LLMConfigError, False, "error"
    if isinstance(exc, litellm.BadRequestError | litellm.UnprocessableEntityError):
        return LLMCallError, False, "error"
    status = getattr(exc, "status_code", None)
    if isinstance(
        exc,
        litellm.InternalServerError
        | litellm.ServiceUnavailableError
        | litellm.BadGatewayError
        | litellm.APIConnectionError,
    ) or (isinstance(status, int) and status >= 500):
        return LLMUnavailable, True, "error"
    return LLMCallError, False, "error"


def _retry_after(exc: BaseException) -> float | None:
    response = getattr(exc, "response", None)
    headers = getattr(response, "headers", None)
    if not headers:
        return None
    try:
        return float(headers.get("retry-after"))
    except (TypeError, ValueError):
        return None


class Gateway:
    """Calls models for the pipeline: one ``complete`` per step call, traced attempt by attempt.

    ``max_concurrency`` bounds the calls in flight across all candidates; waiting calls are
    served lowest ``priority`` (candidate index) first. ``on_trace`` receives every
    LLMCallTrace as it happens (a node publishes them on /pref/llm_calls); ``traces`` keeps
    the newest ``max_kept_traces`` of them.
    """

    def __init__(
        self,
        *,
        max_concurrency: int = 16,
        retry: RetryPolicy | None = None,
        on_trace: TraceSink | None = None,
        replay: ReplayStore | None = None,
        sleep: Callable[[float], Any] = asyncio.sleep,
        jitter_seed: int | None = None,
        max_kept_traces: int = 50_000,
    ) -> None:
        self.max_kept_traces = max_kept_traces
        self.limiter = PriorityLimiter(max_concurrency)
        self.retry = retry or RetryPolicy()
        self.on_trace = on_trace
        self.replay = replay
        self.traces: list[LLMCallTrace] = []
        self.stats = GatewayStats()
        self._sleep = sleep
        self._rng = random.Random(jitter_seed)

    async def complete(
        self,
        spec: ModelSpec,
        output: type[T],
        messages: Sequence[dict[str, str]],
        *,
        request_id: str,
        step: str,
        phase: str | None = None,
        candidate: int | None = None,
        validate: Callable[[T], None] | None = None,
        schema: type[BaseModel] | None = None,
    ) -> T:
        """A validated ``output`` for ``messages``, or one LLMCallError after bounded tries.

        ``validate`` adds semantic checks (a level that exists, a variable that exists); a
        ValueError from it is re-asked like a schema error. ``schema`` is what the model is
        asked for as ``response_format`` when it should be stricter than ``output`` (the
        reply is always parsed as ``output``).
        """
        convo: Messages = [{"role": m["role"], "content": m["content"]} for m in messages]
        where = {"step": step, "model": spec.model, "phase": phase, "candidate": candidate}
        attempt = retries = reasks = 0
        while True:
            attempt += 1
            key = call_key(step, spec.model, convo)
            started, t0 = time.time(), time.perf_counter()
            trace = {
                "request_id": request_id,
                "step": step,
                "phase": phase,
                "candidate": candidate,
                "attempt": attempt,
                "model": spec.model,
                "messages": convo,
                "started_at": started,
                "key": key,
            }
            sent: list[float] = []  # when the call left the queue: latency excludes waiting
            try:
                content, usage, backend = await self._send(
                    spec, schema or output, convo, key, where, sent
                )
            except asyncio.CancelledError:
                t0 = sent[0] if sent else t0
                # Cancelled in flight (early stop) is recorded; a call still queued never was sent.
                if sent:
                    self._trace(
                        trace,
                        backend=spec.backend,
                        t0=t0,
                        outcome="cancelled",
                        error="the answer was already fixed (early stop)",
                    )
                raise
            except ReplayMissing as exc:
                self._trace(trace, backend="replay", t0=t0, outcome="error", error=exc.reason)
                raise
            except Exception as exc:
                t0 = sent[0] if sent else t0
                kind, retryable, outcome = _classify(exc)
                reason = redact(f"{type(exc).__name__}: {exc}".splitlines()[0])[:500]
                self._trace(trace, backend=spec.backend, t0=t0, outcome=outcome, error=reason)
                if retryable and retries < self.retry.max_retries:
                    retries += 1
                    await self._sleep(self._backoff(retries, exc))
                    continue
                raise kind(reason, attempts=attempt, **where) from None
            t0 = sent[0] if sent else t0
            outcome = "replayed" if backend == "replay" else "ok"
            if content:  # a model (or provider) echoing a key must not put it in a belief,
                content = redact(content)  # a tree's because, a bag: parse what is traced
            try:
                result = parse_reply(content, output)
                if validate is not None:
                    validate(result)
            except ValueError as exc:
                error = redact(" ".join(str(exc).split()))
                self._trace(
                    trace,
                    backend=backend,
                    t0=t0,
                    outcome="invalid",
                    error=error[:1_900],
                    response=content,
                    usage=usage,
                )
                if reasks < self.retry.max_reasks:
                    reasks += 1
                    convo = [
                        *convo,
                        {"role": "assistant", "content": content or ""},
                        {"role": "user", "content": reask_message(error)},
                    ]
                    continue
                raise LLMReplyInvalid(error, attempts=attempt, **where) from None
            self._trace(
                trace, backend=backend, t0=t0, outcome=outcome, response=content, usage=usage
            )
            return result

    async def _send(
        self,
        spec: ModelSpec,
        output: type[BaseModel],
        convo: Messages,
        key: str,
        where: dict[str, Any],
        sent: list[float],
    ) -> tuple[str | None, tuple[int, int], str]:
        if self.replay is not None:
            rec = self.replay.take(key, **where)
            self.stats.calls += 1
            return rec.response, (rec.prompt_tokens, rec.completion_tokens), "replay"
        async with self.limiter.slot(where["candidate"] or 0):
            sent.append(time.perf_counter())
            kwargs: dict[str, Any] = {
                "model": spec.model,
                "messages": convo,
                "response_format": output,
                "timeout": spec.timeout_s,
                "num_retries": 0,
                "drop_params": True,
            }
            for name in ("api_base", "temperature", "seed", "max_tokens"):
                value = getattr(spec, name)
                if value is not None:
                    kwargs[name] = value
            self.stats.calls += 1
            response = await asyncio.wait_for(litellm.acompletion(**kwargs), timeout=spec.timeout_s)
        choice = response.choices[0]
        message = getattr(choice, "message", None)
        content = getattr(message, "content", None)
        refusal = getattr(message, "refusal", None)
        if not content and refusal:
            content = str(refusal)
        usage = getattr(response, "usage", None)
        tokens = (
            int(getattr(usage, "prompt_tokens", 0) or 0),
            int(getattr(usage, "completion_tokens", 0) or 0),
        )
        return content, tokens, spec.backend

    def _backoff(self, retry: int, exc: BaseException) -> float:
        hinted = _retry_after(exc)
        base = min(self.retry.backoff_max_s, self.retry.backoff_s * 2 ** (retry - 1))
        delay = base * (0.5 + self._rng.random() / 2)
        return min(self.retry.backoff_max_s, max(delay, hinted or 0.0))

    def _trace(
        self,
        fields: dict[str, Any],
        *,
        backend: str,
        t0: float,
        outcome: str,
        error: str = "",
        response: str | None = None,
        usage: tuple[int, int] = (0, 0),
    ) -> None:
        secrets = secret_values()
        messages = [
            ChatMessage(role=m["role"], content=redact(m["content"], secrets)[:MAX_TRACE_TEXT])  # type: ignore[arg-type]
            for m in fields["messages"]
        ]
        record = LLMCallTrace(
            **{**fields, "messages": messages},
            backend=backend,
            response=redact(response or "", secrets)[:MAX_TRACE_TEXT],
            latency_s=max(0.0, time.perf_counter() - t0),
            prompt_tokens=usage[0],
            completion_tokens=usage[1],
            outcome=outcome,  # type: ignore[arg-type]
            error=redact(error, secrets)[:1_900],
        )
        self.traces.append(record)
        if len(self.traces) > self.max_kept_traces:  # a long-lived node: keep the newest
            del self.traces[: len(self.traces) - self.max_kept_traces * 9 // 10]
        st = self.stats
        st.prompt_tokens += usage[0]
        st.completion_tokens += usage[1]
        st.by_outcome[outcome] = st.by_outcome.get(outcome, 0) + 1
        st.backends.add(backend)
        st.models.add(fields["model"])
        if self.on_trace is not None:
            try:
                self.on_trace(record)
            except Exception:  # a sink that fails must not fail the personalization
                log.exception("LLM trace sink failed")
