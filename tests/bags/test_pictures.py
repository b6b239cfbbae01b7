"""`plot` and `render` make images of the right size with content, from a real bag."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from PIL import Image

from .conftest import HERE, run_cli

POLICY = HERE / "data" / "policy_b.json"


def _colourful(path: Path) -> tuple[int, int, int]:
    """(width, height, distinct colours) of a PNG."""
    with Image.open(path) as img:
        rgb = img.convert("RGB")
        colours = rgb.getcolors(maxcolors=1 << 20) or []
        return rgb.width, rgb.height, len(colours)


@pytest.mark.ros
@pytest.mark.slow
def test_plot_png_and_svg(scenario_bag, tmp_path: Path) -> None:
    bag, _ = scenario_bag
    out = tmp_path / "timeline.png"
    proc = run_cli("plot", str(bag), "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    width, height, colours = _colourful(out)
    assert width == 1200 and 500 <= height <= 900
    assert colours > 50  # phases, lines, text: not a blank page
    with Image.open(out) as img:  # the phase band is coloured, the background white
        px = img.convert("RGB")
        assert px.getpixel((5, height - 5)) == (255, 255, 255)
        assert px.getpixel((260, 78)) != (255, 255, 255)
    svg = tmp_path / "timeline.svg"
    assert run_cli("plot", str(bag), "--out", str(svg)).returncode == 0
    root = ET.parse(svg).getroot()
    texts = "".join(root.itertext())
    for word in ("approach user", "movement_speed", "base speed", "distance to user"):
        assert word in texts
    titles = [t.text for t in root.iter("{http://www.w3.org/2000/svg}title")]
    notes = [t for t in titles if t and "[phase_start]" in t]
    assert len(notes) == 7  # one per phase, each marked with its text on hover


def test_render_png_and_svg(tmp_path: Path) -> None:
    svg = tmp_path / "trees.svg"
    proc = run_cli("render", str(POLICY), "--out", str(svg))
    assert proc.returncode == 0, proc.stderr
    root = ET.parse(svg).getroot()
    ns = "{http://www.w3.org/2000/svg}"
    texts = [t for t in root.iter(f"{ns}text")]
    words = " ".join("".join(t.itertext()) for t in texts)
    assert "Is the robot approaching the user?" in words
    assert (
        "carrying_object eq true" in words
        and "task_phase in [approach_user, place_object]" in words
    )
    titles = [t.text for t in root.iter(f"{ns}title")]
    assert "Objects near the face feel unsafe (Client Factors)." in titles  # BECAUSE on hover
    assert "[1] Sudden approaches startle them (Client Factors)." in words  # and below
    leaves = [w for w in words.split() if w in ("low", "medium", "high")]
    assert len(leaves) >= 8  # 3 + 2 + 3 leaves, plus the level scales
    png = tmp_path / "trees.png"
    assert run_cli("render", str(POLICY), "--out", str(png)).returncode == 0
    width, height, colours = _colourful(png)
    assert (width, height) == (int(root.get("width")), int(root.get("height")))
    assert width >= 560 and height > 600 and colours > 50


def test_render_draws_a_broken_draft_and_refuses_bad_paths(tmp_path: Path) -> None:
    broken = tmp_path / "broken.json"
    broken.write_text(
        '{"trees": [{"parameter": "movement_speed", "root": {"question": "Near?",'
        ' "variable": "approaching_user", "op": "eq", "value": true, "yes": {"level": "fast"}}}]}'
    )
    svg = tmp_path / "broken.svg"
    assert run_cli("render", str(broken), "--out", str(svg)).returncode == 0
    text = svg.read_text()
    assert "missing branch" in text and "fast" in text
    bad = run_cli("render", str(broken), "--out", str(tmp_path / "x.jpg"))
    assert bad.returncode == 2 and "svg or .png" in bad.stderr
