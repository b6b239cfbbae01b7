"""Run the offline chain directly through ``respond``, with inputs built as docs/llm_steps.md
says: profile -> belief per phase (fed forward) -> merge by parameter -> mapping."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from stretch_pref.contracts import Belief, Context, OccupationalProfile, PhaseBeliefs, PolicyDraft
from stretch_pref.llm.offline import respond


@dataclass
class ChainResult:
    profiles: list[OccupationalProfile]
    phase_beliefs: list[PhaseBeliefs]
    beliefs: list[Belief]
    draft: PolicyDraft
    raw_draft: dict[str, Any]


def run_chain(context: Context, request_id: str = "r1", candidate: int = 0) -> ChainResult:
    phases = [{"id": p.id, "description": p.description} for p in context.phases]
    params = [p.model_dump(mode="json") for p in context.params]
    variables = [v.model_dump(mode="json") for v in context.variables]
    feedback = [
        {"index": i, "text": u.text, "phase": u.phase} for i, u in enumerate(context.feedback)
    ]
    background = context.background.model_dump(mode="json", exclude_none=True)
    prior: list[dict[str, Any]] = []
    merged: dict[str, dict[str, Any]] = {}
    profiles, phase_beliefs = [], []
    for i, phase in enumerate(phases):
        base = {
            "request_id": request_id,
            "candidate": candidate,
            "phase": {**phase, "index": i, "count": len(phases)},
            "phases": phases,
            "background": background,
            "feedback": feedback,
            "prior": list(prior),
        }
        profile = respond({"step": "profile", **base})
        profiles.append(OccupationalProfile.model_validate(profile))
        beliefs = respond(
            {
                "step": "belief",
                **base,
                "profile": profile,
                "prior_beliefs": list(merged.values()),
                "parameters": params,
                "state_variables": variables,
            }
        )
        pb = PhaseBeliefs.model_validate(beliefs)
        phase_beliefs.append(pb)
        for b in beliefs["beliefs"]:
            merged[b["parameter"]] = b
        prior.append(
            {"phase": phase["id"], "summary": profile["summary"], "beliefs": beliefs["beliefs"]}
        )
    for p in context.params:  # a parameter nobody mentions: its default, saying so
        merged.setdefault(
            p.name,
            {
                "parameter": p.name,
                "default": p.default,
                "exceptions": [],
                "because": {
                    "text": f"No feedback about {p.name}: default kept.",
                    "domains": ["client_factors"],
                },
            },
        )
    belief_list = [merged[p.name] for p in context.params]
    draft = respond(
        {
            "step": "mapping",
            "request_id": request_id,
            "candidate": candidate,
            "beliefs": belief_list,
            "parameters": params,
            "state_variables": variables,
            "max_depth": 8,
        }
    )
    return ChainResult(
        profiles=profiles,
        phase_beliefs=phase_beliefs,
        beliefs=[Belief.model_validate(b) for b in belief_list],
        draft=PolicyDraft.model_validate(draft),
        raw_draft=draft,
    )
