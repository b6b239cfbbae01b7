"""The typed errors an LLM call ends with (no litellm import here, so callers stay light).

A call either returns a validated reply or raises exactly one ``LLMCallError`` subclass
after its bounded retries and re-asks (the pattern of instructor's retry/reask: keep the
attempts, hand back one error that says what happened). Messages are one line and
redacted: they never hold an API key.
"""

from __future__ import annotations


class LLMCallError(Exception):
    """An LLM call that produced no usable reply.

    ``fatal`` errors (wrong credentials, unknown model, a replay that lacks a call) would
    fail every candidate the same way, so the pipeline stops the run instead of trying the
    others.
    """

    fatal = False
    outcome = "error"

    def __init__(
        self,
        reason: str,
        *,
        step: str = "",
        model: str = "",
        phase: str | None = None,
        candidate: int | None = None,
        attempts: int = 0,
    ) -> None:
        self.reason = " ".join(reason.split())
        self.step, self.model, self.phase, self.candidate = step, model, phase, candidate
        self.attempts = attempts
        super().__init__(self._line())

    def _line(self) -> str:
        where = []
        if self.phase:
            where.append(f"phase {self.phase}")
        if self.candidate is not None:
            where.append(f"candidate {self.candidate}")
        at = f" ({', '.join(where)})" if where else ""
        tries = f" after {self.attempts} attempt(s)" if self.attempts else ""
        step = f"{self.step} call" if self.step else "LLM call"
        return f"{step}{at} to {self.model or 'the model'} failed{tries}: {self.reason}"


class LLMReplyInvalid(LLMCallError):
    """Every reply, re-asks included, failed to parse or validate."""

    outcome = "invalid"


class LLMUnavailable(LLMCallError):
    """Timeouts, rate limits or server errors outlasted the retries."""


class LLMTimeout(LLMUnavailable):
    outcome = "timeout"


class LLMRateLimited(LLMUnavailable):
    outcome = "rate_limited"


class LLMConfigError(LLMCallError):
    """The request cannot succeed as configured: credentials, model name, permissions."""

    fatal = True


class ReplayMissing(LLMCallError):
    """Replaying a trace, a call was asked for that the trace does not hold."""

    fatal = True
