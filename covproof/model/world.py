"""What robots can sense, in one strip's local frame, computed for all robots at once.

The engine turns the layout into the current strip's frame (x across from the
local-left edge, y forward) and asks this module vectorised questions:
distances to obstacles, line of sight between robots, the contour a
wall-following robot moves along, and when a formation in steady motion will
first come within sensing range of an obstacle.

The answers come from compiled kernels (:mod:`~covproof.model.kernels`,
loaded through :mod:`~covproof.model.compiled`) on an
:class:`~covproof.model.obstacles.ObstacleTable`; the shapely polygons stay
for the callers that read bounds and centroids, and to draw the contours.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LinearRing, Polygon

from covproof.model.compiled import kernels
from covproof.model.obstacles import ObstacleTable

#: Segments of a quarter circle in buffered contours; vertices lie on the true
#: offset curve, so polygon edges sit at most R (1 - cos(pi/32)) inside it.
QUAD_SEGS = 8


@dataclass(frozen=True, slots=True)
class Contour:
    """The path a wall-following robot keeps: an obstacle offset by ``offset``.

    ``ring`` is counter-clockwise; arc length grows counter-clockwise.
    """

    ring: LinearRing
    length: float
    offset: float
    coords: np.ndarray  # the ring's vertices, first = last
    kernels: object  # covproof.model.kernels

    @classmethod
    def of_ring(cls, ring: LinearRing, offset: float, base: object) -> Contour:
        coords = np.ascontiguousarray(ring.coords, dtype=float)
        return cls(ring, float(ring.length), offset, coords, base)

    def locate(self, point: np.ndarray) -> float:
        x, y = np.asarray(point, dtype=float).reshape(-1)[:2]
        return float(self.kernels.ring_locate(self.coords, x, y))

    def point_at(self, s: float) -> np.ndarray:
        at = min(max(s % self.length, 0.0), self.length)
        return np.array(self.kernels.ring_point_at(self.coords, at))

    def tangent_at(self, s: float, direction: int, ds: float = 0.05) -> np.ndarray:
        """Unit tangent at arc length ``s`` for travel ``direction`` (+1 CCW, -1 CW)."""
        a = self.point_at(s)
        b = self.point_at(s + direction * ds)
        t = b - a
        n = math.hypot(t[0], t[1])
        return t / n if n > 0 else np.array([0.0, 1.0])


class World:
    """Obstacles of one strip in its local frame, as polygons and as an array table.

    Parameters
    ----------
    obstacles
        Convex polygons in the local frame.
    robot_radius, clearance
        A wall-following robot keeps its centre at ``robot_radius + clearance``
        from the obstacle.
    """

    def __init__(self, obstacles: list[Polygon], robot_radius: float, clearance: float):
        self.obstacles = np.array(obstacles, dtype=object)
        self.n = len(obstacles)
        self.robot_radius = robot_radius
        self.offset = robot_radius + clearance
        self.table = ObstacleTable.from_polygons(list(obstacles))
        self.kernels, self.jump_kernels = kernels()
        self.max_y = np.array([g.bounds[3] for g in obstacles]) if self.n else np.empty(0)
        self.centroids = (
            shapely.get_coordinates(shapely.centroid(self.obstacles))
            if self.n
            else np.empty((0, 2))
        )
        self._contours: dict[int, Contour] = {}

    # -- distances -----------------------------------------------------------------
    def nearest(
        self, points: np.ndarray, within: float = math.inf
    ) -> tuple[np.ndarray, np.ndarray]:
        """Distance from each point to its nearest obstacle and that obstacle's index.

        Points with no obstacle within ``within`` get ``inf`` and -1 (callers
        that only compare against a threshold pass it: the kernel then skips
        obstacles whose bounding box is farther, much faster when none is near).
        """
        pts = as_points(points)
        if self.n == 0:
            return np.full(len(pts), np.inf), np.full(len(pts), -1, dtype=np.int64)
        reach = math.inf if math.isinf(within) else within * (1 + 1e-9) + 1e-9
        t = self.table
        return self.kernels.nearest_obstacles(pts, t.verts, t.counts, t.boxes, reach)

    def nearest_points(self, points: np.ndarray, obstacle_idx: np.ndarray) -> np.ndarray:
        """The point of obstacle ``obstacle_idx[i]`` nearest to ``points[i]``."""
        which = np.ascontiguousarray(obstacle_idx, dtype=np.int64)
        t = self.table
        return self.kernels.nearest_boundary_points(
            as_points(points), which, t.verts, t.counts, t.rings, t.ring_counts
        )

    def blocked_segments(
        self, a: np.ndarray, b: np.ndarray, buffer: float = 0.0
    ) -> tuple[np.ndarray, np.ndarray]:
        """Which segments a[i]-b[i] come within ``buffer`` of an obstacle.

        Returns a boolean mask and, for blocked segments, one obstacle index
        (the first found; -1 where free). ``buffer = 0`` is line of sight.
        """
        a, b = as_points(a), as_points(b)
        if self.n == 0 or len(a) == 0:
            return np.zeros(len(a), dtype=bool), np.full(len(a), -1, dtype=np.int64)
        t = self.table
        return self.kernels.blocked_segments(a, b, t.verts, t.counts, t.boxes, float(buffer))

    # -- robots ----------------------------------------------------------------------
    def sensed_links(self, pos: np.ndarray, s_r: float) -> np.ndarray:
        """``seen[i, j]``: robots i and j within ``s_r`` (closed, relative 1e-9) and in sight."""
        t = self.table
        return self.kernels.sensed_links(as_points(pos), t.verts, t.counts, t.boxes, float(s_r))

    def pairs_within(self, pos: np.ndarray, reach: float) -> tuple[np.ndarray, np.ndarray]:
        """Robot pairs i < j at most ``reach`` apart, in row-major (i, j) order."""
        return self.kernels.pairs_within(as_points(pos), float(reach))

    # -- wall following ------------------------------------------------------------
    def contour(self, index: int) -> Contour:
        """The offset contour of obstacle ``index`` (cached)."""
        c = self._contours.get(index)
        if c is None:
            poly = shapely.buffer(self.obstacles[index], self.offset, quad_segs=QUAD_SEGS)
            ring = shapely.geometry.polygon.orient(poly, 1.0).exterior
            c = Contour.of_ring(LinearRing(ring.coords), self.offset, self.kernels)
            self._contours[index] = c
        return c

    # -- event jumping -------------------------------------------------------------
    def first_approach(self, points: np.ndarray, travel: float, distance: float) -> float:
        """Smallest forward travel (+y) after which some point comes within ``distance``.

        Conservative: obstacles are inflated by ``distance`` plus a margin that
        covers the inscribed buffer polygon, so the answer is never late.
        Returns ``inf`` if no point comes that close within ``travel``.
        """
        if self.n == 0 or travel <= 0.0:
            return math.inf
        t = self.table
        return float(
            self.jump_kernels.first_approach(
                as_points(points),
                float(travel),
                float(distance),
                t.verts,
                t.counts,
                t.boxes,
                t.rings,
                t.ring_counts,
                QUAD_SEGS,
            )
        )

    def first_link_change(
        self,
        a: np.ndarray,
        b: np.ndarray,
        blocked: np.ndarray,
        travel: float,
        wobble: float = 0.0,
    ) -> float:
        """Smallest forward travel (+y) after which some link a[i]-b[i] may change sight.

        Every link moves by (0, t) for t in [0, travel], its points straying
        at most ``wobble`` from that rigid motion. A link clear now
        (``blocked[i]`` False) may become blocked when it first comes within
        ``wobble`` of an obstacle; a blocked one may clear when it leaves the
        last obstacle, shrunk by ``wobble``, that covered it at t = 0. For a
        convex obstacle O the link meets O exactly while (0, t) lies in
        O (+) (-link) = conv((O - a) U (O - b)), so each (link, obstacle) pair
        gives an interval of t, found exactly (obstacles must be convex, as
        layouts guarantee: for a blocked link the hull would over-cover a
        non-convex one). Conservative: buffers are
        drawn a little wider than ``wobble`` (their polygons are inscribed),
        and for blocked links only the longest single covering interval
        counts. Returns ``inf`` if nothing changes within ``travel``.
        """
        if self.n == 0 or travel <= 0.0 or len(a) == 0:
            return math.inf
        t = self.table
        return float(
            self.jump_kernels.first_link_change(
                as_points(a),
                as_points(b),
                np.ascontiguousarray(blocked, dtype=np.bool_),
                float(travel),
                float(wobble),
                t.verts,
                t.counts,
                t.boxes,
                t.rings,
                t.ring_counts,
                QUAD_SEGS,
            )
        )


def as_points(points: np.ndarray) -> np.ndarray:
    """``points`` as a C-contiguous float64 (m, 2) array (the kernels' one signature)."""
    return np.ascontiguousarray(np.asarray(points, dtype=float).reshape(-1, 2))
