"""policy_mapping: step 2, each candidate's belief list into a policy set of decision trees.

Parameters: those of every LLM node (see ``stretch_pref.nodes.llm_base``).
Subscriptions:
    /pref/beliefs (std_msgs/String, BeliefSet JSON, reliable, transient local),
    /pref/context (Context, latched: the vocabulary the trees must use),
    /pref/cancel (Cancel, latched), /pref/selection (SelectionResult, latched).
Publishers:
    /pref/candidates (std_msgs/String, Candidate JSON, reliable, transient local, depth
        1000): the draft policy of candidate i, or an empty one with ``error``.
    /pref/llm_calls (LLMCallTrace JSON), /pref/errors, /pref/status.
"""

from __future__ import annotations

import sys

from stretch_pref.contracts import BeliefSet, Candidate, Context, PolicyDraft
from stretch_pref.nodes.common import JsonPublisher, json_subscription, run_node
from stretch_pref.nodes.llm_base import LLMNode, hold_for_later


class PolicyMapping(LLMNode):
    """The mapping node (see the module docstring for its interface)."""

    def __init__(self) -> None:
        super().__init__("policy_mapping")
        self.candidates_pub = JsonPublisher(self, "/pref/candidates")
        self.pending: dict[str, list[BeliefSet]] = {}
        self.seen: set[tuple[str, int]] = set()
        json_subscription(self, "/pref/beliefs", BeliefSet, self.on_beliefs, self.errors)
        self.status.announce("ready", self.settings.reasoning_model)

    def on_context(self, context: Context) -> None:
        for beliefs in self.pending.pop(context.request_id or "", []):
            self.on_beliefs(beliefs)

    def on_decided(self, request_id: str) -> None:
        self.pending.pop(request_id, None)

    def on_beliefs(self, beliefs: BeliefSet) -> None:
        rid, key = beliefs.request_id, (beliefs.request_id, beliefs.candidate)
        if rid in self.decided or key in self.seen:
            return
        context = self.contexts.get(rid)
        if context is None:  # the context has not arrived yet
            hold_for_later(self.pending, rid, beliefs)
            return
        if beliefs.candidate >= self.n_candidates(context):
            self.errors.report(
                "/pref/beliefs",
                f"candidate {beliefs.candidate} beyond N",
                kind="rejected",
                request_id=rid,
            )
            return
        self.seen.add(key)
        if beliefs.error:
            self._publish(
                Candidate(
                    request_id=rid,
                    candidate=beliefs.candidate,
                    policy=PolicyDraft(trees=[]),
                    error=beliefs.error,
                )
            )
            return
        self.submit(rid, self._map(self.env_for(context), beliefs))

    async def _map(self, env: object, beliefs: BeliefSet) -> None:
        from stretch_pref.llm.errors import LLMCallError
        from stretch_pref.pipeline.mapping import map_policy

        rid = beliefs.request_id
        try:
            draft = await map_policy(env, beliefs)  # type: ignore[arg-type]
            out = Candidate(
                request_id=rid,
                candidate=beliefs.candidate,
                policy=draft,
                backend=beliefs.backend,
                model=beliefs.model,
            )
        except LLMCallError as exc:
            self.errors.report(
                "llm", f"candidate {beliefs.candidate}: {exc}", kind="llm_error", request_id=rid
            )
            out = Candidate(
                request_id=rid,
                candidate=beliefs.candidate,
                policy=PolicyDraft(trees=[]),
                error=str(exc)[:1_900],
            )
        self._publish(out)

    def _publish(self, candidate: Candidate) -> None:
        if candidate.request_id not in self.decided:
            self.candidates_pub.publish(candidate)


def main(args: list[str] | None = None) -> int:
    return run_node(PolicyMapping, args)


if __name__ == "__main__":
    sys.exit(main())
