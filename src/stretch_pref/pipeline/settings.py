"""Configuration of one personalization: models, candidates, limits, replay, sinks.

Plain data with no litellm import: the CLI and the ROS nodes build one from their
arguments or parameters and hand it to ``stretch_pref.pipeline.personalize``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from stretch_pref.contracts.policy import MAX_TREE_DEPTH

OFFLINE_MODEL = "offline/otpf-rules"
#: Candidates when neither the settings nor the context say (the paper's N).
DEFAULT_N = 10


@dataclass(frozen=True)
class ProgressEvent:
    """Something a progress display may show: a phase, a mapping, a judgement, a stop."""

    kind: str  # "phase", "mapping", "judge", "candidate", "early_stop"
    candidate: int | None = None
    phase: str | None = None
    index: int | None = None  # the phase's position, for "phase"
    count: int | None = None
    detail: str = ""


@dataclass
class Settings:
    """Everything ``run_personalization`` needs besides the context.

    ``model`` None means the built-in offline backend (not an LLM). ``judge_model`` None
    means the deterministic checker judges alone. ``n_candidates`` None takes the context's
    (else 10). ``candidate_window`` bounds how many
    candidates are in flight (None: all N at once, the fastest wall time; smaller saves
    calls when an early candidate is perfect). ``max_concurrency`` bounds LLM calls in
    flight across all candidates.
    """

    model: str | None = None
    judge_model: str | None = None
    api_base: str | None = None
    judge_api_base: str | None = None
    n_candidates: int | None = None  # None: the context's n_candidates, else DEFAULT_N
    candidate_window: int | None = None
    max_concurrency: int = 16
    early_stop: bool = True
    timeout_s: float = 120.0
    max_retries: int = 3
    max_reasks: int = 2
    backoff_s: float = 0.5
    temperature: float | None = None
    seed: int | None = None
    max_tokens: int | None = None
    max_depth: int = MAX_TREE_DEPTH
    request_id: str | None = None
    replay: str | Path | Any | None = None  # a trace path or a ReplayStore
    on_trace: Callable[[Any], None] | None = None  # receives every LLMCallTrace
    on_event: Callable[[ProgressEvent], None] | None = None
    prompts_dir: str | Path | None = None

    @property
    def reasoning_model(self) -> str:
        return self.model or OFFLINE_MODEL

    def validate(self) -> None:
        """Raise ValueError for settings no run can use."""
        if self.n_candidates is not None and not 1 <= self.n_candidates <= 1000:
            raise ValueError("the number of candidates must be between 1 and 1000")
        if self.candidate_window is not None and self.candidate_window < 1:
            raise ValueError("the candidate window must be at least 1")
        if self.max_concurrency < 1:
            raise ValueError("the concurrency limit must be at least 1")
        if self.timeout_s <= 0:
            raise ValueError("the timeout must be positive")
        if self.max_retries < 0 or self.max_reasks < 0:
            raise ValueError("retries and re-asks cannot be negative")
        if not 1 <= self.max_depth <= MAX_TREE_DEPTH:
            raise ValueError(f"max depth must be between 1 and {MAX_TREE_DEPTH}")
