"""Plan-view (2D) geometry: convex polygons, their gaps, and angle helpers.

The state variable distance_to_user_m is a gap between footprints seen from above (the
robot's base against the user with the wheelchair), so it is computed here in 2D with
exact convex-polygon distances rather than with MuJoCo's 3D nearest points, which would
measure the base against the user's knees instead of the floor space between them.
Pure numpy: the planner and the controller use it too.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def wrap_angle(a: float) -> float:
    """An angle in (-pi, pi]."""
    return math.atan2(math.sin(a), math.cos(a))


def rot2(theta: float) -> Array:
    """The 2x2 rotation matrix of ``theta``."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def transform(points: Array, x: float, y: float, theta: float) -> Array:
    """Points given in a frame at (x, y, theta), expressed in the parent frame."""
    return np.asarray(points, dtype=float) @ rot2(theta).T + np.array([x, y])


def convex_hull(points: Array) -> Array:
    """Counter-clockwise convex hull (Andrew's monotone chain), no repeated last vertex."""
    pts = np.unique(np.round(np.asarray(points, dtype=float)[:, :2], 12), axis=0)
    if len(pts) <= 2:
        return pts
    order = np.lexsort((pts[:, 1], pts[:, 0]))
    pts = pts[order]

    def cross(o: Array, a: Array, b: Array) -> float:
        return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))

    lower: list[Array] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[Array] = []
    for p in pts[::-1]:
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def rectangle(cx: float, cy: float, half_x: float, half_y: float, theta: float = 0.0) -> Array:
    """A counter-clockwise rectangle centred at (cx, cy), rotated by ``theta``."""
    corners = np.array([[-half_x, -half_y], [half_x, -half_y], [half_x, half_y], [-half_x, half_y]])
    return transform(corners, cx, cy, theta)


def inflate(poly: Array, radius: float, segments: int = 16) -> Array:
    """Convex polygon grown by ``radius`` (Minkowski sum with a polygonal circle)."""
    if radius <= 0:
        return np.asarray(poly, dtype=float)
    ang = np.linspace(0.0, 2 * math.pi, segments, endpoint=False) + math.pi / segments
    # Circumscribe the circle so the inflated polygon is never smaller than the true sum.
    r = radius / math.cos(math.pi / segments)
    disk = np.stack([r * np.cos(ang), r * np.sin(ang)], axis=1)
    return convex_hull((poly[:, None, :] + disk[None, :, :]).reshape(-1, 2))


def _points_to_segments(points: Array, a: Array, b: Array) -> tuple[Array, Array]:
    """Distances from each point to each segment a[j]-b[j], and the nearest points."""
    ab = b - a  # (m, 2)
    ap = points[:, None, :] - a[None, :, :]  # (n, m, 2)
    denom = np.maximum((ab * ab).sum(axis=1), 1e-18)
    t = np.clip((ap * ab[None]).sum(axis=2) / denom[None], 0.0, 1.0)
    nearest = a[None] + t[..., None] * ab[None]
    dist = np.linalg.norm(points[:, None, :] - nearest, axis=2)
    return dist, nearest


def _separated(p: Array, q: Array) -> bool:
    """Separating-axis test for two convex polygons."""
    for poly in (p, q):
        edges = np.roll(poly, -1, axis=0) - poly
        normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1)
        pa = p @ normals.T
        qa = q @ normals.T
        if np.any((pa.max(axis=0) < qa.min(axis=0)) | (qa.max(axis=0) < pa.min(axis=0))):
            return True
    return False


def polygon_distance(p: Array, q: Array) -> tuple[float, Array, Array]:
    """Gap between two convex polygons and the nearest points (on p, on q); 0 if they overlap."""
    if not _separated(p, q):
        c = np.asarray(q, dtype=float).mean(axis=0)
        return 0.0, c, c
    d1, n1 = _points_to_segments(p, q, np.roll(q, -1, axis=0))
    d2, n2 = _points_to_segments(q, p, np.roll(p, -1, axis=0))
    i1 = np.unravel_index(int(np.argmin(d1)), d1.shape)
    i2 = np.unravel_index(int(np.argmin(d2)), d2.shape)
    if d1[i1] <= d2[i2]:
        return float(d1[i1]), p[i1[0]].copy(), n1[i1].copy()
    return float(d2[i2]), n2[i2].copy(), q[i2[0]].copy()


def nearest_gap(p: Array, polys: list[Array]) -> tuple[float, Array, Array]:
    """Smallest gap from polygon ``p`` to any of ``polys`` (a non-convex union of convex parts)."""
    best: tuple[float, Array, Array] | None = None
    for q in polys:
        cand = polygon_distance(p, q)
        if best is None or cand[0] < best[0]:
            best = cand
    if best is None:
        raise ValueError("nearest_gap needs at least one polygon")
    return best


class PolygonSet:
    """A fixed union of convex polygons, with a fast gap to a moving convex polygon.

    The controller needs the gap to the user 50 times a second. Each part's bounding circle
    gives a lower bound (distance to its centre minus its radius) and an upper bound
    (distance to its centre, which lies inside it); only parts whose lower bound beats the
    best upper bound are measured exactly, in one numpy pass over their edges.
    """

    def __init__(self, polygons: list[Array]) -> None:
        if not polygons:
            raise ValueError("a PolygonSet needs at least one polygon")
        self.polygons = [np.asarray(p, dtype=float) for p in polygons]
        self.centres = np.array([p.mean(axis=0) for p in self.polygons])
        self.radii = np.array(
            [
                np.linalg.norm(p - c, axis=1).max()
                for p, c in zip(self.polygons, self.centres, strict=True)
            ]
        )
        self.vertices = np.concatenate(self.polygons)
        self.edge_b = np.concatenate([np.roll(p, -1, axis=0) for p in self.polygons])
        self.owner = np.concatenate([np.full(len(p), i) for i, p in enumerate(self.polygons)])

    def gap(self, poly: Array) -> tuple[float, Array, Array]:
        """Gap from convex ``poly`` to the union, with the nearest points (on poly, on the union)."""
        poly = np.asarray(poly, dtype=float)
        poly_b = np.roll(poly, -1, axis=0)
        dc, _ = _points_to_segments(self.centres, poly, poly_b)
        dcen = dc.min(axis=1)
        if np.any(dcen <= 1e-9) or point_in_polygon(self.centres[int(np.argmin(dcen))], poly):
            return nearest_gap(poly, self.polygons)  # overlapping: rare, do it exactly
        keep = np.flatnonzero(dcen - self.radii <= dcen.min())
        mask = np.isin(self.owner, keep)
        va, vb = self.vertices[mask], self.edge_b[mask]
        d1, n1 = _points_to_segments(poly, va, vb)
        d2, n2 = _points_to_segments(va, poly, poly_b)
        i1 = np.unravel_index(int(np.argmin(d1)), d1.shape)
        i2 = np.unravel_index(int(np.argmin(d2)), d2.shape)
        if d1[i1] <= d2[i2]:
            best = (float(d1[i1]), poly[i1[0]].copy(), n1[i1].copy())
        else:
            best = (float(d2[i2]), n2[i2].copy(), va[i2[0]].copy())
        if best[0] < 0.02:  # vertex-edge distances miss crossing edges: check exactly when close
            return nearest_gap(poly, [self.polygons[i] for i in keep])
        return best


class Outline:
    """The outline of a union of convex polygons, sampled densely, for gaps to a rectangle.

    The base footprint is a rectangle in the base frame, so the gap from it to the user is the
    smallest point-to-rectangle distance over the user's outline: one vectorised pass, about
    30 us, which the controller can afford on every tick. Samples inside another part of the
    union are dropped (they can never be nearest). With ``spacing`` 1 cm the result is never
    smaller than the true gap and at most 0.1 mm larger at 0.25 m (5 mm at contact).
    """

    def __init__(self, polygons: list[Array], spacing: float = 0.01) -> None:
        polys = [np.asarray(p, dtype=float) for p in polygons]
        samples = []
        for i, p in enumerate(polys):
            q = np.roll(p, -1, axis=0)
            for a, b in zip(p, q, strict=True):
                n = max(1, math.ceil(float(np.linalg.norm(b - a)) / spacing))
                t = np.arange(n)[:, None] / n
                pts = a + t * (b - a)
                others = [o for j, o in enumerate(polys) if j != i]
                inside = np.array([any(_strictly_inside(pt, o) for o in others) for pt in pts])
                samples.append(pts[~inside])
        self.samples = np.concatenate(samples)

    def gap_to_rectangle(
        self, x: float, y: float, yaw: float, lo: Array, hi: Array
    ) -> tuple[float, Array, Array]:
        """Gap to the rectangle [lo, hi] of a frame at (x, y, yaw); nearest points in the world."""
        c, s = math.cos(yaw), math.sin(yaw)
        rel = self.samples - (x, y)
        local = np.empty_like(rel)
        local[:, 0] = c * rel[:, 0] + s * rel[:, 1]
        local[:, 1] = -s * rel[:, 0] + c * rel[:, 1]
        clamped = np.minimum(np.maximum(local, lo), hi)
        d2 = ((local - clamped) ** 2).sum(axis=1)
        i = int(np.argmin(d2))
        rp = clamped[i]
        robot = np.array([x + c * rp[0] - s * rp[1], y + s * rp[0] + c * rp[1]])
        return math.sqrt(float(d2[i])), robot, self.samples[i].copy()


def _strictly_inside(pt: Array, poly: Array, eps: float = 1e-6) -> bool:
    edges = np.roll(poly, -1, axis=0) - poly
    rel = pt[None, :] - poly
    cross = edges[:, 0] * rel[:, 1] - edges[:, 1] * rel[:, 0]
    lengths = np.linalg.norm(edges, axis=1)
    return bool(np.all(cross > eps * np.maximum(lengths, 1e-12)))


def rectangle_bounds(poly: Array) -> tuple[Array, Array] | None:
    """(lo, hi) if ``poly`` is an axis-aligned rectangle, else None."""
    poly = np.asarray(poly, dtype=float)
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    if len(poly) != 4:
        return None
    for v in poly:
        if not (np.isclose(v[0], lo[0]) or np.isclose(v[0], hi[0])):
            return None
        if not (np.isclose(v[1], lo[1]) or np.isclose(v[1], hi[1])):
            return None
    return lo, hi


def segment_hits_polygon(a: Array, b: Array, poly: Array) -> bool:
    """Whether segment a-b passes through the interior of convex polygon ``poly``."""
    seg = np.array([a, b], dtype=float)
    if np.allclose(seg[0], seg[1]):
        return point_in_polygon(seg[0], poly)
    return not _separated(seg, poly)


def point_in_polygon(pt: Array, poly: Array) -> bool:
    """Whether ``pt`` lies inside (or on) a counter-clockwise convex polygon."""
    edges = np.roll(poly, -1, axis=0) - poly
    rel = np.asarray(pt, dtype=float)[None, :] - poly
    cross = edges[:, 0] * rel[:, 1] - edges[:, 1] * rel[:, 0]
    return bool(np.all(cross >= -1e-12))


__all__ = [
    "Outline",
    "PolygonSet",
    "convex_hull",
    "inflate",
    "nearest_gap",
    "point_in_polygon",
    "polygon_distance",
    "rectangle",
    "rectangle_bounds",
    "rot2",
    "segment_hits_polygon",
    "transform",
    "wrap_angle",
]
