"""What flows at run time between the simulator, the executor and the operator."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from stretch_pref.contracts.base import Identifier, Model, RequestId, Scalar, ShortText
from stretch_pref.contracts.context import Vocabulary
from stretch_pref.contracts.judgement import PolicyScore
from stretch_pref.contracts.policy import PolicyDraft, PolicySet


class TaskState(Model):
    """/stretch/task_state: the state vocabulary, computed from the physics at a fixed rate."""

    stamp: float = Field(ge=0, description="Sim time, seconds.")
    seq: int = Field(ge=0)
    state: dict[Identifier, Scalar] = Field(max_length=100)
    measured: dict[Identifier, float] = Field(
        default_factory=dict, max_length=100, description="Diagnostics not in the vocabulary."
    )


class PathStep(Model):
    """One question answered on the way down a tree."""

    question: ShortText = ""
    variable: Identifier
    op: Identifier
    value: Scalar | list[Scalar]
    observed: Scalar | None
    answer: bool


class ParameterDecision(Model):
    """The level one tree gave for one state, the path taken, and any fallback."""

    parameter: Identifier
    level: Identifier
    path: list[PathStep] = Field(default_factory=list, max_length=64)
    fallback: ShortText | None = Field(
        default=None, description="Why the safe level was used instead of the tree's answer."
    )


class ActiveParameters(Model):
    """/stretch/interaction_params: the levels in force, their physical values and why."""

    stamp: float = Field(ge=0, description="Stamp of the task state these answer.")
    seq: int = Field(ge=0, description="Seq of the task state these answer.")
    source: Literal["policy", "safe_fallback"]
    policy_id: str = ""
    request_id: RequestId | None = None
    levels: dict[Identifier, Identifier]
    decisions: list[ParameterDecision] = Field(default_factory=list, max_length=20)
    physical: dict[Identifier, float] = Field(default_factory=dict, max_length=50)
    reason: ShortText = ""


class Deployment(Model):
    """/pref/policy: a policy set the judge selected, with what it was checked against."""

    request_id: RequestId
    user_id: ShortText = ""
    candidate: int = Field(ge=0)
    policy_id: str
    policy: PolicySet
    vocabulary: Vocabulary
    score: PolicyScore
    decided_at: float = Field(
        default=0.0, ge=0, description="Unix time of the decision; an executor ignores older ones."
    )


class ReviewRequired(Model):
    """/pref/review_required: nothing was deployed; the best candidate and why it failed."""

    request_id: RequestId
    user_id: ShortText = ""
    reasons: list[ShortText] = Field(min_length=1, max_length=100)
    best_candidate: int | None = None
    best_policy: PolicyDraft | None = None
    best_score: PolicyScore | None = None


class Notification(Model):
    """/stretch/notification: one thing the robot says."""

    stamp: float = Field(ge=0)
    text: ShortText
    phase: Identifier | None = None
    reason: Literal["task_start", "task_end", "phase_start", "before_motion", "periodic", "safety"]
    level: Identifier = ""


class NodeStatus(Model):
    """/pref/status: a node says it is ready (or stopping), so launch scripts can wait."""

    node: ShortText
    state: Literal["ready", "busy", "stopping", "degraded"]
    pid: int = Field(ge=0)
    stamp: float = Field(ge=0)
    detail: ShortText = ""


class Cancel(Model):
    """/pref/cancel: stop work on a request (its answer is fixed)."""

    request_id: RequestId
    reason: ShortText = ""
    keep_candidates_below: int | None = Field(
        default=None, description="Candidates with a lower index may still be needed."
    )


__all__ = [
    "ActiveParameters",
    "Cancel",
    "Deployment",
    "NodeStatus",
    "Notification",
    "ParameterDecision",
    "PathStep",
    "ReviewRequired",
    "TaskState",
]
