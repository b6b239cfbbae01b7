"""The run summary `make demo` prints: what was decided and what the robot then did.

Read entirely from the bag (the recorder saw everything), so the same summary can be made
later for any recorded run: `stretch-pref bag summary BAG`.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from stretch_pref.bags.reader import Bag
from stretch_pref.bags.task_report import format_phase_report, phase_report
from stretch_pref.contracts import Deployment, ReviewRequired, SelectionResult
from stretch_pref.policy.describe import policy_text


def summary(bag: Bag, path: str | Path) -> dict[str, Any]:
    """The summary as data (``--json``)."""
    selections = [p for _, p in bag.payloads("/pref/selection")]
    deployments = [p for _, p in bag.payloads("/pref/policy")]
    reviews = [p for _, p in bag.payloads("/pref/review_required")]
    contexts = [p for _, p in bag.payloads("/pref/context")]
    calls = [p for _, p in bag.payloads("/pref/llm_calls")]
    errors = [p for _, p in bag.payloads("/pref/errors")]
    states = [p for _, p in bag.payloads("/stretch/task_state")]
    out: dict[str, Any] = {"bag": str(path)}
    if contexts:
        c = contexts[-1]
        out["request"] = {
            "request_id": c.get("request_id"),
            "user_id": c.get("user_id"),
            "utterances": len(c.get("feedback") or []),
            "words": sum(len(str(u.get("text", "")).split()) for u in c.get("feedback") or []),
        }
    if selections:
        try:
            out["selection"] = SelectionResult.model_validate(selections[-1]).model_dump(
                mode="json"
            )
        except ValidationError:
            out["selection"] = selections[-1]
    if deployments:
        try:
            out["deployment"] = Deployment.model_validate(deployments[-1]).model_dump(mode="json")
        except ValidationError:
            out["deployment"] = deployments[-1]
    if reviews:
        try:
            out["review"] = ReviewRequired.model_validate(reviews[-1]).model_dump(mode="json")
        except ValidationError:
            out["review"] = reviews[-1]
    out["llm"] = {
        "calls": len(calls),
        "backends": dict(Counter(str(c.get("backend")) for c in calls)),
        "prompt_tokens": sum(int(c.get("prompt_tokens") or 0) for c in calls),
        "completion_tokens": sum(int(c.get("completion_tokens") or 0) for c in calls),
    }
    out["errors"] = len(errors)
    last = states[-1] if states else {}
    measured = last.get("measured") or {}
    out["task"] = {
        "sim_time_s": last.get("stamp"),
        "completed": bool(measured.get("task_complete")),
        "objects_served": measured.get("objects_served"),
        "phases": [p.to_json() for p in phase_report(bag)],
    }
    return out


def format_summary(bag: Bag, path: str | Path) -> str:
    s = summary(bag, path)
    lines = ["stretch_pref run summary"]
    req = s.get("request")
    if req:
        lines.append(
            f"  participant {req['user_id']}, request {req['request_id']}: {req['utterances']} utterance(s), {req['words']} words of feedback"
        )
    sel = s.get("selection")
    if sel:
        cands = sel.get("candidates") or []
        judged = sum(1 for c in cands if c.get("total") is not None)
        early = ", early stop" if sel.get("early_stop") else ""
        if sel.get("status") == "deployed":
            lines.append(
                f"  deployed candidate {sel['selected']}: S = {sel['score']}/{sel['max']} (perfect); "
                f"{judged} of N={sel['n_requested']} candidates judged{early}"
            )
        else:
            lines.append(
                f"  FLAGGED FOR HUMAN REVIEW (nothing deployed); best candidate {sel.get('selected')} S = {sel.get('score')}/{sel.get('max')}"
            )
            lines.extend(f"    - {r}" for r in (sel.get("reasons") or [])[:6])
    llm = s["llm"]
    backends = ", ".join(f"{k} {v}" for k, v in llm["backends"].items()) or "none"
    note = (
        " (the offline backend is a deterministic algorithm, not an LLM)"
        if "offline" in llm["backends"]
        else ""
    )
    lines.append(
        f"  model calls: {llm['calls']} [{backends}], tokens {llm['prompt_tokens']} + {llm['completion_tokens']}{note}"
    )
    dep = s.get("deployment")
    if dep and isinstance(dep.get("policy"), dict):
        from stretch_pref.contracts import PolicySet

        lines.append("  the deployed trees:")
        text = policy_text(PolicySet.model_validate(dep["policy"]), width=70)
        lines.extend("    " + line for line in text.splitlines())
    task = s["task"]
    done = "completed" if task["completed"] else "NOT completed"
    sim_t = task["sim_time_s"]
    lines.append(
        f"  the meal task under it: {done}, {task['objects_served'] or 0:.0f} object(s) served, {sim_t or 0:.1f} s simulated"
    )
    lines.append("  per phase, the levels in force (most time first) and what the robot measured:")
    lines.append(format_phase_report(phase_report(bag)))
    if s["errors"]:
        lines.append(
            f"  {s['errors']} error report(s) on /pref/errors (stretch-pref bag info lists them)"
        )
    lines.append(f"  bag: {s['bag']}")
    return "\n".join(lines)


__all__ = ["format_summary", "summary"]
