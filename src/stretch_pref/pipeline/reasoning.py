"""Step 1, clinical reasoning: per phase an Occupational Profile, then beliefs; merged.

The chain runs over the task phases in order; each phase sees the earlier phases'
profiles and beliefs ("prior") and the merged belief list so far ("prior_beliefs"). The
merge is by parameter (docs/llm_steps.md): a parameter a phase leaves out keeps its prior
belief, one nobody ever mentions gets its default level with a BECAUSE saying so.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from stretch_pref.contracts import (
    Because,
    Belief,
    BeliefSet,
    Context,
    OccupationalProfile,
    OTPFDomain,
    PhaseBeliefs,
    PhaseReasoning,
    Vocabulary,
)
from stretch_pref.pipeline.runenv import RunEnv
from stretch_pref.pipeline.settings import ProgressEvent
from stretch_pref.pipeline.wire import beliefs_wire_model, profile_wire_model
from stretch_pref.policy.domains import condition_fault


def base_inputs(ctx: Context, request_id: str, candidate: int, index: int) -> dict[str, Any]:
    """The inputs the profile step and the belief step share for phase ``index``."""
    phase = ctx.phases[index]
    return {
        "request_id": request_id,
        "candidate": candidate,
        "phase": {
            "id": phase.id,
            "description": phase.description,
            "index": index,
            "count": len(ctx.phases),
        },
        "phases": [{"id": p.id, "description": p.description} for p in ctx.phases],
        "background": ctx.background.model_dump(mode="json", exclude_none=True),
        "feedback": [
            {"index": i, "text": u.text, "phase": u.phase} for i, u in enumerate(ctx.feedback)
        ],
    }


def profile_validator(phase: str) -> Callable[[OccupationalProfile], None]:
    def check(profile: OccupationalProfile) -> None:
        if profile.phase != phase:
            raise ValueError(
                f"the profile is for phase {profile.phase!r}; it must be for {phase!r}"
            )

    return check


def belief_faults(belief: Belief, vocab: Vocabulary) -> list[str]:
    """Why a belief does not fit the vocabulary: unknown parameter, level or condition."""
    params = vocab.parameter_map()
    variables = vocab.variable_map()
    param = params.get(belief.parameter)
    if param is None:
        return [f"{belief.parameter!r} is not a parameter (use {', '.join(params)})"]
    levels = ", ".join(param.levels)
    faults = []
    if belief.default not in param.levels:
        faults.append(f"{param.name}: DEFAULT {belief.default!r} is not a level ({levels})")
    for k, exc in enumerate(belief.exceptions):
        if exc.then not in param.levels:
            faults.append(
                f"{param.name} exception {k}: THEN {exc.then!r} is not a level ({levels})"
            )
        for cond in exc.when:
            fault = condition_fault(
                variables.get(cond.variable), cond.op, cond.value, name=cond.variable
            )
            if fault is not None:
                faults.append(f"{param.name} exception {k}: {fault[1]}")
    return faults


def beliefs_validator(vocab: Vocabulary) -> Callable[[PhaseBeliefs], None]:
    def check(reply: PhaseBeliefs) -> None:
        names = [b.parameter for b in reply.beliefs]
        dupes = sorted({n for n in names if names.count(n) > 1})
        faults = [f"more than one belief for {', '.join(dupes)}"] if dupes else []
        for belief in reply.beliefs:
            faults.extend(belief_faults(belief, vocab))
        if faults:
            raise ValueError("; ".join(faults[:8]))

    return check


def merge(prior: dict[str, Belief], update: list[Belief], phase: str) -> dict[str, Belief]:
    """The merged belief list: this phase's beliefs replace the prior ones, by parameter."""
    merged = dict(prior)
    for belief in update:
        merged[belief.parameter] = (
            belief if belief.phase else belief.model_copy(update={"phase": phase})
        )
    return merged


def unmentioned(ctx: Context, merged: dict[str, Belief]) -> list[Belief]:
    """The final list in parameter order; a parameter nobody mentioned keeps its default."""
    out = []
    for p in ctx.params:
        if p.name in merged:
            out.append(merged[p.name])
            continue
        out.append(
            Belief(
                parameter=p.name,
                default=p.default,
                because=Because(
                    text=(
                        f"No feedback or background finding concerned {p.name}, so its "
                        f"default level {p.default} stands."
                    ),
                    domains=[OTPFDomain.PERFORMANCE_PATTERNS],
                ),
            )
        )
    return out


async def reason(env: RunEnv, candidate: int) -> BeliefSet:
    """Run the profile/belief chain over every phase for one candidate."""
    ctx = env.context
    vocab = ctx.vocabulary()
    params = [p.model_dump(mode="json") for p in ctx.params]
    variables = [v.model_dump(mode="json", exclude_none=True) for v in ctx.variables]
    merged: dict[str, Belief] = {}
    phases: list[PhaseReasoning] = []
    for index, phase in enumerate(ctx.phases):
        env.emit(ProgressEvent("phase", candidate, phase.id, index, len(ctx.phases)))
        shared = base_inputs(ctx, env.request_id, candidate, index)
        shared["prior"] = [
            {
                "phase": r.phase,
                "summary": r.profile.summary,
                "beliefs": [b.model_dump(mode="json") for b in r.beliefs],
            }
            for r in phases
        ]
        profile = await env.ask(
            "profile",
            {"step": "profile", **shared},
            OccupationalProfile,
            spec=env.reasoning,
            candidate=candidate,
            phase=phase.id,
            validate=profile_validator(phase.id),
            schema=profile_wire_model(phase.id),
        )
        belief_inputs = {
            "step": "belief",
            **shared,
            "profile": profile.model_dump(mode="json"),
            "prior_beliefs": [b.model_dump(mode="json") for b in merged.values()],
            "parameters": params,
            "state_variables": variables,
        }
        reply = await env.ask(
            "belief",
            belief_inputs,
            PhaseBeliefs,
            spec=env.reasoning,
            candidate=candidate,
            phase=phase.id,
            validate=beliefs_validator(vocab),
            schema=beliefs_wire_model(vocab, phase.id),
        )
        inferred = [
            b if b.phase else b.model_copy(update={"phase": phase.id}) for b in reply.beliefs
        ]
        merged = merge(merged, inferred, phase.id)
        phases.append(PhaseReasoning(phase=phase.id, profile=profile, beliefs=inferred))
    return BeliefSet(
        request_id=env.request_id,
        candidate=candidate,
        phases=phases,
        beliefs=unmentioned(ctx, merged),
        backend=env.reasoning.backend,
        model=env.reasoning.model,
    )
