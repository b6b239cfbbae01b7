"""Selection among candidates: argmax of S, earliest tie, human review when none is perfect.

Because ties go to the earliest candidate, the first candidate (in index order) that is
perfect is the answer as soon as every candidate before it is scored: ``early_winner``
decides that for candidates that finish in any order, so a run can stop early with exactly
the answer a full run would give.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from stretch_pref.contracts.judgement import (
    CRITERIA,
    CandidateSummary,
    CriterionScore,
    Judgement,
    PolicyScore,
    SelectionResult,
    TreeJudgement,
)


def combine(checker: PolicyScore, llm: PolicyScore | None) -> PolicyScore:
    """Per tree and criterion the lower of the two scores: the LLM judge can only lower.

    A tree the LLM did not judge keeps the checker's score.
    """
    if llm is None:
        return checker
    trees = []
    for ct in checker.trees:
        lt = llm.tree(ct.parameter)
        if lt is None:
            trees.append(ct)
            continue
        picked = {
            c: ct.criterion(c)
            if ct.criterion(c).score <= lt.criterion(c).score
            else lt.criterion(c)
            for c in CRITERIA
        }
        trees.append(
            TreeJudgement(
                parameter=ct.parameter,
                c1=CriterionScore.of(picked["c1"].violations),
                c2=CriterionScore.of(picked["c2"].violations),
                c3=CriterionScore.of(picked["c3"].violations),
                findings=ct.findings,
                rationale=lt.rationale,
            )
        )
    total = sum(t.total for t in trees)
    judge = f"{checker.judge}+{llm.judge}"
    return PolicyScore(
        judge=judge, trees=trees, total=total, max=checker.max, notes=checker.notes + llm.notes
    )


def early_winner(perfect_by_index: Mapping[int, bool], n: int) -> int | None:
    """The answer, if it is already fixed: the lowest perfect index i < n such that every
    j < i has been scored (is a key) and is not perfect. None while it could still change.
    """
    for i in range(n):
        if i not in perfect_by_index:
            return None
        if perfect_by_index[i]:
            return i
    return None


def select(
    request_id: str,
    judgements: Sequence[Judgement | None],
    n_requested: int,
    *,
    early_stop: bool = False,
    errors: Mapping[int, str] | None = None,
) -> SelectionResult:
    """Pick the candidate with the highest final S (earliest on ties); deploy only if perfect.

    ``judgements[i]`` is candidate i's judgement, or None if it was never produced (failed,
    or skipped by an early stop). ``errors`` says why a candidate failed.
    """
    errors = dict(errors or {})
    summaries: list[CandidateSummary] = []
    best: tuple[int, int] | None = None  # (total, -index)
    max_score = 0
    for i, j in enumerate(judgements):
        if j is None:
            summaries.append(CandidateSummary(candidate=i, error=errors.get(i, "not produced")))
            continue
        max_score = max(max_score, j.final.max)
        summaries.append(
            CandidateSummary(candidate=i, total=j.final.total, perfect=j.perfect, error=j.error)
        )
        if j.error:
            continue
        key = (j.final.total, -i)
        if best is None or key > best:
            best = key

    def result(status: str, **fields: object) -> SelectionResult:
        return SelectionResult(
            request_id=request_id,
            status=status,  # type: ignore[arg-type]
            candidates=summaries,
            n_requested=n_requested,
            early_stop=early_stop,
            **fields,  # type: ignore[arg-type]
        )

    if best is None:
        failures = [f"candidate {i}: {e}" for i, e in sorted(errors.items())][:50]
        return result(
            "review_required", max=max_score, reasons=["no candidate could be produced", *failures]
        )
    index = -best[1]
    winner = judgements[index]
    assert winner is not None
    scored = {"selected": index, "score": winner.final.total, "max": winner.final.max}
    if winner.perfect:
        return result("deployed", **scored)
    reasons = [
        f"no candidate reached the maximum score {winner.final.max}; "
        f"best is candidate {index} with {winner.final.total}"
    ]
    for tree in winner.final.trees:
        for c in CRITERIA:
            score = tree.criterion(c)
            if score.violations:
                reasons.append(f"{tree.parameter} {c}: {score.violations} violation(s)")
        reasons.extend(
            f"{tree.parameter} {f.criterion} {f.rule} at {f.path}: {f.message}"
            for f in tree.findings[:5]
        )
    return result("review_required", reasons=reasons[:100], **scored)


__all__ = ["combine", "early_winner", "select"]
