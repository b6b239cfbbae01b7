"""`bag info`: what a bag holds, like ``ros2 bag info``, plus what matters here.

Besides duration, topics, types, counts and QoS: the personalization requests, their
candidates and judge scores, the deployed policy or the review flag, the LLM calls with
their tokens, the errors reported, and the task as the robot ran it. Payloads are read as
plain JSON (not strict models), so redacted or partly invalid bags still summarize.
"""

from __future__ import annotations

import json
from collections import Counter, defaultdict
from datetime import UTC, datetime
from typing import Any

from stretch_pref.bags.qos import describe
from stretch_pref.bags.reader import Bag

#: Errors listed in full (the rest are counted).
MAX_LISTED_ERRORS = 10


def summarize(bag: Bag) -> dict[str, Any]:
    """Everything `bag info` shows, as JSON-ready data."""
    duration = bag.duration_s
    out: dict[str, Any] = {
        "path": str(bag.path),
        "storage": bag.storage,
        "files": [f.name for f in bag.files],
        "size_bytes": bag.size_bytes,
        "duration_s": round(duration, 3),
        "start": _iso(bag.start_ns),
        "end": _iso(bag.end_ns),
        "messages": bag.message_count,
        "topics": [
            {
                "name": t.name,
                "type": t.msgtype,
                "count": t.count,
                "rate_hz": round(t.count / duration, 2) if duration > 0 else None,
                "qos": describe(t.qos[0]) if t.qos else "",
                "publishers": len(t.qos),
            }
            for t in sorted(bag.topics.values(), key=lambda t: t.name)
        ],
        "recorder": _recorder(bag),
    }
    out["requests"] = _requests(bag)
    out["llm"] = _llm(bag)
    out["errors"] = _errors(bag)
    out["task"] = _task(bag)
    invalid = {
        name: n
        for name, t in bag.topics.items()
        if t.msgtype == "std_msgs/msg/String"
        and (n := sum(1 for m in bag.json_messages(name) if m.payload is None))
    }
    out["invalid_json"] = invalid
    return out


def _iso(ns: int) -> str | None:
    if not ns:
        return None
    return datetime.fromtimestamp(ns / 1e9, tz=UTC).isoformat(timespec="milliseconds")


def _recorder(bag: Bag) -> dict[str, Any]:
    data = bag.custom_data()
    out: dict[str, Any] = {}
    for key, value in data.items():
        try:
            out[key.removeprefix("stretch_pref.")] = json.loads(value)
        except ValueError:
            out[key] = value
    return out


def _requests(bag: Bag) -> list[dict[str, Any]]:
    reqs: dict[str, dict[str, Any]] = {}

    def req(rid: Any) -> dict[str, Any]:
        key = str(rid) if rid else "(none)"
        return reqs.setdefault(
            key,
            {
                "request_id": key,
                "user_id": None,
                "feedback": 0,
                "candidates": [],
                "judgements": {},
                "outcome": None,
            },
        )

    for _, ctx in bag.payloads("/pref/context"):
        r = req(ctx.get("request_id"))
        r["user_id"] = ctx.get("user_id")
        r["feedback"] = len(ctx.get("feedback") or [])
    for _, cand in bag.payloads("/pref/candidates"):
        r = req(cand.get("request_id"))
        if cand.get("candidate") not in r["candidates"]:
            r["candidates"].append(cand.get("candidate"))
    for _, j in bag.payloads("/pref/judgements"):
        final = j.get("final") or {}
        r = req(j.get("request_id"))
        if j.get("candidate") not in r["candidates"]:  # judged though its draft was not recorded
            r["candidates"].append(j.get("candidate"))
        r["judgements"][str(j.get("candidate"))] = {
            "score": final.get("total"),
            "max": final.get("max"),
            "checker": (j.get("checker") or {}).get("total"),
            "llm": (j.get("llm") or {}).get("total"),
            "error": j.get("error") or "",
        }
    for _, sel in bag.payloads("/pref/selection"):
        r = req(sel.get("request_id"))
        r["selection"] = {
            "status": sel.get("status"),
            "selected": sel.get("selected"),
            "score": sel.get("score"),
            "max": sel.get("max"),
            "n_requested": sel.get("n_requested"),
            "early_stop": sel.get("early_stop"),
        }
    for _, dep in bag.payloads("/pref/policy"):
        score = dep.get("score") or {}
        policy = dep.get("policy") or {}
        req(dep.get("request_id"))["outcome"] = {
            "status": "deployed",
            "policy_id": dep.get("policy_id"),
            "candidate": dep.get("candidate"),
            "score": score.get("total"),
            "max": score.get("max"),
            "trees": [t.get("parameter") for t in policy.get("trees") or []],
        }
    for _, rev in bag.payloads("/pref/review_required"):
        score = rev.get("best_score") or {}
        req(rev.get("request_id"))["outcome"] = {
            "status": "review_required",
            "reasons": rev.get("reasons") or [],
            "best_candidate": rev.get("best_candidate"),
            "score": score.get("total"),
            "max": score.get("max"),
        }
    for r in reqs.values():
        r["candidates"].sort(key=lambda c: (c is None, c))
    return [r for k, r in sorted(reqs.items()) if k != "(none)" or any(_filled(r))]


def _filled(r: dict[str, Any]) -> list[Any]:
    return [r["candidates"], r["judgements"], r["outcome"], r.get("selection")]


def _llm(bag: Bag) -> dict[str, Any]:
    calls = [c for _, c in bag.payloads("/pref/llm_calls")]
    by: dict[str, dict[str, Any]] = defaultdict(
        lambda: {"calls": 0, "prompt_tokens": 0, "completion_tokens": 0, "latency_s": 0.0}
    )
    outcomes: Counter[str] = Counter()
    for c in calls:
        key = f"{c.get('step', '?')} {c.get('model', '?')}"
        row = by[key]
        row["calls"] += 1
        row["prompt_tokens"] += _int(c.get("prompt_tokens"))
        row["completion_tokens"] += _int(c.get("completion_tokens"))
        row["latency_s"] = round(row["latency_s"] + float(c.get("latency_s") or 0.0), 3)
        outcomes[str(c.get("outcome", "?"))] += 1
    return {
        "calls": len(calls),
        "prompt_tokens": sum(r["prompt_tokens"] for r in by.values()),
        "completion_tokens": sum(r["completion_tokens"] for r in by.values()),
        "outcomes": dict(outcomes),
        "by_step_model": dict(sorted(by.items())),
    }


def _int(v: Any) -> int:
    return v if isinstance(v, int) and not isinstance(v, bool) else 0


def _errors(bag: Bag) -> dict[str, Any]:
    errors = [e for _, e in bag.payloads("/pref/errors")]
    kinds = Counter(f"{e.get('node', '?')}: {e.get('kind', '?')}" for e in errors)
    return {
        "count": len(errors),
        "by_node_kind": dict(sorted(kinds.items())),
        "first": [
            {k: e.get(k) for k in ("node", "source", "kind", "message")}
            for e in errors[:MAX_LISTED_ERRORS]
        ],
    }


def _task(bag: Bag) -> dict[str, Any]:
    phases: list[dict[str, Any]] = []
    states = 0
    for log_ns, s in bag.payloads("/stretch/task_state"):
        states += 1
        phase = (s.get("state") or {}).get("task_phase")
        if not phases or phases[-1]["phase"] != phase:
            phases.append({"phase": phase, "start_s": round((log_ns - bag.start_ns) / 1e9, 3)})
            phases[-1]["states"] = 0
        phases[-1]["states"] += 1
    sources = Counter(str(p.get("source")) for _, p in bag.payloads("/stretch/interaction_params"))
    notes = [n for _, n in bag.payloads("/stretch/notification")]
    return {
        "task_states": states,
        "phases": phases,
        "interaction_params": dict(sources),
        "notifications": len(notes),
        "notification_reasons": dict(Counter(str(n.get("reason")) for n in notes)),
    }


def format_info(info: dict[str, Any]) -> str:
    """The human form, laid out like ``ros2 bag info``."""
    lines = [
        f"Files:             {', '.join(info['files'])}",
        f"Bag size:          {_size(info['size_bytes'])}",
        f"Storage id:        {info['storage']}",
        f"Duration:          {info['duration_s']:.3f}s",
        f"Start:             {info['start']}",
        f"End:               {info['end']}",
        f"Messages:          {info['messages']}",
        "Topic information:",
    ]
    width = max((len(t["name"]) for t in info["topics"]), default=10)
    for t in info["topics"]:
        rate = f"{t['rate_hz']:.1f} Hz" if t["rate_hz"] else "-"
        lines.append(
            f"  {t['name']:<{width}}  {t['type']:<28} {t['count']:>7}  {rate:>9}  {t['qos']}"
        )
    redacted = (info["recorder"].get("recorder") or {}).get("redacted")
    if redacted:
        lines.append(f"Redacted:          {', '.join(redacted)}")
    if "recovered" in info["recorder"]:
        rec = info["recorder"]["recovered"]
        lines.append(
            f"Recovered:         {rec.get('messages')} messages, {rec.get('lost_bytes')} bytes lost"
        )
    lines.append("Personalization:")
    if not info["requests"]:
        lines.append("  (no requests)")
    for r in info["requests"]:
        lines.append(
            f"  request {r['request_id']}  user {r['user_id']}  feedback {r['feedback']}  "
            f"candidates {len(r['candidates'])}"
        )
        for cand, j in sorted(r["judgements"].items(), key=lambda kv: _sort_key(kv[0])):
            err = f"  ({j['error']})" if j["error"] else ""
            llm = f"  llm {j['llm']}" if j["llm"] is not None else ""
            lines.append(
                f"    candidate {cand:>3}: {j['score']}/{j['max']}  checker {j['checker']}{llm}{err}"
            )
        sel = r.get("selection")
        if sel:
            stop = ", early stop" if sel.get("early_stop") else ""
            lines.append(
                f"    selection: {sel['status']} candidate {sel['selected']} "
                f"({sel['score']}/{sel['max']}, N={sel['n_requested']}{stop})"
            )
        out = r["outcome"]
        if out is None:
            lines.append("    outcome: none recorded")
        elif out["status"] == "deployed":
            lines.append(
                f"    deployed: policy {out['policy_id']} candidate {out['candidate']} "
                f"({out['score']}/{out['max']}) trees {', '.join(map(str, out['trees']))}"
            )
        else:
            lines.append(f"    REVIEW REQUIRED: {'; '.join(map(str, out['reasons']))}")
    llm = info["llm"]
    lines.append(
        f"LLM calls:         {llm['calls']}  (tokens: {llm['prompt_tokens']} prompt, "
        f"{llm['completion_tokens']} completion)"
    )
    for key, row in llm["by_step_model"].items():
        lines.append(
            f"  {key:<40} {row['calls']:>5} calls  {row['prompt_tokens']:>8} + "
            f"{row['completion_tokens']:>7} tokens  {row['latency_s']:.2f}s"
        )
    err = info["errors"]
    lines.append(f"Errors:            {err['count']}")
    for e in err["first"]:
        lines.append(f"  [{e['node']}] {e['kind']} on {e['source']}: {e['message']}")
    if err["count"] > len(err["first"]):
        lines.append(f"  ... and {err['count'] - len(err['first'])} more")
    task = info["task"]
    lines.append(
        f"Task:              {task['task_states']} states, {task['notifications']} notifications, "
        f"interaction params {task['interaction_params']}"
    )
    for p in task["phases"]:
        lines.append(f"  {p['start_s']:>9.3f}s  {p['phase']}  ({p['states']} states)")
    if info["invalid_json"]:
        lines.append(f"Invalid JSON:      {info['invalid_json']}")
    return "\n".join(lines)


def _sort_key(cand: str) -> tuple[int, str]:
    return (int(cand), "") if cand.lstrip("-").isdigit() else (1 << 30, cand)


def _size(n: int) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.1f} {unit}" if unit != "B" else f"{n} B"
        n /= 1024  # type: ignore[assignment]
    return f"{n} B"


__all__ = ["format_info", "summarize"]
