"""Plan-view geometry and the planner: exact gaps, the fast outline, collision-free paths."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from stretch_pref.sim.geometry import (
    Outline,
    inflate,
    nearest_gap,
    polygon_distance,
    rectangle,
    segment_hits_polygon,
)
from stretch_pref.sim.planner import Planner, PlanningError
from stretch_pref.sim.scene import build_scene


def test_polygon_distance_of_known_shapes() -> None:
    a = rectangle(0, 0, 0.5, 0.5)
    b = rectangle(2, 0, 0.5, 0.5)
    gap, pa, pb = polygon_distance(a, b)
    assert gap == pytest.approx(1.0)
    assert pa[0] == pytest.approx(0.5) and pb[0] == pytest.approx(1.5)
    diag = rectangle(2, 2, 0.5, 0.5)
    assert polygon_distance(a, diag)[0] == pytest.approx(math.hypot(1, 1))
    assert polygon_distance(a, rectangle(0.6, 0, 0.5, 0.5))[0] == 0.0
    rotated = rectangle(2, 0, 0.5, 0.5, math.pi / 4)
    assert polygon_distance(a, rotated)[0] == pytest.approx(1.5 - 0.5 * math.sqrt(2))


def test_the_outline_gap_matches_the_exact_gap_to_the_user() -> None:
    info = build_scene("front").info
    outline = Outline(info.user_polygons)
    lo, hi = info.footprint.min(axis=0), info.footprint.max(axis=0)
    rng = np.random.default_rng(7)
    u = info.config.user
    checked = 0
    for _ in range(300):
        x = u.x + rng.uniform(-2.5, 2.5)
        y = u.y + rng.uniform(-2.5, 2.5)
        yaw = rng.uniform(-math.pi, math.pi)
        c, s = math.cos(yaw), math.sin(yaw)
        corners = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])
        foot = corners @ np.array([[c, s], [-s, c]]) + (x, y)
        exact = nearest_gap(foot, info.user_polygons)[0]
        if exact < 0.2:
            continue
        fast = outline.gap_to_rectangle(x, y, yaw, lo, hi)[0]
        assert exact - 1e-9 <= fast <= exact + 1e-3
        checked += 1
    assert checked > 200


def test_inflate_grows_by_at_least_the_radius() -> None:
    sq = rectangle(0, 0, 1, 1)
    grown = inflate(sq, 0.3)
    for angle in np.linspace(0, 2 * math.pi, 50):
        p = np.array([[1.3 * math.cos(angle) * 0.999, 1.3 * math.sin(angle) * 0.999]])
        inside_disc = np.linalg.norm(p) < 1.0 + 0.3
        if inside_disc:
            assert polygon_distance(p, grown)[0] == 0.0


def test_planner_goes_around_an_obstacle_and_keeps_clear() -> None:
    block = rectangle(0, 0, 0.5, 1.5)
    planner = Planner([block], (-5, 5, -5, 5))
    radius = 0.4
    path = planner.plan(np.array([-2.0, 0.0]), np.array([2.0, 0.0]), radius)
    assert len(path) >= 3
    grown = inflate(block, radius)
    for a, b in itertools.pairwise(path):
        assert not segment_hits_polygon(a, b, grown)
    length = sum(float(np.linalg.norm(b - a)) for a, b in itertools.pairwise(path))
    assert length < 2 * (1.5 + radius) + 4.0  # around, not far away


def test_planner_refuses_a_goal_inside_an_obstacle() -> None:
    planner = Planner([rectangle(0, 0, 1, 1)], (-5, 5, -5, 5))
    with pytest.raises(PlanningError, match="goal"):
        planner.plan(np.array([-3.0, 0.0]), np.array([0.2, 0.0]), 0.3)
