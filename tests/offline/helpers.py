"""Small builders for unit tests of the offline backend."""

from __future__ import annotations

from typing import Any

from stretch_pref.contracts import Context
from stretch_pref.llm.offline.analysis import Claim, analyse
from stretch_pref.llm.offline.semantics import Semantics


def context(*texts: str, phase: str | None = None, **extra: Any) -> Context:
    return Context.model_validate(
        {
            "user_id": "T",
            "background": {"diagnosis": "spinal cord injury"},
            "feedback": [{"text": t, "phase": phase} for t in texts],
            **extra,
        }
    )


def semantics(ctx: Context) -> Semantics:
    return Semantics.from_inputs(
        {
            "phases": [{"id": p.id, "description": p.description} for p in ctx.phases],
            "parameters": [p.model_dump(mode="json") for p in ctx.params],
            "state_variables": [v.model_dump(mode="json") for v in ctx.variables],
        }
    )


def claims(text: str, phase: str | None = None, **extra: Any) -> list[Claim]:
    ctx = context(text, phase=phase, **extra)
    feedback = [{"index": i, "text": u.text, "phase": u.phase} for i, u in enumerate(ctx.feedback)]
    return analyse(feedback, semantics(ctx)).claims


def reading(
    text: str, parameter: str, phase: str | None = None, **extra: Any
) -> list[tuple[str, int, int, list[str]]]:
    """(kind, direction, steps, condition texts) of the claims on one parameter."""
    return [
        (c.intent.kind, c.intent.direction, c.intent.strength, [x.text for x in c.scope.conditions])
        for c in claims(text, phase, **extra)
        if c.parameter == parameter
    ]
