"""Step 3, judging one candidate: the deterministic checker always, an LLM judge if set.

The checker is the gate: its score is computed on the (variable, op, value) triples and
the tree shape, and the LLM judge's counts can only lower it (``selection.combine``). The
LLM's scores are never taken from the model: its violation counts go through the rubric.
"""

from __future__ import annotations

from collections.abc import Callable

from stretch_pref.contracts import (
    CriterionScore,
    Judgement,
    LLMJudgeReply,
    PolicyDraft,
    PolicyScore,
    TreeJudgement,
    Vocabulary,
)
from stretch_pref.llm.errors import LLMCallError
from stretch_pref.pipeline.runenv import RunEnv
from stretch_pref.pipeline.settings import ProgressEvent
from stretch_pref.pipeline.wire import judge_wire_model
from stretch_pref.policy.checker import check
from stretch_pref.policy.selection import combine


def judge_validator(vocab: Vocabulary) -> Callable[[LLMJudgeReply], None]:
    def validate(reply: LLMJudgeReply) -> None:
        named = {t.parameter for t in reply.trees}
        missing = [p.name for p in vocab.parameters if p.name not in named]
        if missing:
            raise ValueError(f"no verdict for the tree(s) of {', '.join(missing)}")

    return validate


def llm_score(reply: LLMJudgeReply, vocab: Vocabulary, judge: str) -> PolicyScore:
    """The LLM's violation counts through the paper's rubric, one tree per parameter."""
    verdicts = {t.parameter: t for t in reply.trees}
    trees = []
    for p in vocab.parameters:
        v = verdicts[p.name]
        trees.append(
            TreeJudgement(
                parameter=p.name,
                c1=CriterionScore.of(v.c1.violations),
                c2=CriterionScore.of(v.c2.violations),
                c3=CriterionScore.of(v.c3.violations),
                rationale=" | ".join(
                    f"{c}: {getattr(v, c).rationale}"
                    for c in ("c1", "c2", "c3")
                    if getattr(v, c).rationale
                )[:20_000],
            )
        )
    return PolicyScore(
        judge=judge, trees=trees, total=sum(t.total for t in trees), max=15 * len(trees)
    )


async def judge_candidate(env: RunEnv, candidate: int, draft: PolicyDraft) -> Judgement:
    """Checker score, optional LLM score, and the final (lower) one."""
    vocab = env.context.vocabulary()
    checker = check(draft, vocab, max_depth=env.settings.max_depth)
    llm: PolicyScore | None = None
    error = ""
    if env.judge is not None:
        env.emit(ProgressEvent("judge", candidate, detail=env.judge.model))
        inputs = {
            "step": "judge",
            "request_id": env.request_id,
            "candidate": candidate,
            "policy": draft.model_dump(mode="json"),
            "parameters": [p.model_dump(mode="json") for p in env.context.params],
            "state_variables": [
                v.model_dump(mode="json", exclude_none=True) for v in env.context.variables
            ],
        }
        try:
            reply = await env.ask(
                "judge",
                inputs,
                LLMJudgeReply,
                spec=env.judge,
                candidate=candidate,
                validate=judge_validator(vocab),
                schema=judge_wire_model(vocab),
            )
            llm = llm_score(reply, vocab, env.judge.model)
        except LLMCallError as exc:
            if exc.fatal:
                raise
            # The LLM judge was asked for and could not judge: the candidate is not deployable.
            error = f"LLM judge failed: {exc}"[:2_000]
    else:
        env.emit(ProgressEvent("judge", candidate, detail="checker"))
    return Judgement(
        request_id=env.request_id,
        candidate=candidate,
        checker=checker,
        llm=llm,
        final=combine(checker, llm),
        error=error,
    )
