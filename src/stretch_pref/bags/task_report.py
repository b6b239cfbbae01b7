"""What the robot did, per task phase, measured from a bag: the levels in force and the
physics (base and arm speed, distance to the user), plus what it said.

Every figure comes from recorded messages: /stretch/task_state (the simulator's
observations, with ``measured`` speeds), /stretch/interaction_params (the levels the
executor set, matched to the state they answer by ``seq``) and /stretch/notification.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field
from typing import Any

from stretch_pref.bags.reader import Bag


@dataclass
class PhaseFigures:
    phase: str
    start_s: float
    end_s: float
    states: int = 0
    max_base_speed: float = 0.0
    max_arm_speed: float = 0.0
    min_distance_to_user: float = float("inf")
    levels: dict[str, dict[str, float]] = field(
        default_factory=lambda: defaultdict(lambda: defaultdict(float))
    )
    fallback_s: float = 0.0
    notifications: list[str] = field(default_factory=list)

    @property
    def duration_s(self) -> float:
        return max(0.0, self.end_s - self.start_s)

    def to_json(self) -> dict[str, Any]:
        return {
            "phase": self.phase,
            "duration_s": round(self.duration_s, 2),
            "states": self.states,
            "max_base_speed": round(self.max_base_speed, 4),
            "max_arm_speed": round(self.max_arm_speed, 4),
            "min_distance_to_user": round(self.min_distance_to_user, 4) if self.states else None,
            "levels": {p: {lv: round(s, 2) for lv, s in d.items()} for p, d in self.levels.items()},
            "safe_fallback_s": round(self.fallback_s, 2),
            "notifications": self.notifications,
        }


def phase_report(bag: Bag) -> list[PhaseFigures]:
    """Per phase, in task order (a phase visited twice, e.g. for a second object, twice)."""
    params_by_seq: dict[int, dict[str, Any]] = {}
    for _, p in bag.payloads("/stretch/interaction_params"):
        if isinstance(p.get("seq"), int):
            params_by_seq[p["seq"]] = p
    states = [
        s
        for _, s in bag.payloads("/stretch/task_state")
        if isinstance(s.get("state"), dict)
        and not (s.get("measured") or {}).get("waiting_to_start")
    ]
    states.sort(key=lambda s: (float(s.get("stamp", 0.0)), int(s.get("seq", 0))))
    phases: list[PhaseFigures] = []
    last: dict[str, Any] | None = None
    for s in states:
        stamp = float(s.get("stamp", 0.0))
        phase = str(s["state"].get("task_phase"))
        if not phases or phases[-1].phase != phase:
            if phases:
                phases[-1].end_s = stamp
            phases.append(PhaseFigures(phase, stamp, stamp))
        cur = phases[-1]
        measured = s.get("measured") or {}
        cur.states += 1
        cur.end_s = stamp
        cur.max_base_speed = max(
            cur.max_base_speed, abs(float(measured.get("base_speed_mps", 0.0)))
        )
        cur.max_arm_speed = max(cur.max_arm_speed, abs(float(measured.get("arm_speed_mps", 0.0))))
        gap = s["state"].get("distance_to_user_m")
        if isinstance(gap, int | float):
            cur.min_distance_to_user = min(cur.min_distance_to_user, float(gap))
        # the levels in force from this state to the next are the answer to this state
        answer = params_by_seq.get(int(s.get("seq", -1)))
        if last is not None:
            dt = stamp - float(last["state"].get("_stamp", stamp))
            prev_answer = last.get("_answer")
            target = last.get("_phase_figures")
            if dt > 0 and target is not None:
                if (
                    prev_answer is None
                    or measured.get("safe_fallback", 0.0) >= 1.0
                    or prev_answer.get("source") != "policy"
                ):
                    target.fallback_s += dt
                for name, level in (prev_answer or {}).get("levels", {}).items():
                    target.levels[name][str(level)] += dt
        last = {"state": {"_stamp": stamp}, "_answer": answer, "_phase_figures": cur}
    for _, n in bag.payloads("/stretch/notification"):
        stamp = float(n.get("stamp", 0.0))
        target = next(
            (p for p in reversed(phases) if p.start_s <= stamp), phases[0] if phases else None
        )
        if target is not None:
            target.notifications.append(str(n.get("text", "")))
    return phases


def format_phase_report(phases: list[PhaseFigures]) -> str:
    if not phases:
        return "  (no task states recorded)"
    params = sorted({p for ph in phases for p in ph.levels})
    short = {
        "movement_speed": "speed",
        "notification_frequency": "notify",
        "standoff_distance": "standoff",
    }
    head = f"  {'phase':<20} {'time':>6}  " + "  ".join(f"{short.get(p, p):<14}" for p in params)
    head += f" {'base max':>9} {'arm max':>8} {'min gap':>8} {'said':>5}"
    lines = [head]
    for ph in phases:
        cells = []
        for p in params:
            spent = ph.levels.get(p, {})
            main = "/".join(lv for lv, _ in sorted(spent.items(), key=lambda kv: -kv[1])) or "-"
            cells.append(f"{main:<14}")
        gap = (
            f"{ph.min_distance_to_user:.2f} m"
            if ph.states and ph.min_distance_to_user != float("inf")
            else "-"
        )
        lines.append(
            f"  {ph.phase:<20} {ph.duration_s:5.1f}s  "
            + "  ".join(cells)
            + f" {ph.max_base_speed:6.3f} m/s {ph.max_arm_speed:5.3f} {gap:>8} {len(ph.notifications):>5}"
        )
    return "\n".join(lines)


__all__ = ["PhaseFigures", "format_phase_report", "phase_report"]
