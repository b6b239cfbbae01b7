"""What `stretch-pref personalize` writes: the outcome of one personalization, auditable."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from stretch_pref.contracts.base import Model, RequestId, ShortText
from stretch_pref.contracts.clinical import BeliefSet
from stretch_pref.contracts.context import Vocabulary
from stretch_pref.contracts.judgement import Judgement, SelectionResult
from stretch_pref.contracts.policy import PolicyDraft, PolicySet


class LLMUsage(Model):
    calls: int = Field(ge=0)
    prompt_tokens: int = Field(ge=0)
    completion_tokens: int = Field(ge=0)
    calls_saved: int = Field(default=0, ge=0, description="Calls an early stop made unnecessary.")
    backends: list[ShortText] = Field(default_factory=list)
    models: list[ShortText] = Field(default_factory=list)


class PersonalizationResult(Model):
    """The selected policy (deployed) or the best draft (flagged), with the full trace.

    ``policy`` is set only when ``status`` is "deployed"; a flagged result carries the best
    candidate in ``best_draft`` and the reasons in ``selection.reasons``.
    """

    request_id: RequestId
    user_id: ShortText
    status: Literal["deployed", "review_required"]
    policy: PolicySet | None = None
    policy_id: str = ""
    best_draft: PolicyDraft | None = None
    selection: SelectionResult
    judgements: list[Judgement] = Field(default_factory=list)
    clinical: BeliefSet | None = Field(
        default=None, description="The selected candidate's reasoning."
    )
    vocabulary: Vocabulary
    usage: LLMUsage
    wall_time_s: float = Field(ge=0)
    generator: ShortText = Field(
        description="Which backend made the candidates (offline is not an LLM)."
    )


__all__ = ["LLMUsage", "PersonalizationResult"]
