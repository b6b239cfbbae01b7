"""`render`: a policy set's decision trees as diagrams (SVG or PNG).

One panel per tree: each question node shows its question and the test the executor
evaluates (variable op value), edges are labelled yes / no, leaves show the level. Each
leaf's BECAUSE is its hover text (SVG ``<title>``) and is listed, numbered, below the tree.
Drafts are drawn as they are: a missing branch or a node that is not one is drawn in red,
so a policy flagged for review can be looked at too.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from stretch_pref.bags.draw import Canvas, text_width, wrap
from stretch_pref.contracts.policy import DECISION_KEYS, PolicyDraft

NODE_W = 200
MAX_NODE_W = 340
GAP_X = 18
GAP_Y = 46
MARGIN = 24
TITLE_H = 44
Q_SIZE = 11.5
TEST_SIZE = 10
NOTE_SIZE = 11
LEVEL_COLOURS = ("#d6ecff", "#fff0b3", "#ffd2c7", "#e6d9ff", "#d9f2d9")
BAD = "#c62828"


@dataclass
class _Box:
    """A laid-out node: its kind, text, size, position and children (yes, no)."""

    kind: str  # decision, leaf, missing, invalid
    lines: list[str]
    test: str = ""
    level: str = ""
    because: str = ""
    note: int = 0
    w: float = NODE_W
    h: float = 40
    x: float = 0.0
    y: float = 0.0
    children: list[_Box] = field(default_factory=list)


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    return str(v)


def _build(node: Any, notes: list[str], depth: int = 0) -> _Box:
    if node is None:
        return _Box("missing", ["missing branch"], h=34)
    if isinstance(node, dict) and DECISION_KEYS & node.keys() and depth < 64:
        question = str(node.get("question") or "").strip()
        test = f"{node.get('variable')} {node.get('op')} {_value(node.get('value'))}"
        w = min(MAX_NODE_W, max(NODE_W, text_width(test, TEST_SIZE) + 16))
        lines = wrap(question, Q_SIZE, w - 16)[:3] if question else []
        box = _Box("decision", lines, test=test, w=w, h=24 + 15 * len(lines) + 6)
        box.children = [
            _build(node.get("yes"), notes, depth + 1),
            _build(node.get("no"), notes, depth + 1),
        ]
        return box
    if isinstance(node, dict) and "level" in node:
        because = str(node.get("because") or "").strip()
        box = _Box("leaf", [str(node.get("level"))], level=str(node.get("level")), because=because)
        if because:
            notes.append(because)
            box.note = len(notes)
        return box
    return _Box("invalid", ["not a node"], h=34)


def _size(box: _Box) -> float:
    """Width of the subtree; sets the children's x relative to the subtree's left edge."""
    if not box.children:
        return box.w
    widths = [_size(c) for c in box.children]
    return max(box.w, sum(widths) + GAP_X * (len(widths) - 1))


def _place(box: _Box, left: float, top: float) -> None:
    width = _size(box)
    box.y = top
    if not box.children:
        box.x = left + (width - box.w) / 2
        return
    widths = [_size(c) for c in box.children]
    inner = sum(widths) + GAP_X * (len(widths) - 1)
    x = left + (width - inner) / 2
    row_h = box.h + GAP_Y
    for child, w in zip(box.children, widths, strict=True):
        _place(child, x, top + row_h)
        x += w + GAP_X
    first, last = box.children[0], box.children[-1]
    box.x = (first.x + first.w / 2 + last.x + last.w / 2) / 2 - box.w / 2


def _bottom(box: _Box) -> float:
    return max([box.y + box.h, *(_bottom(c) for c in box.children)])


def _draw(c: Canvas, box: _Box, levels: list[str]) -> None:
    cx = box.x + box.w / 2
    for child, label in zip(box.children, ("yes", "no"), strict=False):
        ccx = child.x + child.w / 2
        colour = "#2e7d32" if label == "yes" else "#616161"
        c.line(cx, box.y + box.h, ccx, child.y, stroke=colour, stroke_width=1.4)
        mx, my = (cx + ccx) / 2, (box.y + box.h + child.y) / 2
        c.text(
            mx + (-6 if ccx < cx else 6),
            my,
            label,
            size=10,
            fill=colour,
            anchor="end" if ccx < cx else "start",
            bold=True,
        )
        _draw(c, child, levels)
    if box.kind == "decision":
        c.rect(
            box.x, box.y, box.w, box.h, fill="#fafafa", stroke="#455a64", radius=6, title=box.test
        )
        y = box.y + 16
        for line in box.lines:
            c.text(cx, y, line, size=Q_SIZE, anchor="middle")
            y += 15
        c.text(cx, box.y + box.h - 9, box.test, size=TEST_SIZE, fill="#37474f", anchor="middle")
    elif box.kind == "leaf":
        idx = levels.index(box.level) if box.level in levels else -1
        fill = LEVEL_COLOURS[idx % len(LEVEL_COLOURS)] if idx >= 0 else "#ffebee"
        stroke = "#546e7a" if idx >= 0 else BAD
        c.rect(
            box.x + 30,
            box.y,
            box.w - 60,
            box.h,
            fill=fill,
            stroke=stroke,
            radius=14,
            title=box.because or None,
        )
        label = box.level + (f"  [{box.note}]" if box.note else "")
        c.text(
            cx,
            box.y + 25,
            label,
            size=13,
            anchor="middle",
            bold=True,
            fill="#1b1b1b" if idx >= 0 else BAD,
            title=box.because or None,
        )
    else:
        c.rect(box.x + 30, box.y, box.w - 60, box.h, fill="#ffebee", stroke=BAD, radius=4)
        c.text(cx, box.y + 21, box.lines[0], size=11, anchor="middle", fill=BAD, bold=True)


def render_policy(draft: PolicyDraft, levels_by_parameter: dict[str, list[str]]) -> Canvas:
    """The trees of ``draft`` on one canvas, stacked, with their BECAUSE notes below each."""
    panels = []
    for tree in draft.trees:
        notes: list[str] = []
        root = _build(tree.root, notes)
        _place(root, 0, 0)
        width = _size(root)
        note_lines = [
            (n + 1, line, i == 0)
            for n, text in enumerate(notes)
            for i, line in enumerate(wrap(text, NOTE_SIZE, max(width, 560) - 30))
        ]
        panels.append((tree, root, width, _bottom(root), note_lines))
    total_w = int(max([560, *(p[2] for p in panels)]) + 2 * MARGIN)
    total_h = int(MARGIN + sum(TITLE_H + h + 16 + 15 * len(n) + MARGIN for _, _, _, h, n in panels))
    c = Canvas(total_w, max(total_h, 120))
    top = float(MARGIN)
    for tree, root, width, height, note_lines in panels:
        c.text(MARGIN, top + 18, tree.parameter, size=16, bold=True)
        levels = levels_by_parameter.get(tree.parameter, [])
        sub = f"levels {' < '.join(levels)}" if levels else "unknown parameter"
        if tree.description:
            sub = f"{tree.description}  ({sub})"
        c.text(MARGIN, top + 34, sub[:150], size=11, fill="#555555")
        offset_x = MARGIN + (total_w - 2 * MARGIN - width) / 2
        _shift(root, offset_x, top + TITLE_H)
        _draw(c, root, levels)
        y = top + TITLE_H + height + 22
        for n, line, first in note_lines:
            c.text(
                MARGIN + 4,
                y,
                (f"[{n}] " if first else "     ") + line,
                size=NOTE_SIZE,
                fill="#333333",
            )
            y += 15
        top = y + MARGIN - 8
        c.line(MARGIN, top - 10, total_w - MARGIN, top - 10, stroke="#e0e0e0")
    return c


def _shift(box: _Box, dx: float, dy: float) -> None:
    box.x += dx
    box.y += dy
    for child in box.children:
        _shift(child, dx, dy)


__all__ = ["render_policy"]
