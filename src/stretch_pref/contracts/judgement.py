"""Scores of candidates (per tree and criterion) and the selection among them."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from stretch_pref.contracts.base import Identifier, LongText, Model, RequestId, ShortText

Criterion = Literal["c1", "c2", "c3"]
CRITERIA: tuple[Criterion, ...] = ("c1", "c2", "c3")
#: Best score of one criterion of one tree (0 violations).
MAX_CRITERION_SCORE = 5


def score_for(violations: int) -> int:
    """The paper's rubric: 0 violations -> 5, 1 -> 4, 2 -> 3, 3 -> 2, 4 or more -> 1."""
    if violations < 0:
        raise ValueError("violations cannot be negative")
    return max(1, MAX_CRITERION_SCORE - violations)


class Violation(Model):
    """One counted fault: which criterion, which rule, where in the tree (a path of yes/no)."""

    criterion: Criterion
    rule: Identifier
    path: str = Field(default="root", max_length=512)
    message: ShortText


class CriterionScore(Model):
    violations: int = Field(ge=0)
    score: int = Field(ge=1, le=MAX_CRITERION_SCORE)

    @model_validator(mode="after")
    def _score_matches(self) -> CriterionScore:
        if self.score != score_for(self.violations):
            raise ValueError(f"score {self.score} does not match {self.violations} violations")
        return self

    @classmethod
    def of(cls, violations: int) -> CriterionScore:
        return cls(violations=violations, score=score_for(violations))


class TreeJudgement(Model):
    """One tree's three criteria and the faults behind them."""

    parameter: Identifier
    c1: CriterionScore
    c2: CriterionScore
    c3: CriterionScore
    findings: list[Violation] = Field(default_factory=list, max_length=500)
    rationale: LongText = ""

    @property
    def total(self) -> int:
        return self.c1.score + self.c2.score + self.c3.score

    def criterion(self, name: Criterion) -> CriterionScore:
        return getattr(self, name)


class PolicyScore(Model):
    """S(candidate): the per-tree judgements of one judge and their sum."""

    judge: ShortText = Field(description="'checker' (deterministic) or the LLM judge's model.")
    trees: list[TreeJudgement]
    total: int = Field(ge=0)
    max: int = Field(ge=0)
    notes: list[ShortText] = Field(default_factory=list, max_length=50)

    @model_validator(mode="after")
    def _sums(self) -> PolicyScore:
        if self.total != sum(t.total for t in self.trees):
            raise ValueError("total is not the sum of the trees' scores")
        if self.max != 3 * MAX_CRITERION_SCORE * len(self.trees):
            raise ValueError("max is not 15 x the number of trees")
        return self

    @property
    def perfect(self) -> bool:
        return self.total == self.max

    def tree(self, parameter: str) -> TreeJudgement | None:
        return next((t for t in self.trees if t.parameter == parameter), None)

    def as_report(self) -> dict[str, object]:
        """The `stretch-pref validate --json` shape."""
        return {
            "trees": {
                t.parameter: {
                    c: {"violations": t.criterion(c).violations, "score": t.criterion(c).score}
                    for c in CRITERIA
                }
                for t in self.trees
            },
            "total": self.total,
            "max": self.max,
        }


class Judgement(Model):
    """Scores of candidate i, as published on /pref/judgements.

    ``final`` is what selection uses: the deterministic checker's score, lowered (never
    raised) by the LLM judge where one is configured, so the LLM cannot overrule the gate.
    """

    request_id: RequestId
    candidate: int = Field(ge=0, le=1000)
    checker: PolicyScore
    llm: PolicyScore | None = None
    final: PolicyScore
    error: ShortText = Field(default="", description="Why the candidate could not be produced.")

    @property
    def perfect(self) -> bool:
        return self.final.perfect and self.checker.perfect and not self.error


class LLMCriterionVerdict(Model):
    violations: int = Field(ge=0, le=100)
    rationale: ShortText = ""


class LLMTreeVerdict(Model):
    """The LLM judge's count of violations for one tree (scores are computed, not trusted)."""

    parameter: Identifier
    c1: LLMCriterionVerdict
    c2: LLMCriterionVerdict
    c3: LLMCriterionVerdict


class LLMJudgeReply(Model):
    """What an LLM judge returns for one candidate policy set."""

    trees: list[LLMTreeVerdict] = Field(max_length=20)


class CandidateSummary(Model):
    candidate: int
    total: int | None = Field(default=None, description="None: not produced or not scored.")
    perfect: bool = False
    error: ShortText = ""


class SelectionResult(Model):
    """What the judge decided: deploy a candidate, or flag for human review and why."""

    request_id: RequestId
    status: Literal["deployed", "review_required"]
    selected: int | None = Field(default=None, description="Candidate index of the best policy.")
    score: int | None = None
    max: int = Field(ge=0)
    candidates: list[CandidateSummary]
    n_requested: int = Field(ge=1)
    early_stop: bool = False
    reasons: list[ShortText] = Field(default_factory=list, max_length=100)


__all__ = [
    "CRITERIA",
    "MAX_CRITERION_SCORE",
    "CandidateSummary",
    "Criterion",
    "CriterionScore",
    "Judgement",
    "LLMCriterionVerdict",
    "LLMJudgeReply",
    "LLMTreeVerdict",
    "PolicyScore",
    "SelectionResult",
    "TreeJudgement",
    "Violation",
    "score_for",
]
