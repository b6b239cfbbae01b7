"""The personalization entry point: context in, PersonalizationResult out.

``run_personalization`` (sync) and ``arun_personalization`` (async) return the result;
``personalize`` also returns the run's traces and counters (calls saved by early stop),
which the command line and the benchmark print. Only a draft the checker finds perfect is
turned into the deployed PolicySet (``to_policy_set`` refuses anything else).
"""

from __future__ import annotations

import asyncio
import dataclasses
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path

from stretch_pref.contracts import Context, Judgement, LLMCallTrace, LLMUsage, PersonalizationResult
from stretch_pref.errors import InputError
from stretch_pref.llm.gateway import Gateway
from stretch_pref.llm.lite import litellm
from stretch_pref.llm.providers import register_offline
from stretch_pref.llm.replay import ReplayStore
from stretch_pref.pipeline.candidates import CandidatesRun, calls_per_candidate, run_candidates
from stretch_pref.pipeline.env import make_env, make_gateway, model_specs
from stretch_pref.pipeline.settings import DEFAULT_N, Settings
from stretch_pref.policy.checker import to_policy_set
from stretch_pref.policy.selection import select


@dataclass
class PersonalizationRun:
    """A result plus what it cost: every LLM call traced, calls saved by early stop."""

    result: PersonalizationResult
    traces: list[LLMCallTrace] = field(default_factory=list)
    calls_planned: int = 0
    calls_saved: int = 0
    cancelled: list[int] = field(default_factory=list)


def ensure_provider(model: str, *, option: str = "--model") -> None:
    """Register the in-process providers a model string needs (offline, local), and
    refuse a model string litellm cannot route (InputError, before any call)."""
    prefix = model.split("/", 1)[0]
    if prefix == "offline":
        register_offline()
    elif prefix == "local":
        from stretch_pref.llm.local import LocalModelMissing, available, model_path, register_local

        try:
            if not available():
                raise LocalModelMissing("the local backend needs the xllamacpp package")
            model_path(model.split("/", 1)[1])
        except LocalModelMissing as exc:
            raise InputError(f"{option} {model!r}: {exc}") from None
        register_local()
    if prefix in {p["provider"] for p in litellm.custom_provider_map}:
        return
    try:
        litellm.get_llm_provider(model)
    except Exception as exc:  # litellm raises BadRequestError and friends here
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError(f"{option} {model!r} is not a model litellm can route: {first}") from None


def describe_generator(settings: Settings, replay: ReplayStore | None) -> str:
    model = settings.reasoning_model
    if model.startswith("offline/"):
        what = f"{model}: the built-in offline reasoner, a deterministic rule-based algorithm (not an LLM)"
    elif model.startswith("local/"):
        what = f"{model}: a local GGUF language model in-process (xllamacpp)"
    else:
        what = f"{model}: an LLM through litellm"
    if replay is not None:
        what = f"replay of recorded calls ({what})"
    judge = settings.judge_model or "checker"
    return f"{what}; judged by {judge}"[:2_000]


def _replay_store(settings: Settings) -> ReplayStore | None:
    if settings.replay is None:
        return None
    if isinstance(settings.replay, ReplayStore):
        return settings.replay
    return ReplayStore.from_file(Path(settings.replay))


def _recorded_models(settings: Settings, replay: ReplayStore) -> Settings:
    """Replaying with no model named, use the ones the trace was recorded with."""
    changes: dict[str, str] = {}
    reasoning = replay.models.get("profile", [])
    if settings.model is None and len(reasoning) == 1:
        changes["model"] = reasoning[0]
    judges = replay.models.get("judge", [])
    if settings.judge_model is None and len(judges) == 1:
        changes["judge_model"] = judges[0]
    return dataclasses.replace(settings, **changes) if changes else settings


async def personalize(
    context: Context, settings: Settings | None = None, *, gateway: Gateway | None = None
) -> PersonalizationRun:
    """Run reasoning, mapping, judging and selection for ``context``."""
    settings = settings or Settings()
    try:
        settings.validate()
    except ValueError as exc:
        raise InputError(str(exc)) from exc
    started = time.perf_counter()
    replay = _replay_store(settings)
    if replay is not None:
        settings = _recorded_models(settings, replay)
    request_id = context.request_id or settings.request_id
    if request_id is None and replay is not None and len(replay.request_ids) == 1:
        request_id = replay.request_ids[0]  # the recorded prompts carry the recorded id
    request_id = request_id or uuid.uuid4().hex[:16]
    settings = dataclasses.replace(
        settings, n_candidates=settings.n_candidates or context.n_candidates or DEFAULT_N
    )
    if replay is None:
        reasoning, judge = model_specs(settings)
        ensure_provider(reasoning.model)
        if judge is not None:
            ensure_provider(judge.model, option="--judge-model")
    if gateway is None:
        gateway = make_gateway(settings, replay=replay)
    context = context.model_copy(update={"request_id": request_id})
    env = make_env(context, settings, gateway)
    run: CandidatesRun = await run_candidates(env)
    n = env.settings.n_candidates or DEFAULT_N
    judgements: list[Judgement | None] = [
        run.outcomes[i].judgement if i in run.outcomes else None for i in range(n)
    ]
    errors = {i: o.error for i, o in run.outcomes.items() if o.error}
    errors.update({i: "cancelled: the answer was already fixed" for i in run.cancelled})
    selection = select(request_id, judgements, n, early_stop=run.early_stop, errors=errors)
    vocab = context.vocabulary()
    chosen = run.outcomes.get(selection.selected) if selection.selected is not None else None
    policy = None
    if selection.status == "deployed" and chosen is not None and chosen.draft is not None:
        policy = to_policy_set(chosen.draft, vocab)  # the gate: raises on any fault
    # A shared gateway (a node) serves other requests too: only this one's calls count.
    traces = [t for t in gateway.traces if t.request_id == request_id]
    usage = LLMUsage(
        calls=len(traces),  # every attempt that reached a backend (or the replay)
        prompt_tokens=sum(t.prompt_tokens for t in traces),
        completion_tokens=sum(t.completion_tokens for t in traces),
        backends=sorted({t.backend for t in traces}),
        models=sorted({t.model for t in traces}),
        calls_saved=run.calls_saved,
    )
    result = PersonalizationResult(
        request_id=request_id,
        user_id=context.user_id,
        status=selection.status,
        policy=policy,
        policy_id=policy.policy_id() if policy is not None else "",
        best_draft=chosen.draft if policy is None and chosen is not None else None,
        selection=selection,
        judgements=[j for j in judgements if j is not None],
        clinical=chosen.beliefs if chosen is not None else None,
        vocabulary=vocab,
        usage=usage,
        wall_time_s=time.perf_counter() - started,
        generator=describe_generator(settings, replay),
    )
    return PersonalizationRun(
        result=result,
        traces=list(traces),
        calls_planned=n * calls_per_candidate(env),
        calls_saved=run.calls_saved,
        cancelled=run.cancelled,
    )


async def arun_personalization(
    context: Context, settings: Settings | None = None
) -> PersonalizationResult:
    """The async entry point (a ROS node's event loop, a notebook)."""
    return (await personalize(context, settings)).result


def run_personalization(
    context: Context, settings: Settings | None = None
) -> PersonalizationResult:
    """The blocking entry point: runs its own event loop."""
    return asyncio.run(personalize(context, settings)).result
