"""`bag rerun`: the personalization of a bag run again, to check it is reproducible.

From the bag: the request's context (/pref/context), every LLM call it made
(/pref/llm_calls) and what was deployed (/pref/policy) or flagged (/pref/review_required).
Without a model the pipeline runs on the recorded calls alone (``llm.replay``: a prompt
that differs is an error, never a new call) and the policy that comes out must equal the
recorded one byte for byte. With ``model`` the same context goes to another model, to
compare what it makes of it. Imports the pipeline (and so litellm) only when run.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

from pydantic import ValidationError

from stretch_pref.bags.reader import Bag
from stretch_pref.bags.redact import REDACTED
from stretch_pref.contracts import Context, LLMCallTrace, PersonalizationResult, one_line_error
from stretch_pref.errors import InputError


@dataclass
class RecordedRun:
    """One request as the bag holds it."""

    request_id: str
    context: Context
    traces: list[LLMCallTrace]
    deployment: dict[str, Any] | None
    review: dict[str, Any] | None
    n_requested: int | None

    @property
    def status(self) -> str:
        if self.deployment is not None:
            return "deployed"
        return "review_required" if self.review is not None else "none"

    @property
    def policy(self) -> dict[str, Any] | None:
        return (self.deployment or {}).get("policy")


def canonical(policy: dict[str, Any] | None) -> str:
    """The bytes two policies are compared on: sorted keys, no spaces, UTF-8."""
    return json.dumps(policy, sort_keys=True, separators=(",", ":"), ensure_ascii=False)


def recorded_run(bag: Bag, request_id: str | None = None) -> RecordedRun:
    """The request ``request_id`` (or the bag's only / last one); InputError if unusable."""
    contexts = [
        (m.log_ns, m.text, m.payload)
        for m in bag.json_messages("/pref/context")
        if isinstance(m.payload, dict)
    ]
    if not contexts:
        raise InputError(f"{bag.path}: no /pref/context recorded: nothing to re-run")
    if request_id is None:
        _, text, payload = contexts[-1]
    else:
        found = [c for c in contexts if c[2].get("request_id") == request_id]
        if not found:
            ids = sorted({str(c[2].get("request_id")) for c in contexts})
            raise InputError(f"{bag.path}: no request {request_id} (recorded: {', '.join(ids)})")
        _, text, payload = found[-1]
    if REDACTED in text:
        raise InputError(f"{bag.path}: the context was redacted in this bag: it cannot be re-run")
    try:
        context = Context.model_validate(payload)
    except ValidationError as exc:
        raise InputError(f"{bag.path}: recorded context: {one_line_error(exc, 'context')}") from exc
    rid = context.request_id or request_id or ""
    traces: list[LLMCallTrace] = []
    for m in bag.json_messages("/pref/llm_calls"):
        if not isinstance(m.payload, dict) or m.payload.get("request_id") != rid:
            continue
        if REDACTED in m.text:
            raise InputError(f"{bag.path}: the LLM calls were redacted in this bag: cannot replay")
        try:
            traces.append(LLMCallTrace.model_validate(m.payload))
        except ValidationError as exc:
            raise InputError(
                f"{bag.path}: recorded LLM call: {one_line_error(exc, 'trace')}"
            ) from exc
    deployment = next(
        (p for _, p in reversed(bag.payloads("/pref/policy")) if p.get("request_id") == rid), None
    )
    review = next(
        (
            p
            for _, p in reversed(bag.payloads("/pref/review_required"))
            if p.get("request_id") == rid
        ),
        None,
    )
    n = next(
        (
            p.get("n_requested")
            for _, p in bag.payloads("/pref/selection")
            if p.get("request_id") == rid
        ),
        None,
    )
    return RecordedRun(rid, context, traces, deployment, review, n if isinstance(n, int) else None)


def rerun(
    recorded: RecordedRun, *, model: str | None = None, judge_model: str | None = None
) -> tuple[dict[str, Any], PersonalizationResult]:
    """Run the recorded context again: on the recorded calls, or on ``model``."""
    from stretch_pref.llm.replay import ReplayStore
    from stretch_pref.pipeline.settings import Settings

    replaying = model is None
    if replaying:
        store = ReplayStore(recorded.traces)
        if not store.recorded:  # checked before the pipeline (and litellm) is imported
            raise InputError("the bag holds no replayable LLM calls for this request")
        settings = Settings(
            replay=store, n_candidates=recorded.n_requested, judge_model=judge_model
        )
    else:
        settings = Settings(model=model, judge_model=judge_model, n_candidates=recorded.n_requested)
    from stretch_pref.llm.errors import LLMCallError
    from stretch_pref.pipeline.personalize import run_personalization

    try:
        result = run_personalization(recorded.context, settings)
    except LLMCallError as exc:
        why = " ".join(str(exc).split())
        raise InputError(f"the recorded LLM calls do not replay this run: {why}") from exc
    new_policy = result.policy.model_dump(mode="json") if result.policy is not None else None
    same_bytes = canonical(new_policy) == canonical(recorded.policy)
    report: dict[str, Any] = {
        "request_id": recorded.request_id,
        "mode": "replay" if replaying else f"model {model}",
        "recorded": {
            "status": recorded.status,
            "policy_id": (recorded.deployment or {}).get("policy_id"),
            "candidate": (recorded.deployment or {}).get("candidate"),
            "llm_calls": len(recorded.traces),
        },
        "rerun": {
            "status": result.status,
            "policy_id": result.policy_id or None,
            "candidate": result.selection.selected,
            "score": result.selection.score,
            "max": result.selection.max,
            "llm_calls": result.usage.calls,
        },
        "same_status": result.status == recorded.status,
        "same_policy": same_bytes,
        "trees": _tree_diff(recorded.policy, new_policy),
    }
    report["reproduced"] = report["same_status"] and same_bytes
    return report, result


def _tree_diff(old: dict[str, Any] | None, new: dict[str, Any] | None) -> dict[str, str]:
    """Per parameter: "same", "different", "only recorded" or "only rerun"."""
    a = {t.get("parameter"): canonical(t) for t in (old or {}).get("trees", [])}
    b = {t.get("parameter"): canonical(t) for t in (new or {}).get("trees", [])}
    out = {}
    for name in sorted(set(a) | set(b), key=str):
        if name not in b:
            out[str(name)] = "only recorded"
        elif name not in a:
            out[str(name)] = "only rerun"
        else:
            out[str(name)] = "same" if a[name] == b[name] else "different"
    return out


def format_rerun(report: dict[str, Any]) -> str:
    rec, new = report["recorded"], report["rerun"]
    if report["mode"] == "replay":
        verdict = (
            "REPRODUCED: the same policy, byte for byte"
            if report["reproduced"]
            else "NOT REPRODUCED: the recorded calls give another outcome"
        )
    else:
        verdict = (
            f"SAME: {report['mode']} gives the recorded policy, byte for byte"
            if report["reproduced"]
            else f"DIFFERENT: {report['mode']} does not give the recorded outcome"
        )
    lines = [
        f"request {report['request_id']} ({report['mode']})",
        f"  recorded: {rec['status']} policy {rec['policy_id']} candidate {rec['candidate']} "
        f"({rec['llm_calls']} LLM calls in the bag)",
        f"  rerun:    {new['status']} policy {new['policy_id']} candidate {new['candidate']} "
        f"({new['score']}/{new['max']}, {new['llm_calls']} calls)",
    ]
    lines += [f"  {name}: {state}" for name, state in report["trees"].items()]
    lines.append(verdict)
    return "\n".join(lines)


__all__ = ["RecordedRun", "canonical", "format_rerun", "recorded_run", "rerun"]
