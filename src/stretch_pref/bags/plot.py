"""`plot`: a run's timeline as a picture (PNG or SVG).

From top to bottom on one time axis (seconds since the bag started, log time): the task
phase, the level in force of each interaction parameter, the base speed, the distance to
the user, and the robot's notifications (marked on every lane, their text on hover).
Base speed is TaskState.measured["base_speed_mps"] where the simulator reports it, else
the /odom twist; distance is the state's distance_to_user_m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from stretch_pref.bags.draw import Canvas, text_width
from stretch_pref.bags.reader import Bag
from stretch_pref.errors import InputError

WIDTH = 1200
LEFT = 210
LABEL_X = LEFT - 52  # lane names end here; axis labels sit between them and the lane
RIGHT = 30
PHASE_COLOURS = (
    "#bbdefb",
    "#c8e6c9",
    "#ffe0b2",
    "#f8bbd0",
    "#d1c4e9",
    "#b2ebf2",
    "#f0f4c3",
    "#d7ccc8",
)
LEVEL_LINE = "#1565c0"
NOTE_COLOUR = "#e65100"
SPEED_ZONE_M = 1.0  # within 1 m of the user the base never exceeds 0.15 m/s


@dataclass
class Timeline:
    """The series a plot draws, in seconds since the bag's start."""

    t0: float
    t1: float
    phases: list[tuple[float, float, str]] = field(default_factory=list)
    levels: dict[str, list[tuple[float, str]]] = field(default_factory=dict)
    level_names: dict[str, list[str]] = field(default_factory=dict)
    speed: list[tuple[float, float]] = field(default_factory=list)
    distance: list[tuple[float, float]] = field(default_factory=list)
    notifications: list[tuple[float, str, str]] = field(default_factory=list)
    title: str = ""


def timeline(bag: Bag) -> Timeline:
    """Extract the series from a bag; InputError if it holds no task states."""
    start = bag.start_ns

    def sec(ns: int) -> float:
        return (ns - start) / 1e9

    states = bag.payloads("/stretch/task_state")
    if not states:
        raise InputError(f"{bag.path}: no /stretch/task_state messages, nothing to plot")
    tl = Timeline(t0=sec(states[0][0]), t1=sec(states[-1][0]))
    measured_speed = False
    for ns, s in states:
        t, values, measured = sec(ns), s.get("state") or {}, s.get("measured") or {}
        phase = str(values.get("task_phase", "?"))
        if tl.phases and tl.phases[-1][2] == phase:
            tl.phases[-1] = (tl.phases[-1][0], t, phase)
        else:
            if tl.phases:
                tl.phases[-1] = (tl.phases[-1][0], t, tl.phases[-1][2])
            tl.phases.append((t, t, phase))
        dist = values.get("distance_to_user_m", measured.get("distance_to_user_m"))
        if _number(dist):
            tl.distance.append((t, float(dist)))
        if _number(measured.get("base_speed_mps")):
            measured_speed = True
            tl.speed.append((t, float(measured["base_speed_mps"])))
    if not measured_speed and "/odom" in bag.topics:
        for msg in bag.messages(["/odom"]):
            tw = bag.decode(msg).twist.twist.linear
            tl.speed.append((sec(msg.log_ns), math.hypot(tw.x, tw.y)))
    for ns, p in bag.payloads("/stretch/interaction_params"):
        for name, level in (p.get("levels") or {}).items():
            tl.levels.setdefault(name, []).append((sec(ns), str(level)))
    for _, dep in bag.payloads("/pref/policy"):
        vocab = dep.get("vocabulary") or {}
        for param in vocab.get("parameters") or []:
            tl.level_names[str(param.get("name"))] = [str(x) for x in param.get("levels") or []]
        tl.title = f"policy {dep.get('policy_id')} (request {dep.get('request_id')})"
    for ns, n in bag.payloads("/stretch/notification"):
        tl.notifications.append((sec(ns), str(n.get("text", "")), str(n.get("reason", ""))))
    for name, series in tl.levels.items():
        if name not in tl.level_names:
            tl.level_names[name] = sorted({lv for _, lv in series}, key=_level_order)
    tl.t1 = max([tl.t1, *(t for series in tl.levels.values() for t, _ in series[-1:])])
    return tl


def _number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _level_order(level: str) -> tuple[int, str]:
    order = {"low": 0, "medium": 1, "high": 2}
    return (order.get(level, 3), level)


def _ticks(lo: float, hi: float, n: int = 6) -> list[float]:
    span = max(hi - lo, 1e-9)
    raw = span / n
    mag = 10 ** math.floor(math.log10(raw))
    step = next(m * mag for m in (1, 2, 2.5, 5, 10) if m * mag >= raw)
    first = math.ceil(lo / step) * step
    return [round(first + i * step, 6) for i in range(int((hi - first) / step) + 1)]


def plot_timeline(tl: Timeline, bag_name: str = "") -> Canvas:
    """Lay the timeline out on a canvas (1200 px wide)."""
    lanes = list(tl.levels)
    height = 70 + 36 + 56 * len(lanes) + 2 * 150 + 36 + 50
    c = Canvas(WIDTH, height)
    x0, x1 = LEFT, WIDTH - RIGHT
    span = max(tl.t1 - tl.t0, 1e-6)

    def sx(t: float) -> float:
        return x0 + (t - tl.t0) / span * (x1 - x0)

    c.text(20, 28, f"{bag_name}  {tl.t1 - tl.t0:.1f} s of task", size=16, bold=True)
    if tl.title:
        c.text(20, 48, tl.title, size=11, fill="#555555")
    y = 64
    # phases
    c.text(LABEL_X, y + 20, "task phase", size=11, anchor="end", bold=True)
    for i, (a, b, phase) in enumerate(tl.phases):
        b = tl.phases[i + 1][0] if i + 1 < len(tl.phases) else max(b, tl.t1)
        colour = PHASE_COLOURS[i % len(PHASE_COLOURS)]
        c.rect(
            sx(a),
            y,
            max(1.0, sx(b) - sx(a)),
            28,
            fill=colour,
            stroke="#ffffff",
            title=f"{phase}: {a:.2f}-{b:.2f} s",
        )
        label = phase.replace("_", " ")
        if text_width(label, 10) < sx(b) - sx(a) - 4:
            c.text((sx(a) + sx(b)) / 2, y + 18, label, size=10, anchor="middle")
    y += 36
    # levels in force
    for name in lanes:
        names = tl.level_names.get(name) or ["?"]
        top, h = y + 6, 40
        c.rect(x0, top, x1 - x0, h, fill="#fafafa", stroke="#e0e0e0")
        c.text(LABEL_X, top + 16, name, size=11, anchor="end", bold=True)

        def ly(level: str, top: float = top, names: list[str] = names, h: float = h) -> float:
            k = names.index(level) if level in names else 0
            return top + h - 6 - k * (h - 12) / max(1, len(names) - 1)

        for level in names:
            c.text(x0 - 4, ly(level) + 3, level, size=9, fill="#777777", anchor="end")
        pts: list[tuple[float, float]] = []
        series = tl.levels[name]
        for i, (t, level) in enumerate(series):
            if pts:
                pts.append((sx(t), pts[-1][1]))
            pts.append((sx(t), ly(level)))
            if i == len(series) - 1:
                pts.append((sx(tl.t1), ly(level)))
        c.polyline(pts, stroke=LEVEL_LINE, stroke_width=2.0)
        y += 56
    # continuous charts
    y = _chart(c, tl.speed, "base speed", "m/s", y, sx, tl, floor=0.0, colour="#2e7d32")
    y = _chart(
        c,
        tl.distance,
        "distance to user",
        "m",
        y,
        sx,
        tl,
        floor=0.0,
        colour="#6a1b9a",
        guide=(SPEED_ZONE_M, "1 m: base <= 0.15 m/s"),
    )
    # notifications
    c.text(LABEL_X, y + 18, "notifications", size=11, anchor="end", bold=True)
    for t, text, reason in tl.notifications:
        if tl.t0 - 1e-6 <= t <= tl.t1 + 1e-6:
            c.line(sx(t), 64, sx(t), y + 6, stroke=NOTE_COLOUR, stroke_width=0.8, dash=True)
            c.circle(sx(t), y + 14, 5, fill=NOTE_COLOUR, title=f"{t:.2f} s [{reason}] {text}")
    c.text(x1, y + 18, f"{len(tl.notifications)} said", size=10, fill="#777777", anchor="end")
    y += 36
    # time axis
    c.line(x0, y, x1, y, stroke="#424242")
    for t in _ticks(tl.t0, tl.t1, 10):
        c.line(sx(t), y, sx(t), y + 5, stroke="#424242")
        c.text(sx(t), y + 18, f"{t:g}", size=10, anchor="middle")
    c.text((x0 + x1) / 2, y + 36, "time since the bag started (s)", size=11, anchor="middle")
    return c


def _chart(
    c: Canvas,
    series: list[tuple[float, float]],
    name: str,
    unit: str,
    y: float,
    sx: Any,
    tl: Timeline,
    *,
    floor: float,
    colour: str,
    guide: tuple[float, str] | None = None,
) -> float:
    top, h = y + 8, 128
    x0, x1 = LEFT, WIDTH - RIGHT
    c.rect(x0, top, x1 - x0, h, fill="#ffffff", stroke="#bdbdbd")
    c.text(LABEL_X, top + 16, name, size=11, anchor="end", bold=True)
    c.text(LABEL_X, top + 30, f"({unit})", size=10, anchor="end", fill="#777777")
    values = [v for t, v in series if tl.t0 - 1e-6 <= t <= tl.t1 + 1e-6]
    hi = max([*values, (guide[0] * 1.2) if guide else 0.0, floor + 1e-3]) * 1.1
    lo = floor

    def sy(v: float) -> float:
        return top + h - 4 - (v - lo) / (hi - lo) * (h - 12)

    for tick in _ticks(lo, hi, 4):
        c.line(x0, sy(tick), x1, sy(tick), stroke="#eeeeee")
        c.text(x0 - 4, sy(tick) + 3, f"{tick:g}", size=9, fill="#777777", anchor="end")
    if guide is not None and lo <= guide[0] <= hi:
        c.line(x0, sy(guide[0]), x1, sy(guide[0]), stroke="#c62828", stroke_width=1.0, dash=True)
        c.text(x1 - 4, sy(guide[0]) - 4, guide[1], size=9, fill="#c62828", anchor="end")
    pts = [(sx(t), sy(v)) for t, v in series if tl.t0 - 1e-6 <= t <= tl.t1 + 1e-6]
    c.polyline(pts, stroke=colour, stroke_width=1.8)
    if not pts:
        c.text((x0 + x1) / 2, top + h / 2, "no data", size=11, anchor="middle", fill="#999999")
    return top + h + 6


def plot_bag(bag: Bag) -> Canvas:
    return plot_timeline(timeline(bag), bag.path.name)


__all__ = ["Timeline", "plot_bag", "plot_timeline", "timeline"]
