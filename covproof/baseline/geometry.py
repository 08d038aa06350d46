"""Obstacles as the baseline's robots meet them: convex outlines split into two sides.

A robot centre keeps ``robot_radius + gap`` from every obstacle, so the
baseline works with each obstacle buffered by that amount (the *centre
obstacle*, still convex). Its outline splits at the lowest and the highest
vertex into a left and a right side chain, each monotone in y: the x of a
side at a height is one :func:`numpy.interp`, for any number of heights at
once, and a leader that follows a side walks the chain's vertices.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon

#: Circle segments per quarter turn of the buffered outlines.
QUAD_SEGS = 8
#: Heights closer than this count as equal (m).
EPS = 1e-9


@dataclass(frozen=True, slots=True)
class Side:
    """One y-monotone side of a centre obstacle: vertices by increasing y."""

    ys: np.ndarray
    xs: np.ndarray

    def x_at(self, y: float | np.ndarray) -> np.ndarray:
        return np.interp(y, self.ys, self.xs)

    def first_reach(self, x: float, y0: float, y1: float, rightwards: bool) -> float | None:
        """Lowest height in ``[y0, y1]`` where the side reaches abscissa ``x``; ``None`` if it does not.

        ``rightwards``: where the side's x first rises to ``x``; otherwise
        where it first falls to ``x``. Exact: the side is linear between its
        vertices.
        """
        lo, hi = max(y0, self.ys[0]), min(y1, self.ys[-1])
        if hi < lo:
            return None
        inner = (self.ys > lo) & (self.ys < hi)
        ys = np.concatenate(([lo], self.ys[inner], [hi]))
        f = self.x_at(ys) - x if rightwards else x - self.x_at(ys)
        past = np.nonzero(f >= 0.0)[0]
        if len(past) == 0:
            return None
        i = int(past[0])
        if i == 0:
            return float(ys[0])
        return float(ys[i - 1] + (ys[i] - ys[i - 1]) * (-f[i - 1]) / (f[i] - f[i - 1]))

    def path(self, y0: float, y1: float) -> np.ndarray:
        """Points of the side from height ``y0`` to ``y1`` (either order), vertices included."""
        lo, hi = min(y0, y1), max(y0, y1)
        inner = (self.ys > lo) & (self.ys < hi)
        ys = np.concatenate(([lo], self.ys[inner], [hi]))
        pts = np.column_stack([self.x_at(ys), ys])
        return pts if y0 <= y1 else pts[::-1]


@dataclass(frozen=True, slots=True)
class CentreObstacle:
    """An obstacle buffered by the centre clearance, with its two sides."""

    index: int
    polygon: Polygon
    bottom: float
    top: float
    left: Side
    right: Side

    def span(self, y: float) -> tuple[float, float] | None:
        """``(lo, hi)``: the x range a centre may not enter at height ``y``; ``None`` outside."""
        if y < self.bottom or y > self.top:
            return None
        return float(self.left.x_at(y)), float(self.right.x_at(y))

    def split_height(self, diameter: float) -> float:
        """Lowest height, a little above the bottom, where the two sides are a robot apart.

        The two new leaders of a split start there (they would touch at the bottom vertex).
        """
        ys = np.linspace(self.bottom, self.top, 257)
        wide = self.right.x_at(ys) - self.left.x_at(ys) >= diameter + 1e-3
        if not wide.any():
            return self.top
        return float(ys[np.nonzero(wide)[0][0]])

    def merge_height(self, diameter: float) -> float:
        """Highest height, a little below the top, where the two sides are a robot apart.

        The two leaders that went round the obstacle wait there for the merge
        (they would touch at the top vertex).
        """
        ys = np.linspace(self.bottom, self.top, 257)
        wide = self.right.x_at(ys) - self.left.x_at(ys) >= diameter + 1e-3
        if not wide.any():
            return self.bottom
        return float(ys[np.nonzero(wide)[0][-1]])


def centre_obstacles(obstacles: list[Polygon], clearance: float) -> tuple[CentreObstacle, ...]:
    """Buffer every (local-frame, convex) obstacle by ``clearance`` and split its outline."""
    out = []
    for k, ob in enumerate(obstacles):
        poly = shapely.buffer(ob, clearance, quad_segs=QUAD_SEGS)
        ring = np.asarray(poly.exterior.coords)[:-1]
        if shapely.LinearRing(ring).is_ccw is False:
            ring = ring[::-1]
        lo = int(np.argmin(ring[:, 1] - 1e-12 * ring[:, 0]))
        ring = np.roll(ring, -lo, axis=0)
        top = int(np.argmax(ring[:, 1]))
        right = ring[: top + 1]  # counter-clockwise from the bottom: the right side
        left = np.vstack([ring[top:], ring[:1]])[::-1]  # clockwise from the bottom
        out.append(
            CentreObstacle(
                k,
                poly,
                float(ring[0, 1]),
                float(ring[top, 1]),
                _monotone(left),
                _monotone(right),
            )
        )
    return tuple(out)


def _monotone(chain: np.ndarray) -> Side:
    """The chain as a y-increasing function.

    A flat bottom or top edge keeps its end on this side (the outermost
    point): the last point of the bottom run and the first of the top run.
    """
    ys, xs = np.maximum.accumulate(chain[:, 1]), chain[:, 0]
    bottom = ys <= ys[0] + 1e-12
    top = ys >= ys[-1] - 1e-12
    keep = ~bottom & ~top
    keep[np.nonzero(bottom)[0][-1]] = True
    keep[np.nonzero(top)[0][0]] = True
    return Side(ys[keep].copy(), xs[keep].copy())


def drop_collinear(pts: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    """The polyline without its repeated points and the interior points where it does not bend.

    A robot that drives a polyline at constant speed passes them at the
    times it would anyway, so dropping them changes nothing but the number
    of waypoints (and so of trace samples).
    """
    pts = np.asarray(pts, float)
    if len(pts) < 3:
        return pts
    step = np.diff(pts, axis=0)
    keep = np.concatenate(([True], np.hypot(*step.T) > tol))
    pts = pts[keep]
    if len(pts) < 3:
        return pts
    a, b = np.diff(pts[:-1], axis=0), np.diff(pts[1:], axis=0)
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    dot = (a * b).sum(axis=1)
    bends = (np.abs(cross) > tol * np.hypot(*a.T) * np.hypot(*b.T)) | (dot <= 0.0)
    return pts[np.concatenate(([True], bends, [True]))]


def spans_at(obstacles: tuple[CentreObstacle, ...], y: float) -> list[tuple[int, float, float]]:
    """``(index, lo, hi)`` of every centre obstacle met at height ``y``, by lo."""
    found = []
    for ob in obstacles:
        s = ob.span(y)
        if s is not None:
            found.append((ob.index, s[0], s[1]))
    return sorted(found, key=lambda item: item[1])


def interiors(obstacles: tuple[CentreObstacle, ...]) -> shapely.Geometry | None:
    """The union of the centre obstacles shrunk by 1 mm (what a move may not enter), prepared."""
    if not obstacles:
        return None
    inner = shapely.union_all([shapely.buffer(ob.polygon, -1e-3) for ob in obstacles])
    shapely.prepare(inner)
    return inner


def is_blocked(inner: shapely.Geometry | None, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per segment ``a[i] -> b[i]``: does it enter ``inner`` (from :func:`interiors`)?"""
    if inner is None:
        return np.zeros(len(a), dtype=bool)
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    return np.asarray(shapely.intersects(lines, inner), dtype=bool)


def detour(obstacles: tuple[CentreObstacle, ...], a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Points from ``a`` to ``b`` (ends included) that go round every centre obstacle in the way.

    Where the straight segment crosses a (convex) centre obstacle it is
    replaced by the shorter way round that obstacle's outline, from where the
    segment enters to where it leaves; repeated (a few times) in case the way
    round one outline cuts another.
    """
    path = np.vstack([a, b]).astype(float)
    for _ in range(4):
        out = [path[:1]]
        changed = False
        for p0, p1 in itertools.pairwise(path):
            piece = _round_one(obstacles, p0, p1)
            changed |= len(piece) > 2
            out.append(piece[1:])
        path = np.vstack(out)
        if not changed:
            break
    return path


def _round_one(obstacles: tuple[CentreObstacle, ...], a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``[a, ..., b]``: round the first centre obstacle whose interior the segment crosses."""
    seg = shapely.LineString([a, b])
    best = None
    for ob in obstacles:
        inner = shapely.buffer(ob.polygon, -1e-3)
        if not shapely.intersects(seg, inner):
            continue
        cut = shapely.intersection(seg, ob.polygon)
        coords = shapely.get_coordinates(cut)
        if len(coords) < 2:
            continue
        along = np.hypot(*(coords - a).T)
        entry, exit_ = coords[np.argmin(along)], coords[np.argmax(along)]
        if best is None or along.min() < best[0]:
            best = (float(along.min()), ob, entry, exit_)
    if best is None:
        return np.vstack([a, b])
    _, ob, entry, exit_ = best
    ring = shapely.LineString(np.asarray(ob.polygon.exterior.coords))
    total = ring.length
    s0, s1 = ring.project(shapely.Point(entry)), ring.project(shapely.Point(exit_))
    verts = np.asarray(ring.coords)
    dist = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(verts, axis=0).T))))
    forward = (s1 - s0) % total
    if forward <= total / 2:  # the shorter way round
        d = (dist - s0) % total
        inner_pts = verts[:-1][np.argsort(d[:-1])]
        inner_pts = inner_pts[np.sort(d[:-1]) < forward]
    else:
        d = (s0 - dist) % total
        inner_pts = verts[:-1][np.argsort(d[:-1])]
        inner_pts = inner_pts[np.sort(d[:-1]) < total - forward]
    return np.vstack([a, entry, inner_pts, exit_, b])
