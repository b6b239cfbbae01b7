"""A small visibility-graph planner for the base, among convex obstacles in plan view.

The kitchen has a few convex obstacles (the counter, the user's station), so the shortest
collision-free path for a disc of the robot's swept radius runs straight or through
corners of the obstacles grown by that radius. Waypoints are corners, where the base stops
and turns in place, so the radius used is the one the robot sweeps when turning.
"""

from __future__ import annotations

import heapq
import math

import numpy as np

from stretch_pref.sim.geometry import (
    Array,
    inflate,
    point_in_polygon,
    polygon_distance,
    segment_hits_polygon,
)


class PlanningError(RuntimeError):
    """No collision-free path: the scene leaves no room for the robot."""


class Planner:
    """Shortest paths for a disc of a given radius among convex polygons inside a room."""

    def __init__(self, obstacles: list[Array], bounds: tuple[float, float, float, float]) -> None:
        self.obstacles = [np.asarray(o, dtype=float) for o in obstacles]
        self.bounds = bounds  # xmin, xmax, ymin, ymax

    def clearance(self, point: Array, extra: list[float] | None = None) -> float:
        """Distance from ``point`` to the nearest wall or obstacle (less its ``extra`` margin)."""
        p = np.asarray(point, dtype=float).reshape(1, 2)
        xmin, xmax, ymin, ymax = self.bounds
        walls = min(p[0, 0] - xmin, xmax - p[0, 0], p[0, 1] - ymin, ymax - p[0, 1])
        best = walls
        for i, o in enumerate(self.obstacles):
            margin = extra[i] if extra else 0.0
            best = min(best, polygon_distance(p, o)[0] - margin)
        return float(best)

    def _inside_room(self, p: Array, radius: float) -> bool:
        xmin, xmax, ymin, ymax = self.bounds
        return bool(
            xmin + radius <= p[0] <= xmax - radius and ymin + radius <= p[1] <= ymax - radius
        )

    def plan(
        self, start: Array, goal: Array, radius: float, extra: list[float] | None = None
    ) -> list[Array]:
        """Waypoints from ``start`` to ``goal`` (both included) for a disc of ``radius``.

        ``extra`` grows each obstacle by that much more (a distance to keep from a person).
        """
        start = np.asarray(start, dtype=float)
        goal = np.asarray(goal, dtype=float)
        extra = extra or [0.0] * len(self.obstacles)
        grown = [inflate(o, max(radius, e)) for o, e in zip(self.obstacles, extra, strict=True)]
        # Corners a little beyond the grown outline, so paths through them do not graze it.
        corners = [
            inflate(o, max(radius, e) * 1.03 + 0.02)
            for o, e in zip(self.obstacles, extra, strict=True)
        ]
        for name, p in (("start", start), ("goal", goal)):
            if any(point_in_polygon(p, g) for g in grown):
                raise PlanningError(f"the {name} {p.round(2).tolist()} is too close to an obstacle")
        nodes = [start, goal]
        for c in corners:
            for v in c:
                if self._inside_room(v, radius) and not any(point_in_polygon(v, g) for g in grown):
                    nodes.append(v)

        def free(a: Array, b: Array) -> bool:
            return not any(segment_hits_polygon(a, b, g) for g in grown)

        n = len(nodes)
        dist = [math.inf] * n
        prev = [-1] * n
        dist[0] = 0.0
        heap = [(0.0, 0)]
        while heap:
            d, i = heapq.heappop(heap)
            if d > dist[i]:
                continue
            if i == 1:
                break
            for j in range(1, n):
                if j == i:
                    continue
                step = float(np.linalg.norm(nodes[j] - nodes[i]))
                if d + step >= dist[j] or not free(nodes[i], nodes[j]):
                    continue
                dist[j] = d + step
                prev[j] = i
                heapq.heappush(heap, (dist[j], j))
        if not math.isfinite(dist[1]):
            raise PlanningError(
                f"no collision-free path from {start.round(2).tolist()} to {goal.round(2).tolist()}"
            )
        path = [1]
        while path[-1] != 0:
            path.append(prev[path[-1]])
        return [nodes[i].copy() for i in reversed(path)]


__all__ = ["Planner", "PlanningError"]
