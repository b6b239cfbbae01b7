"""`bag replay-policy`: a counterfactual, offline. The recorded task states go through
another policy set; where its levels differ from the recorded interaction parameters,
say where (phase, time, state), how (recorded level -> new level) and why (both tree
paths).

Each recorded task state is paired with the interaction parameters that answered it
(same ``seq``), or else with the ones in force when it arrived (the last logged before).
"""

from __future__ import annotations

from collections import defaultdict
from typing import Any

from stretch_pref.bags.reader import Bag
from stretch_pref.policy.engine import CompiledPolicy


def path_text(path: list[dict[str, Any]], level: str | None) -> str:
    """A tree path as one line: ``carrying_object eq true? yes > ... => high``."""
    steps = [
        f"{s.get('variable')} {s.get('op')} {_value(s.get('value'))}? "
        f"{'yes' if s.get('answer') else 'no'}"
        for s in path
    ]
    return " > ".join([*steps, f"=> {level}"]) if steps else f"=> {level}"


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    return str(v)


def compare(bag: Bag, policy: CompiledPolicy, *, include_fallback: bool = False) -> dict[str, Any]:
    """Every recorded task state through ``policy``, against what was recorded.

    States the recorded run answered with the safe levels (no policy deployed yet, or the
    executor away) are counted in ``not_under_policy`` and left out, unless
    ``include_fallback``: they differ from any policy by construction.
    """
    params = bag.payloads("/stretch/interaction_params")
    by_seq = {p.get("seq"): p for _, p in params}
    states = bag.payloads("/stretch/task_state")
    by_phase: dict[str, dict[str, dict[str, Any]]] = defaultdict(dict)
    spans: list[dict[str, Any]] = []
    open_spans: dict[str, dict[str, Any]] = {}
    compared = unmatched = differing_states = differences = not_under_policy = 0
    k = 0  # index into params: the last logged at or before the current state
    for log_ns, state in states:
        while k + 1 < len(params) and params[k + 1][0] <= log_ns:
            k += 1
        recorded = by_seq.get(state.get("seq"))
        if recorded is None and params and params[k][0] <= log_ns:
            recorded = params[k][1]
        values = state.get("state") or {}
        phase = str(values.get("task_phase"))
        t = round((log_ns - bag.start_ns) / 1e9, 3)
        if recorded is None:
            unmatched += 1
            continue
        if recorded.get("source") != "policy" and not include_fallback:
            not_under_policy += 1
            continue
        compared += 1
        rec_levels = recorded.get("levels") or {}
        rec_paths = {
            d.get("parameter"): d.get("path") or [] for d in recorded.get("decisions") or []
        }
        new = policy.decide(values)
        any_diff = False
        for name, decision in new.items():
            cell = by_phase[phase].setdefault(
                name, {"states": 0, "differing": 0, "changes": {}, "examples": []}
            )
            cell["states"] += 1
            rec_level = rec_levels.get(name)
            if rec_level == decision.level:
                open_spans.pop(name, None)
                continue
            any_diff = True
            differences += 1
            cell["differing"] += 1
            change = f"{rec_level} -> {decision.level}"
            cell["changes"][change] = cell["changes"].get(change, 0) + 1
            rec_path = path_text(rec_paths.get(name, []), rec_level)
            new_path = path_text([s.model_dump(mode="json") for s in decision.path], decision.level)
            if len(cell["examples"]) < 3 and all(
                e["new_path"] != new_path or e["recorded_path"] != rec_path
                for e in cell["examples"]
            ):
                cell["examples"].append(
                    {
                        "seq": state.get("seq"),
                        "t_s": t,
                        "recorded_path": rec_path,
                        "new_path": new_path,
                    }
                )
            key = (phase, rec_level, decision.level, recorded.get("source"))
            span = open_spans.get(name)
            if span is not None and span["_key"] == key:
                span["end_s"], span["states"], span["last_seq"] = (
                    t,
                    span["states"] + 1,
                    state.get("seq"),
                )
            else:
                span = {
                    "_key": key,
                    "parameter": name,
                    "phase": phase,
                    "recorded": rec_level,
                    "new": decision.level,
                    "recorded_source": recorded.get("source"),
                    "start_s": t,
                    "end_s": t,
                    "first_seq": state.get("seq"),
                    "last_seq": state.get("seq"),
                    "states": 1,
                    "recorded_path": rec_path,
                    "new_path": new_path,
                    "fallback": decision.fallback,
                }
                spans.append(span)
                open_spans[name] = span
        differing_states += any_diff
    for span in spans:
        span.pop("_key", None)
    return {
        "bag": str(bag.path),
        "policy_id": policy.policy_id,
        "states": len(states),
        "compared": compared,
        "unmatched": unmatched,
        "not_under_policy": not_under_policy,
        "differing_states": differing_states,
        "differences": differences,
        "by_phase": {phase: dict(cells) for phase, cells in by_phase.items()},
        "spans": spans,
    }


def format_comparison(result: dict[str, Any]) -> str:
    """The human form: a verdict, then per phase and parameter, then each span of states."""
    lines = [
        f"policy {result['policy_id']} against {result['bag']}",
        f"{result['states']} task states, {result['compared']} with recorded parameters, "
        f"{result['differing_states']} where the decisions differ",
    ]
    if result["unmatched"]:
        lines.append(f"({result['unmatched']} states had no interaction parameters to compare)")
    if not result["differing_states"]:
        lines.append("no differences: this policy decides as the recorded one did")
        return "\n".join(lines)
    lines.append("per phase:")
    for phase, cells in result["by_phase"].items():
        diffs = {n: c for n, c in cells.items() if c["differing"]}
        if not diffs:
            lines.append(f"  {phase}: same")
            continue
        for name, c in diffs.items():
            changes = ", ".join(f"{k} ({v})" for k, v in c["changes"].items())
            lines.append(f"  {phase}: {name} differs in {c['differing']}/{c['states']}: {changes}")
            for e in c["examples"]:
                lines.append(f"      recorded: {e['recorded_path']}")
                lines.append(f"      new:      {e['new_path']}")
    lines.append("spans:")
    for s in result["spans"]:
        lines.append(
            f"  {s['start_s']:>8.3f}-{s['end_s']:.3f}s  {s['phase']:<18} {s['parameter']:<24} "
            f"{s['recorded']} -> {s['new']}  ({s['states']} states, seq {s['first_seq']}-{s['last_seq']})"
        )
    return "\n".join(lines)


__all__ = ["compare", "format_comparison", "path_text"]
