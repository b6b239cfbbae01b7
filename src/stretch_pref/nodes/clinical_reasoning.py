"""clinical_reasoning: step 1 of the pipeline for every candidate of every request.

For each new context it runs the per-phase prompt chain (occupational profile, then
beliefs, each phase fed forward) for candidates 0..N-1 concurrently, lowest index first,
and publishes each candidate's BeliefSet as soon as it is done. Work on a request stops
when the judge says its answer is fixed (/pref/cancel or /pref/selection).

Parameters: those of every LLM node (see ``stretch_pref.nodes.llm_base``).
Subscriptions:
    /pref/context (std_msgs/String, Context JSON, latched), /pref/cancel (Cancel, latched),
    /pref/selection (SelectionResult, latched).
Publishers:
    /pref/beliefs (std_msgs/String, BeliefSet JSON, reliable, transient local, depth 1000):
        one per candidate; a failed candidate's BeliefSet has no beliefs and an ``error``.
    /pref/llm_calls (LLMCallTrace JSON, reliable stream), /pref/errors, /pref/status.
"""

from __future__ import annotations

import sys

from stretch_pref.contracts import BeliefSet, Context
from stretch_pref.nodes.common import JsonPublisher, run_node
from stretch_pref.nodes.llm_base import LLMNode


class ClinicalReasoning(LLMNode):
    """The reasoning node (see the module docstring for its interface)."""

    def __init__(self) -> None:
        super().__init__("clinical_reasoning")
        self.beliefs_pub = JsonPublisher(self, "/pref/beliefs")
        self.status.announce("ready", self.settings.reasoning_model)

    def on_context(self, context: Context) -> None:
        rid = context.request_id
        assert rid is not None
        if rid in self.decided:
            return
        try:
            env = self.env_for(context)
        except Exception as exc:
            self.errors.report(
                "/pref/context", f"cannot start request: {exc}", kind="internal", request_id=rid
            )
            return
        n = self.n_candidates(context)
        self.get_logger().info(
            f"request {rid}: reasoning for {n} candidate(s) with {self.settings.reasoning_model}"
        )
        for i in range(n):
            self.submit(rid, self._reason(env, rid, i))

    async def _reason(self, env: object, rid: str, index: int) -> None:
        from stretch_pref.llm.errors import LLMCallError
        from stretch_pref.pipeline.reasoning import reason

        try:
            beliefs = await reason(env, index)  # type: ignore[arg-type]
        except LLMCallError as exc:
            if rid in self.decided:
                return
            self.errors.report("llm", f"candidate {index}: {exc}", kind="llm_error", request_id=rid)
            beliefs = BeliefSet(request_id=rid, candidate=index, error=str(exc)[:1_900])
        if rid not in self.decided:
            self.beliefs_pub.publish(beliefs)


def main(args: list[str] | None = None) -> int:
    return run_node(ClinicalReasoning, args)


if __name__ == "__main__":
    sys.exit(main())
