"""Step 3's outer loop: N candidates concurrently, stopping only when the answer is fixed.

Every candidate runs the whole chain (reasoning, mapping, judge) as one asyncio task; at
most ``candidate_window`` are in flight (lowest index first). Whenever a candidate is
judged, ``early_winner`` says whether the earliest-tie argmax is already decided (a
perfect candidate i with every j < i scored); if so, the remaining tasks are cancelled
(their in-flight calls too) and the calls they would still have made are counted as saved.
A fatal LLM error (credentials, unknown model, a replay miss) stops the whole run.
"""

from __future__ import annotations

import asyncio
from dataclasses import dataclass, field

from stretch_pref.contracts import BeliefSet, Judgement, PolicyDraft
from stretch_pref.llm.errors import LLMCallError, ReplayMissing
from stretch_pref.pipeline.judge import judge_candidate
from stretch_pref.pipeline.mapping import map_policy
from stretch_pref.pipeline.reasoning import reason
from stretch_pref.pipeline.runenv import RunEnv
from stretch_pref.pipeline.settings import DEFAULT_N, ProgressEvent
from stretch_pref.policy.selection import early_winner


@dataclass
class CandidateOutcome:
    index: int
    beliefs: BeliefSet | None = None
    draft: PolicyDraft | None = None
    judgement: Judgement | None = None
    error: str = ""

    @property
    def perfect(self) -> bool:
        return self.judgement is not None and self.judgement.perfect


@dataclass
class CandidatesRun:
    outcomes: dict[int, CandidateOutcome] = field(default_factory=dict)
    cancelled: list[int] = field(default_factory=list)
    early_stop: bool = False
    calls_saved: int = 0


def calls_per_candidate(env: RunEnv) -> int:
    """The chain one candidate needs: profile and belief per phase, mapping, maybe a judge."""
    return 2 * len(env.context.phases) + 1 + (1 if env.judge is not None else 0)


async def run_candidate(env: RunEnv, index: int) -> CandidateOutcome:
    out = CandidateOutcome(index)
    try:
        out.beliefs = await reason(env, index)
        out.draft = await map_policy(env, out.beliefs)
    except LLMCallError as exc:
        if exc.fatal:
            raise
        out.error = str(exc)[:2_000]
        env.emit(ProgressEvent("candidate", index, detail=f"failed: {exc.reason[:200]}"))
        return out
    out.judgement = await judge_candidate(env, index, out.draft)
    j = out.judgement
    env.emit(
        ProgressEvent(
            "candidate",
            index,
            detail=f"S={j.final.total}/{j.final.max}"
            + (" perfect" if j.perfect else "")
            + (f" ({j.error[:120]})" if j.error else ""),
        )
    )
    return out


async def run_candidates(env: RunEnv) -> CandidatesRun:
    n = env.settings.n_candidates or DEFAULT_N
    window = asyncio.Semaphore(min(n, env.settings.candidate_window or n))
    run = CandidatesRun()

    perfect: dict[int, bool] = {}
    decided = asyncio.Event()

    async def windowed(i: int) -> CandidateOutcome | None:
        async with window:
            if decided.is_set():
                return None  # the answer was fixed while this candidate waited for the window
            outcome = await run_candidate(env, i)
            # Recorded before the window slot is released, so no later candidate starts
            # once the answer is fixed.
            perfect[i] = outcome.perfect
            if env.settings.early_stop and early_winner(perfect, n) is not None:
                decided.set()
            return outcome

    tasks = {asyncio.create_task(windowed(i), name=f"candidate-{i}"): i for i in range(n)}
    pending = set(tasks)
    skipped: list[int] = []
    # Replaying a run that stopped early, the cancelled candidates' calls were never
    # recorded: such a miss only matters if the answer still needs that candidate.
    missing: dict[int, ReplayMissing] = {}
    try:
        while pending:
            done, pending = await asyncio.wait(pending, return_when=asyncio.FIRST_COMPLETED)
            fatal: BaseException | None = None
            for task in sorted(done, key=tasks.__getitem__):
                exc = task.exception()
                if isinstance(exc, ReplayMissing):
                    missing[tasks[task]] = exc
                elif exc is not None:
                    fatal = fatal or exc
                elif (outcome := task.result()) is None:
                    skipped.append(tasks[task])
                else:
                    run.outcomes[outcome.index] = outcome
            if fatal is not None:
                raise fatal
            winner = early_winner(perfect, n) if env.settings.early_stop else None
            if winner is not None and (pending or missing or skipped):
                if any(i < winner for i in missing):
                    break  # raised below
                run.early_stop = True
                run.cancelled = sorted([tasks[t] for t in pending] + list(missing) + skipped)
                env.emit(
                    ProgressEvent(
                        "early_stop",
                        winner,
                        detail=f"candidate {winner} is perfect; "
                        f"cancelled {len(run.cancelled)} candidate(s)",
                    )
                )
                missing.clear()
                break
        if missing:
            raise missing[min(missing)]
    finally:
        for task in pending:
            task.cancel()
        if pending:
            await asyncio.gather(*pending, return_exceptions=True)
    if run.cancelled:
        made = {i: 0 for i in run.cancelled}
        for t in env.gateway.traces:
            if t.candidate in made and t.request_id == env.request_id:
                made[t.candidate] += 1
        planned = calls_per_candidate(env)
        run.calls_saved = sum(max(0, planned - m) for m in made.values())
    return run
