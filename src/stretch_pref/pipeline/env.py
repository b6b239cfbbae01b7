"""Building a run's shared pieces from Settings: the gateway and the RunEnv of a request.

``stretch-pref personalize`` and the ROS nodes build them the same way, so a node's
reasoning, mapping and judging run the exact code path of the command line.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from stretch_pref.contracts import Context
from stretch_pref.errors import InputError
from stretch_pref.llm.gateway import Gateway, ModelSpec, RetryPolicy
from stretch_pref.pipeline.prompts import PromptSet
from stretch_pref.pipeline.runenv import RunEnv
from stretch_pref.pipeline.settings import Settings


def model_specs(settings: Settings) -> tuple[ModelSpec, ModelSpec | None]:
    """(reasoning and mapping model, judge model or None) from the settings."""
    common = {
        "timeout_s": settings.timeout_s,
        "temperature": settings.temperature,
        "seed": settings.seed,
        "max_tokens": settings.max_tokens,
    }
    reasoning = ModelSpec(model=settings.reasoning_model, api_base=settings.api_base, **common)
    judge = None
    if settings.judge_model:
        judge = ModelSpec(model=settings.judge_model, api_base=settings.judge_api_base, **common)
    return reasoning, judge


def make_gateway(
    settings: Settings, *, on_trace: Callable[[Any], None] | None = None, replay: Any = None
) -> Gateway:
    """A gateway with the settings' limits; registers the in-process providers it needs."""
    from stretch_pref.pipeline.personalize import ensure_provider

    reasoning, judge = model_specs(settings)
    if replay is None:
        ensure_provider(reasoning.model)
        if judge is not None:
            ensure_provider(judge.model, option="--judge-model")
    return Gateway(
        max_concurrency=settings.max_concurrency,
        retry=RetryPolicy(
            max_retries=settings.max_retries,
            max_reasks=settings.max_reasks,
            backoff_s=settings.backoff_s,
        ),
        on_trace=on_trace or settings.on_trace,
        replay=replay,
        jitter_seed=settings.seed,
    )


def make_env(context: Context, settings: Settings, gateway: Gateway) -> RunEnv:
    """The RunEnv of one request (its id must be set on the context)."""
    if context.request_id is None:
        raise InputError("a request needs a request_id")
    reasoning, judge = model_specs(settings)
    try:
        prompts = PromptSet(settings.prompts_dir)
    except FileNotFoundError as exc:
        raise InputError(str(exc)) from exc
    return RunEnv(context, context.request_id, gateway, prompts, reasoning, judge, settings)


__all__ = ["make_env", "make_gateway", "model_specs"]
