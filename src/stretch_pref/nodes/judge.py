"""judge: step 3, scores every candidate and decides: deploy the best, or flag for review.

Every candidate is scored by the deterministic structural checker, and by the LLM judge
too when ``judge_model`` is set (it can only lower a score). The decision is exactly the
paper's: argmax of S, earliest candidate on ties, deployed only at the maximum S, else
human review. It is taken as soon as it cannot change (``early_winner``: candidate i is
perfect and every j < i is scored), then /pref/cancel stops the other nodes' work.

Parameters: those of every LLM node (``stretch_pref.nodes.llm_base``), plus
    request_timeout_s (double, 600): decide with what has arrived after this long.
    state_dir (str, ""): keeps the ids of decided requests, so a restarted judge never
        decides one again (and never re-deploys an old policy).
Subscriptions:
    /pref/candidates (std_msgs/String, Candidate JSON, reliable, transient local),
    /pref/context (Context, latched), /pref/cancel, /pref/selection (latched).
Publishers:
    /pref/judgements (std_msgs/String, Judgement JSON, reliable stream): one per candidate.
    /pref/selection (SelectionResult JSON, latched): the decision and every score.
    /pref/policy (Deployment JSON, latched): the selected, checked policy set.
    /pref/review_required (ReviewRequired JSON, latched): why nothing was deployed.
    /pref/cancel (Cancel JSON, latched): the request's answer is fixed.
    /pref/llm_calls, /pref/errors, /pref/status.
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from stretch_pref.contracts import (
    Cancel,
    Candidate,
    Context,
    Deployment,
    Judgement,
    ReviewRequired,
)
from stretch_pref.nodes.common import (
    JsonPublisher,
    declare,
    in_range,
    json_subscription,
    run_node,
    startup_errors,
    wall_timer,
)
from stretch_pref.nodes.llm_base import LLMNode, hold_for_later
from stretch_pref.policy.checker import NotDeployable, to_policy_set
from stretch_pref.policy.selection import early_winner, select


@dataclass
class _Request:
    context: Context
    n: int
    started: float = field(default_factory=time.monotonic)
    judgements: dict[int, Judgement] = field(default_factory=dict)
    drafts: dict[int, Candidate] = field(default_factory=dict)
    errors: dict[int, str] = field(default_factory=dict)
    in_flight: set[int] = field(default_factory=set)

    def done(self) -> dict[int, bool]:
        out = {i: j.perfect for i, j in self.judgements.items()}
        out.update({i: False for i in self.errors})
        return out


class Judge(LLMNode):
    """The judge node (see the module docstring for its interface)."""

    def __init__(self) -> None:
        super().__init__("judge")
        reported = len(startup_errors(self))  # the base class reported its own parameters'
        self.timeout_s = float(
            declare(
                self, "request_timeout_s", 600.0, "decide after this long", in_range(1.0, 86_400.0)
            )
        )
        state_dir = str(declare(self, "state_dir", "", "directory keeping decided request ids"))
        self.store = Path(state_dir) / "decided.json" if state_dir else None
        for problem in startup_errors(self)[reported:]:
            self.errors.report("parameters", problem)
        for rid in self._load_decided():
            self.decided[rid] = "decided before a restart"
        self.requests: dict[str, _Request] = {}
        self.pending: dict[str, list[Candidate]] = {}
        self.judgement_pub = JsonPublisher(self, "/pref/judgements")
        self.selection_pub = JsonPublisher(self, "/pref/selection")
        self.policy_pub = JsonPublisher(self, "/pref/policy")
        self.review_pub = JsonPublisher(self, "/pref/review_required")
        self.cancel_pub = JsonPublisher(self, "/pref/cancel")
        json_subscription(self, "/pref/candidates", Candidate, self.on_candidate, self.errors)
        wall_timer(self, 1.0, self._check_timeouts)
        self.status.announce("ready", self.settings.judge_model or "checker")

    # --- requests and candidates ---------------------------------------------------------
    def on_context(self, context: Context) -> None:
        rid = context.request_id or ""
        if rid in self.decided or rid in self.requests:
            return
        self.requests[rid] = _Request(context, self.n_candidates(context))
        for candidate in self.pending.pop(rid, []):
            self.on_candidate(candidate)  # the lock is re-entrant

    def on_decided(self, request_id: str) -> None:
        self.requests.pop(request_id, None)
        self.pending.pop(request_id, None)

    def on_candidate(self, candidate: Candidate) -> None:
        with self.lock:
            self._take(candidate)

    def _take(self, candidate: Candidate) -> None:
        rid, i = candidate.request_id, candidate.candidate
        if rid in self.decided:
            return
        req = self.requests.get(rid)
        if req is None:
            hold_for_later(self.pending, rid, candidate)
            return
        if i >= req.n:
            self.errors.report(
                "/pref/candidates",
                f"candidate {i} beyond N={req.n}",
                kind="rejected",
                request_id=rid,
            )
            return
        if i in req.judgements or i in req.errors or i in req.in_flight:
            return  # a duplicate (a restarted mapper, a latched copy)
        if candidate.error:
            req.errors[i] = candidate.error
            self._maybe_decide(rid)
            return
        req.in_flight.add(i)
        req.drafts[i] = candidate
        self.submit(rid, self._judge(rid, req, candidate))

    async def _judge(self, rid: str, req: _Request, candidate: Candidate) -> None:
        from stretch_pref.llm.errors import LLMCallError
        from stretch_pref.pipeline.judge import judge_candidate

        env = self.env_for(req.context)
        try:
            judgement = await judge_candidate(env, candidate.candidate, candidate.policy)
        except LLMCallError as exc:  # a fatal judge error (credentials, unknown model)
            self.errors.report("llm", f"judge: {exc}", kind="llm_error", request_id=rid)
            with self.lock:
                req.in_flight.discard(candidate.candidate)
                req.errors[candidate.candidate] = f"judge failed: {exc}"[:1_900]
                self._maybe_decide(rid)
            return
        with self.lock:
            req.in_flight.discard(candidate.candidate)
            if rid in self.decided:
                return
            req.judgements[candidate.candidate] = judgement
            self.judgement_pub.publish(judgement)
            self._maybe_decide(rid)

    # --- deciding ------------------------------------------------------------------------
    def _maybe_decide(self, rid: str) -> None:
        req = self.requests.get(rid)
        if req is None or rid in self.decided:
            return
        done = req.done()
        winner = early_winner(done, req.n)
        if winner is not None or len(done) >= req.n:
            self._decide(rid, req, early=winner is not None and len(done) < req.n)

    def _check_timeouts(self) -> None:
        with self.lock:
            self._expire(time.monotonic())

    def _expire(self, now: float) -> None:
        for rid, req in list(self.requests.items()):
            if now - req.started > self.timeout_s:
                for i in range(req.n):
                    if i not in req.judgements and i not in req.errors:
                        req.errors[i] = f"no candidate within {self.timeout_s:.0f} s"
                self._decide(rid, req, early=False)

    def _decide(self, rid: str, req: _Request, *, early: bool) -> None:
        if rid in self.decided:
            return
        judgements = [req.judgements.get(i) for i in range(req.n)]
        errors = dict(req.errors)
        for i in range(req.n):
            if judgements[i] is None and i not in errors:
                errors[i] = "cancelled: the answer was already fixed"
        selection = select(rid, judgements, req.n, early_stop=early, errors=errors)
        context = req.context
        vocab = context.vocabulary()
        published = False
        if selection.status == "deployed" and selection.selected is not None:
            chosen = req.drafts[selection.selected]
            winner = judgements[selection.selected]
            assert winner is not None
            try:
                policy = to_policy_set(chosen.policy, vocab)  # the gate, again
                self.policy_pub.publish(
                    Deployment(
                        request_id=rid,
                        user_id=context.user_id,
                        candidate=selection.selected,
                        policy_id=policy.policy_id(),
                        policy=policy,
                        vocabulary=vocab,
                        score=winner.final,
                        decided_at=time.time(),
                    )
                )
                published = True
            except NotDeployable as exc:  # cannot happen for a perfect judgement; never deploy
                self.errors.report(
                    "judge",
                    f"selected candidate refused by the checker: {exc}",
                    kind="internal",
                    request_id=rid,
                )
                selection = selection.model_copy(
                    update={"status": "review_required", "reasons": [str(exc)[:1_900]]}
                )
        if not published:
            best = selection.selected
            self.review_pub.publish(
                ReviewRequired(
                    request_id=rid,
                    user_id=context.user_id,
                    reasons=selection.reasons or ["no candidate reached the maximum score"],
                    best_candidate=best,
                    best_policy=req.drafts[best].policy
                    if best is not None and best in req.drafts
                    else None,
                    best_score=judgements[best].final
                    if best is not None and judgements[best] is not None
                    else None,
                )
            )
        self.selection_pub.publish(selection)
        self.cancel_pub.publish(Cancel(request_id=rid, reason=f"decided: {selection.status}"))
        self.get_logger().info(
            f"request {rid}: {selection.status}, candidate {selection.selected}, S={selection.score}/{selection.max}"
            + (" (early stop)" if early else "")
        )
        self.mark_decided(rid, selection.status)
        self._save_decided()

    # --- persistence ---------------------------------------------------------------------
    def _load_decided(self) -> list[str]:
        if self.store is None or not self.store.is_file():
            return []
        try:
            data = json.loads(self.store.read_text(encoding="utf-8"))
            return [str(r) for r in data][-256:] if isinstance(data, list) else []
        except (OSError, ValueError) as exc:
            self.errors.report(
                str(self.store), f"decided requests not loaded: {exc}", kind="rejected"
            )
            return []

    def _save_decided(self) -> None:
        if self.store is None:
            return
        self.store.parent.mkdir(parents=True, exist_ok=True)
        tmp = self.store.with_suffix(".tmp")
        tmp.write_text(json.dumps(list(self.decided)), encoding="utf-8")
        tmp.replace(self.store)


def main(args: list[str] | None = None) -> int:
    return run_node(Judge, args)


if __name__ == "__main__":
    sys.exit(main())
