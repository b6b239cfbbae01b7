"""A small vector canvas drawn as SVG (by hand, no dependency) or PNG (Pillow).

`plot` and `render` lay out their pictures once, in pixels, on a Canvas; the output
file's suffix picks the backend. SVG shapes may carry a ``title``, which browsers show
on hover. PNGs are drawn at twice the size and scaled down, for smooth lines and text.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from xml.sax.saxutils import escape

from stretch_pref.errors import InputError

#: Average glyph width of the sans-serif fonts used, in em: layouts estimate text with it.
EM_WIDTH = 0.58
FONT = "DejaVu Sans, Verdana, Arial, sans-serif"
_SUPERSAMPLE = 2


def text_width(text: str, size: float) -> float:
    """Estimated width of ``text`` in pixels at font ``size``."""
    return len(text) * size * EM_WIDTH


def wrap(text: str, size: float, width: float) -> list[str]:
    """``text`` broken into lines that fit ``width`` pixels (words longer than that are cut)."""
    per_line = max(4, int(width / (size * EM_WIDTH)))
    lines: list[str] = []
    current = ""
    for word in text.split():
        while len(word) > per_line:
            if current:
                lines.append(current)
                current = ""
            lines.append(word[:per_line])
            word = word[per_line:]
        candidate = f"{current} {word}".strip()
        if len(candidate) <= per_line:
            current = candidate
        else:
            lines.append(current)
            current = word
    if current:
        lines.append(current)
    return lines or [""]


@dataclass
class Canvas:
    """Shapes in drawing order; ``save(path)`` writes .svg or .png."""

    width: int
    height: int
    background: str = "#ffffff"
    ops: list[tuple[str, dict[str, Any]]] = field(default_factory=list)

    def rect(
        self,
        x: float,
        y: float,
        w: float,
        h: float,
        *,
        fill: str | None = None,
        stroke: str | None = None,
        stroke_width: float = 1.0,
        radius: float = 0.0,
        title: str | None = None,
    ) -> None:
        self.ops.append(
            (
                "rect",
                dict(
                    x=x,
                    y=y,
                    w=w,
                    h=h,
                    fill=fill,
                    stroke=stroke,
                    sw=stroke_width,
                    r=radius,
                    title=title,
                ),
            )
        )

    def line(
        self,
        x1: float,
        y1: float,
        x2: float,
        y2: float,
        *,
        stroke: str = "#000000",
        stroke_width: float = 1.0,
        dash: bool = False,
    ) -> None:
        self.ops.append(
            ("line", dict(x1=x1, y1=y1, x2=x2, y2=y2, stroke=stroke, sw=stroke_width, dash=dash))
        )

    def polyline(
        self, points: Sequence[tuple[float, float]], *, stroke: str, stroke_width: float = 1.5
    ) -> None:
        if len(points) >= 2:
            self.ops.append(("poly", dict(points=list(points), stroke=stroke, sw=stroke_width)))

    def circle(
        self,
        cx: float,
        cy: float,
        r: float,
        *,
        fill: str,
        stroke: str | None = None,
        title: str | None = None,
    ) -> None:
        self.ops.append(("circle", dict(cx=cx, cy=cy, r=r, fill=fill, stroke=stroke, title=title)))

    def text(
        self,
        x: float,
        y: float,
        text: str,
        *,
        size: float = 12,
        fill: str = "#222222",
        anchor: str = "start",
        bold: bool = False,
        title: str | None = None,
    ) -> None:
        """Text with its baseline at ``y``; anchor start, middle or end at ``x``."""
        self.ops.append(
            (
                "text",
                dict(
                    x=x, y=y, text=text, size=size, fill=fill, anchor=anchor, bold=bold, title=title
                ),
            )
        )

    # -- backends -----------------------------------------------------------------------
    def to_svg(self) -> str:
        out = [
            f'<svg xmlns="http://www.w3.org/2000/svg" width="{self.width}" '
            f'height="{self.height}" viewBox="0 0 {self.width} {self.height}" '
            f'font-family="{FONT}">',
            f'<rect width="100%" height="100%" fill="{self.background}"/>',
        ]
        for kind, o in self.ops:
            out.append(_svg(kind, o))
        out.append("</svg>")
        return "\n".join(out) + "\n"

    def to_image(self) -> Any:
        from PIL import Image, ImageDraw

        s = _SUPERSAMPLE
        img = Image.new("RGB", (self.width * s, self.height * s), self.background)
        draw = ImageDraw.Draw(img)
        fonts: dict[tuple[float, bool], Any] = {}
        for kind, o in self.ops:
            _pil(draw, kind, o, s, fonts)
        return img.resize((self.width, self.height), Image.Resampling.LANCZOS)

    def save(self, path: str | Path) -> Path:
        """Write ``path`` as SVG or PNG, chosen by its suffix."""
        p = Path(path)
        suffix = p.suffix.lower()
        if suffix not in (".svg", ".png"):
            raise InputError(f"{p}: the output must end in .svg or .png")
        try:
            p.parent.mkdir(parents=True, exist_ok=True)
            if suffix == ".svg":
                p.write_text(self.to_svg(), encoding="utf-8")
            else:
                self.to_image().save(p, format="PNG", optimize=True)
        except OSError as exc:
            raise InputError(f"{p}: cannot write: {exc.strerror or exc}") from exc
        return p


def _attr(value: str) -> str:
    return escape(value, {'"': "&quot;"})


def _title(title: str | None) -> str:
    return f"<title>{escape(title)}</title>" if title else ""


def _svg(kind: str, o: dict[str, Any]) -> str:
    if kind == "rect":
        fill = o["fill"] or "none"
        stroke = f' stroke="{o["stroke"]}" stroke-width="{o["sw"]}"' if o["stroke"] else ""
        body = (
            f'<rect x="{o["x"]:.1f}" y="{o["y"]:.1f}" width="{o["w"]:.1f}" height="{o["h"]:.1f}" '
            f'rx="{o["r"]}" fill="{fill}"{stroke}'
        )
        return f"{body}>{_title(o['title'])}</rect>" if o["title"] else body + "/>"
    if kind == "line":
        dash = ' stroke-dasharray="4 3"' if o["dash"] else ""
        return (
            f'<line x1="{o["x1"]:.1f}" y1="{o["y1"]:.1f}" x2="{o["x2"]:.1f}" y2="{o["y2"]:.1f}" '
            f'stroke="{o["stroke"]}" stroke-width="{o["sw"]}"{dash}/>'
        )
    if kind == "poly":
        pts = " ".join(f"{x:.1f},{y:.1f}" for x, y in o["points"])
        return (
            f'<polyline points="{pts}" fill="none" stroke="{o["stroke"]}" '
            f'stroke-width="{o["sw"]}" stroke-linejoin="round"/>'
        )
    if kind == "circle":
        stroke = f' stroke="{o["stroke"]}"' if o["stroke"] else ""
        body = (
            f'<circle cx="{o["cx"]:.1f}" cy="{o["cy"]:.1f}" r="{o["r"]}" fill="{o["fill"]}"{stroke}'
        )
        return f"{body}>{_title(o['title'])}</circle>" if o["title"] else body + "/>"
    anchor = {"start": "start", "middle": "middle", "end": "end"}[o["anchor"]]
    weight = ' font-weight="bold"' if o["bold"] else ""
    return (
        f'<text x="{o["x"]:.1f}" y="{o["y"]:.1f}" font-size="{o["size"]}" fill="{o["fill"]}" '
        f'text-anchor="{anchor}"{weight}>{_title(o["title"])}{escape(o["text"])}</text>'
    )


def _font(fonts: dict[tuple[float, bool], Any], size: float, bold: bool) -> Any:
    from PIL import ImageFont

    key = (size, bold)
    if key not in fonts:
        name = "DejaVuSans-Bold.ttf" if bold else "DejaVuSans.ttf"
        try:
            fonts[key] = ImageFont.truetype(name, size)
        except OSError:
            fonts[key] = ImageFont.load_default(size=size)
    return fonts[key]


def _pil(
    draw: Any, kind: str, o: dict[str, Any], s: int, fonts: dict[tuple[float, bool], Any]
) -> None:
    if kind == "rect":
        box = [o["x"] * s, o["y"] * s, (o["x"] + o["w"]) * s, (o["y"] + o["h"]) * s]
        width = max(1, round(o["sw"] * s)) if o["stroke"] else 0
        draw.rounded_rectangle(
            box, radius=o["r"] * s, fill=o["fill"], outline=o["stroke"], width=width
        )
    elif kind == "line":
        a, b = (o["x1"] * s, o["y1"] * s), (o["x2"] * s, o["y2"] * s)
        width = max(1, round(o["sw"] * s))
        if not o["dash"]:
            draw.line([a, b], fill=o["stroke"], width=width)
            return
        length = ((b[0] - a[0]) ** 2 + (b[1] - a[1]) ** 2) ** 0.5 or 1.0
        step, on = 7.0 * s, 4.0 * s
        t = 0.0
        while t < length:
            t2 = min(length, t + on)
            draw.line(
                [
                    (a[0] + (b[0] - a[0]) * t / length, a[1] + (b[1] - a[1]) * t / length),
                    (a[0] + (b[0] - a[0]) * t2 / length, a[1] + (b[1] - a[1]) * t2 / length),
                ],
                fill=o["stroke"],
                width=width,
            )
            t += step
    elif kind == "poly":
        pts = [(x * s, y * s) for x, y in o["points"]]
        draw.line(pts, fill=o["stroke"], width=max(1, round(o["sw"] * s)), joint="curve")
    elif kind == "circle":
        r = o["r"] * s
        cx, cy = o["cx"] * s, o["cy"] * s
        draw.ellipse([cx - r, cy - r, cx + r, cy + r], fill=o["fill"], outline=o["stroke"])
    else:
        font = _font(fonts, o["size"] * s, o["bold"])
        anchor = {"start": "ls", "middle": "ms", "end": "rs"}[o["anchor"]]
        draw.text((o["x"] * s, o["y"] * s), o["text"], fill=o["fill"], font=font, anchor=anchor)


__all__ = ["EM_WIDTH", "Canvas", "text_width", "wrap"]
