"""The engine's World as it was before the compiled kernels: the shapely reference.

``tests/test_kernels.py`` checks every kernel-backed method of
:class:`covproof.model.world.World` against this class (the code of
``covproof/model/world.py`` at 287cc2f, unchanged but for this docstring and
:meth:`World.sensed_links`, which is ``memory.sense_links`` of 287cc2f)
on the calls a real run makes and on generated polygons.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LinearRing, Polygon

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

    def locate(self, point: np.ndarray) -> float:
        return float(shapely.line_locate_point(self.ring, shapely.points(point)))

    def point_at(self, s: float) -> np.ndarray:
        return np.asarray(
            shapely.get_coordinates(shapely.line_interpolate_point(self.ring, s % self.length))[0]
        )

    def tangent_at(self, s: float, direction: int, ds: float = 0.05) -> np.ndarray:
        """Unit tangent at arc length ``s`` for travel ``direction`` (+1 CCW, -1 CW)."""
        a = self.point_at(s)
        b = self.point_at(s + direction * ds)
        t = b - a
        n = math.hypot(t[0], t[1])
        return t / n if n > 0 else np.array([0.0, 1.0])


class World:
    """Obstacles of one strip in its local frame, with spatial indexes.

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
        self.tree = shapely.STRtree(self.obstacles) if self.n else None
        for geom in self.obstacles:
            shapely.prepare(geom)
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
        that only compare against a threshold pass it: the index then prunes
        far obstacles, ten times faster when none is near).
        """
        pts = shapely.points(np.asarray(points, dtype=float))
        dist = np.full(len(pts), np.inf)
        idx = np.full(len(pts), -1, dtype=np.int64)
        if self.tree is None:
            return dist, idx
        reach = None if math.isinf(within) else within * (1 + 1e-9) + 1e-9
        (p_idx, o_idx), d = self.tree.query_nearest(
            pts, return_distance=True, all_matches=False, max_distance=reach
        )
        dist[p_idx] = d
        idx[p_idx] = o_idx
        return dist, idx

    def nearest_points(self, points: np.ndarray, obstacle_idx: np.ndarray) -> np.ndarray:
        """The point of obstacle ``obstacle_idx[i]`` nearest to ``points[i]``."""
        pts = shapely.points(np.asarray(points, dtype=float))
        near = shapely.shortest_line(self.obstacles[obstacle_idx], pts)
        coords = shapely.get_coordinates(near).reshape(-1, 2, 2)
        return coords[:, 0, :]

    def blocked_segments(
        self, a: np.ndarray, b: np.ndarray, buffer: float = 0.0
    ) -> tuple[np.ndarray, np.ndarray]:
        """Which segments a[i]-b[i] come within ``buffer`` of an obstacle.

        Returns a boolean mask and, for blocked segments, one obstacle index
        (the first found; -1 where free). ``buffer = 0`` is line of sight.
        """
        m = len(a)
        mask = np.zeros(m, dtype=bool)
        which = np.full(m, -1, dtype=np.int64)
        if self.tree is None or m == 0:
            return mask, which
        segs = shapely.linestrings(np.stack([a, b], axis=1))
        if buffer > 0.0:
            seg_i, ob_i = self.tree.query(segs, predicate="dwithin", distance=buffer)
        else:
            seg_i, ob_i = self.tree.query(segs, predicate="intersects")
        mask[seg_i] = True
        which[seg_i[::-1]] = ob_i[::-1]  # keep the first hit per segment
        return mask, which

    # -- wall following ------------------------------------------------------------
    def contour(self, index: int) -> Contour:
        """The offset contour of obstacle ``index`` (cached)."""
        c = self._contours.get(index)
        if c is None:
            poly = shapely.buffer(self.obstacles[index], self.offset, quad_segs=QUAD_SEGS)
            ring = shapely.geometry.polygon.orient(poly, 1.0).exterior
            c = Contour(ring=LinearRing(ring.coords), length=float(ring.length), offset=self.offset)
            self._contours[index] = c
        return c

    # -- event jumping -------------------------------------------------------------
    def first_approach(self, points: np.ndarray, travel: float, distance: float) -> float:
        """Smallest forward travel (+y) after which some point comes within ``distance``.

        Conservative: obstacles are inflated by ``distance`` plus a margin that
        covers the inscribed buffer polygon, so the answer is never late.
        Returns ``inf`` if no point comes that close within ``travel``.
        """
        if self.tree is None or travel <= 0.0:
            return math.inf
        pts = np.asarray(points, dtype=float)
        ends = pts + np.array([0.0, travel])
        margin = 0.02 * distance + 1e-6
        seg_i, ob_i = self.tree.query(
            shapely.linestrings(np.stack([pts, ends], axis=1)),
            predicate="dwithin",
            distance=distance + margin,
        )
        if len(seg_i) == 0:
            return math.inf
        zones = shapely.buffer(self.obstacles[ob_i], distance + margin, quad_segs=QUAD_SEGS)
        segs = shapely.linestrings(np.stack([pts[seg_i], ends[seg_i]], axis=1))
        hits = shapely.intersection(segs, zones)
        miny = shapely.bounds(hits)[:, 1]
        ok = ~np.isnan(miny)
        if not ok.any():
            return math.inf
        return float(max(0.0, np.min(miny[ok] - pts[seg_i][ok, 1])))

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
        if self.tree is None or travel <= 0.0 or len(a) == 0:
            return math.inf
        a = np.asarray(a, dtype=float)
        b = np.asarray(b, dtype=float)
        reach = wobble * 1.01 + 1e-9 if wobble > 0.0 else 0.0
        lo = np.minimum(a, b) - reach
        hi = np.maximum(a, b) + (reach, travel + reach)
        link_i, ob_i = self.tree.query(shapely.box(lo[:, 0], lo[:, 1], hi[:, 0], hi[:, 1]))
        if len(link_i) == 0:
            return math.inf
        obstacles = self.obstacles[ob_i]
        if reach > 0.0:
            # Clear links watch the obstacle grown by the wobble, blocked ones
            # the obstacle shrunk by it (which may vanish: then no cover).
            was = blocked[link_i]
            obstacles = obstacles.copy()
            obstacles[~was] = shapely.buffer(obstacles[~was], reach, quad_segs=QUAD_SEGS)
            obstacles[was] = shapely.buffer(obstacles[was], -reach)
        coords, which = shapely.get_coordinates(obstacles, return_index=True)
        shifted = np.concatenate([coords - a[link_i][which], coords - b[link_i][which]])
        owner = np.concatenate([which, which])
        order = np.argsort(owner, kind="stable")  # multipoints wants sorted indices
        # One hull per (link, obstacle) pair; a shrunk obstacle that vanished
        # leaves None (no cover), which the ray below misses.
        points = shapely.multipoints(
            shifted[order], indices=owner[order], out=np.empty(len(link_i), dtype=object)
        )
        hulls = shapely.convex_hull(points)
        ray = shapely.linestrings([[0.0, -1.0], [0.0, travel + 1.0]])
        span = shapely.bounds(shapely.intersection(hulls, ray))  # nan where the ray misses
        start, end = span[:, 1], span[:, 3]
        hit = ~np.isnan(start)
        was = blocked[link_i]
        # Clear links: the first touch ahead. Blocked ones: the end of a cover of t = 0.
        touch = np.where(hit & ~was & (end >= 0.0), np.maximum(start, 0.0), math.inf)
        covering = hit & was & (start <= 0.0) & (end >= 0.0)
        cover_end = np.full(len(a), -math.inf)
        np.maximum.at(cover_end, link_i[covering], end[covering])
        result = float(touch.min(initial=math.inf))
        if blocked.any():
            result = min(result, float(np.maximum(cover_end[blocked], 0.0).min()))
        return result


def sensed_links(self: World, pos: np.ndarray, s_r: float) -> np.ndarray:
    """``seen[i, j]`` as ``covproof.model.memory.sense_links`` computed it at 287cc2f."""
    diff = pos[:, None, :] - pos[None, :, :]
    dist = np.hypot(diff[..., 0], diff[..., 1])
    i, j = np.nonzero(np.triu(dist <= s_r * (1 + 1e-9), 1))
    blocked, _ = self.blocked_segments(pos[i], pos[j])
    seen = np.zeros((len(pos), len(pos)), dtype=bool)
    ok = ~blocked
    seen[i[ok], j[ok]] = True
    seen |= seen.T
    return seen


World.sensed_links = sensed_links
