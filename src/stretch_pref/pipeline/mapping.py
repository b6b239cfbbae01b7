"""Step 2, policy mapping: the merged belief list becomes a draft policy set.

The model is asked for typed trees (``wire.policy_wire_model``); the reply is parsed as a
PolicyDraft (any tree shape): a structurally broken tree is not a reason to re-ask but a
fault the checker counts, as the paper's judge does.
"""

from __future__ import annotations

from stretch_pref.contracts import BeliefSet, PolicyDraft
from stretch_pref.pipeline.runenv import RunEnv
from stretch_pref.pipeline.settings import ProgressEvent
from stretch_pref.pipeline.wire import policy_wire_model


def mapping_inputs(env: RunEnv, beliefs: BeliefSet) -> dict[str, object]:
    ctx = env.context
    return {
        "step": "mapping",
        "request_id": env.request_id,
        "candidate": beliefs.candidate,
        "beliefs": [b.model_dump(mode="json") for b in beliefs.beliefs],
        "parameters": [p.model_dump(mode="json") for p in ctx.params],
        "state_variables": [v.model_dump(mode="json", exclude_none=True) for v in ctx.variables],
        "max_depth": env.settings.max_depth,
    }


async def map_policy(env: RunEnv, beliefs: BeliefSet) -> PolicyDraft:
    env.emit(ProgressEvent("mapping", beliefs.candidate))
    return await env.ask(
        "mapping",
        mapping_inputs(env, beliefs),
        PolicyDraft,
        spec=env.reasoning,
        candidate=beliefs.candidate,
        schema=policy_wire_model(env.context.vocabulary(), env.settings.max_depth),
    )
