"""Compiled geometric primitives of the engine, on plain arrays (numba, cached).

Obstacles are an :class:`ObstacleTable`: counter-clockwise vertex rings
padded to one length, their vertex counts and bounding boxes. Every kernel
takes the table's arrays and whole batches of points or segments, so one
call answers a question for every robot (or every link) at once; a bounding
box test skips far obstacles. The kernels replace the shapely calls of
:class:`~covproof.model.world.World` and answer the same questions to
floating rounding (``tests/test_kernels.py`` checks them against shapely on
recorded engine calls and on generated polygons).

This module imports numba: open it only through
:func:`covproof.model.compiled.kernels`, which sets the cache folder first.
Layouts guarantee convex obstacles; the distance and segment kernels hold for
any simple polygon, the hull and buffer kernels (:mod:`~covproof.model.kernels_jump`)
need convexity.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: Bounding boxes are widened by this (m) before pruning, so rounding in the
#: box test can never drop an obstacle that the exact test would keep.
BOX_SLACK = 1e-9


# ----------------------------------------------------------------- scalar helpers
@njit(cache=True)
def point_segment_distance(px, py, ax, ay, bx, by):
    """Distance from (px, py) to the segment a-b, computed as GEOS computes it.

    (``Distance::pointToSegment``: the same operations in the same order, so
    that distances, and the ties between them, round as in the shapely engine.)
    """
    if ax == bx and ay == by:
        return math.sqrt((px - ax) * (px - ax) + (py - ay) * (py - ay))
    len2 = (bx - ax) * (bx - ax) + (by - ay) * (by - ay)
    r = ((px - ax) * (bx - ax) + (py - ay) * (by - ay)) / len2
    if r <= 0.0:
        return math.sqrt((px - ax) * (px - ax) + (py - ay) * (py - ay))
    if r >= 1.0:
        return math.sqrt((px - bx) * (px - bx) + (py - by) * (py - by))
    s = ((ay - py) * (bx - ax) - (ax - px) * (by - ay)) / len2
    return abs(s) * math.sqrt(len2)


@njit(cache=True)
def projection_factor(px, py, ax, ay, bx, by):
    """GEOS's ``LineSegment::projectionFactor`` (0 and 1 exactly at the ends)."""
    if px == ax and py == ay:
        return 0.0
    if px == bx and py == by:
        return 1.0
    dx, dy = bx - ax, by - ay
    return ((px - ax) * dx + (py - ay) * dy) / (dx * dx + dy * dy)


@njit(cache=True)
def closest_point(px, py, ax, ay, bx, by):
    """GEOS's ``LineSegment::closestPoint``: an end exactly, or the projection."""
    f = projection_factor(px, py, ax, ay, bx, by)
    if 0.0 < f < 1.0:
        return ax + f * (bx - ax), ay + f * (by - ay)
    d0 = math.sqrt((px - ax) * (px - ax) + (py - ay) * (py - ay))
    d1 = math.sqrt((px - bx) * (px - bx) + (py - by) * (py - by))
    if d0 < d1:
        return ax, ay
    return bx, by


@njit(cache=True)
def segment_length(ax, ay, bx, by):
    """GEOS's ``Coordinate::distance``."""
    return math.sqrt((bx - ax) * (bx - ax) + (by - ay) * (by - ay))


@njit(cache=True)
def orient(ax, ay, bx, by, cx, cy):
    """Twice the signed area of a-b-c (> 0: counter-clockwise)."""
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


@njit(cache=True)
def is_on_segment(ax, ay, bx, by, cx, cy):
    """Whether c, collinear with a-b, lies within its bounding box."""
    return min(ax, bx) <= cx <= max(ax, bx) and min(ay, by) <= cy <= max(ay, by)


@njit(cache=True)
def has_crossing(ax, ay, bx, by, cx, cy, dx, dy):
    """Whether the closed segments a-b and c-d share a point."""
    d1 = orient(cx, cy, dx, dy, ax, ay)
    d2 = orient(cx, cy, dx, dy, bx, by)
    d3 = orient(ax, ay, bx, by, cx, cy)
    d4 = orient(ax, ay, bx, by, dx, dy)
    if ((d1 > 0.0 and d2 < 0.0) or (d1 < 0.0 and d2 > 0.0)) and (
        (d3 > 0.0 and d4 < 0.0) or (d3 < 0.0 and d4 > 0.0)
    ):
        return True
    if d1 == 0.0 and is_on_segment(cx, cy, dx, dy, ax, ay):
        return True
    if d2 == 0.0 and is_on_segment(cx, cy, dx, dy, bx, by):
        return True
    if d3 == 0.0 and is_on_segment(ax, ay, bx, by, cx, cy):
        return True
    return d4 == 0.0 and is_on_segment(ax, ay, bx, by, dx, dy)


@njit(cache=True)
def segment_segment_distance(ax, ay, bx, by, cx, cy, dx, dy):
    """Distance between the closed segments a-b and c-d."""
    if has_crossing(ax, ay, bx, by, cx, cy, dx, dy):
        return 0.0
    return min(
        min(
            point_segment_distance(ax, ay, cx, cy, dx, dy),
            point_segment_distance(bx, by, cx, cy, dx, dy),
        ),
        min(
            point_segment_distance(cx, cy, ax, ay, bx, by),
            point_segment_distance(dx, dy, ax, ay, bx, by),
        ),
    )


@njit(cache=True)
def is_inside(px, py, verts, count):
    """Whether (px, py) is inside or on the polygon ``verts[:count]`` (crossing number)."""
    inside = False
    j = count - 1
    for i in range(count):
        xi, yi = verts[i, 0], verts[i, 1]
        xj, yj = verts[j, 0], verts[j, 1]
        if point_segment_distance(px, py, xi, yi, xj, yj) == 0.0:
            return True
        if (yi > py) != (yj > py):
            x_cross = xi + (py - yi) * (xj - xi) / (yj - yi)
            if px < x_cross:
                inside = not inside
        j = i
    return inside


@njit(cache=True)
def point_polygon_distance(px, py, verts, count):
    """Distance from a point to a polygon (0 inside)."""
    if is_inside(px, py, verts, count):
        return 0.0
    best = math.inf
    j = count - 1
    for i in range(count):
        d = point_segment_distance(px, py, verts[j, 0], verts[j, 1], verts[i, 0], verts[i, 1])
        best = min(best, d)
        j = i
    return best


@njit(cache=True)
def segment_polygon_distance(ax, ay, bx, by, verts, count):
    """Distance from the segment a-b to a polygon (0 if they meet)."""
    if is_inside(ax, ay, verts, count) or is_inside(bx, by, verts, count):
        return 0.0
    best = math.inf
    j = count - 1
    for i in range(count):
        d = segment_segment_distance(
            ax, ay, bx, by, verts[j, 0], verts[j, 1], verts[i, 0], verts[i, 1]
        )
        best = min(best, d)
        if best == 0.0:
            return 0.0
        j = i
    return best


@njit(cache=True)
def box_gap(lox, loy, hix, hiy, box):
    """Distance between the box [lo, hi] and an obstacle's bounding box (0 if they overlap)."""
    gx = max(0.0, max(box[0] - hix, lox - box[2]))
    gy = max(0.0, max(box[1] - hiy, loy - box[3]))
    return math.hypot(gx, gy)


# ----------------------------------------------------------------- batch kernels
@njit(cache=True)
def nearest_obstacles(points, verts, counts, boxes, within):
    """Distance from each point to its nearest obstacle and that obstacle (lowest index on ties).

    Obstacles farther than ``within`` are not looked at: such points get
    ``inf`` and -1.
    """
    m = points.shape[0]
    dist = np.full(m, np.inf)
    idx = np.full(m, -1, dtype=np.int64)
    for k in range(m):
        px, py = points[k, 0], points[k, 1]
        best = math.inf
        for o in range(counts.shape[0]):
            gap = box_gap(px, py, px, py, boxes[o])
            if gap > within + BOX_SLACK or gap > best + BOX_SLACK:
                continue
            d = point_polygon_distance(px, py, verts[o], counts[o])
            if d < best and d <= within:
                best = d
                idx[k] = o
        if idx[k] >= 0:
            dist[k] = best
    return dist, idx


@njit(cache=True)
def nearest_boundary_points(points, which, verts, counts, rings, ring_counts):
    """The point of obstacle ``which[k]`` nearest to ``points[k]`` (the point itself inside).

    As GEOS finds it: the first segment of the stored ring at the least
    distance, and its closest point.
    """
    m = points.shape[0]
    out = np.empty((m, 2))
    for k in range(m):
        px, py = points[k, 0], points[k, 1]
        o = which[k]
        out[k, 0], out[k, 1] = px, py
        if is_inside(px, py, verts[o], counts[o]):
            continue
        best = math.inf
        for i in range(ring_counts[o] - 1):
            ax, ay = rings[o, i, 0], rings[o, i, 1]
            bx, by = rings[o, i + 1, 0], rings[o, i + 1, 1]
            d = point_segment_distance(px, py, ax, ay, bx, by)
            if d < best:
                best = d
                out[k, 0], out[k, 1] = closest_point(px, py, ax, ay, bx, by)
    return out


@njit(cache=True)
def blocked_segments(a, b, verts, counts, boxes, buffer):
    """Which segments a[k]-b[k] come within ``buffer`` of an obstacle, and the first one.

    ``buffer = 0``: the segment meets the obstacle (line of sight). The
    obstacle reported is the lowest-indexed one hit (-1 where free).
    """
    m = a.shape[0]
    mask = np.zeros(m, dtype=np.bool_)
    which = np.full(m, -1, dtype=np.int64)
    for k in range(m):
        ax, ay, bx, by = a[k, 0], a[k, 1], b[k, 0], b[k, 1]
        lox, loy, hix, hiy = min(ax, bx), min(ay, by), max(ax, bx), max(ay, by)
        for o in range(counts.shape[0]):
            if box_gap(lox, loy, hix, hiy, boxes[o]) > buffer + BOX_SLACK:
                continue
            d = segment_polygon_distance(ax, ay, bx, by, verts[o], counts[o])
            if d <= buffer:
                mask[k] = True
                which[k] = o
                break
    return mask, which


@njit(cache=True)
def pairs_within(pos, reach):
    """Index pairs i < j of points at most ``reach`` apart, in (i, j) order.

    Points are sorted by x once and each scans forward only while the x gap is
    within ``reach`` (O(N log N + pairs) for a strip-shaped group).
    """
    n = pos.shape[0]
    order = np.argsort(pos[:, 0], kind="mergesort")
    found_i = np.empty(n * 8, dtype=np.int64)
    found_j = np.empty(n * 8, dtype=np.int64)
    count = 0
    for u in range(n):
        i = order[u]
        for w in range(u + 1, n):
            j = order[w]
            if pos[j, 0] - pos[i, 0] > reach:
                break
            if math.hypot(pos[i, 0] - pos[j, 0], pos[i, 1] - pos[j, 1]) <= reach:
                if count == found_i.shape[0]:
                    found_i = np.concatenate((found_i, np.empty(count, dtype=np.int64)))
                    found_j = np.concatenate((found_j, np.empty(count, dtype=np.int64)))
                found_i[count] = min(i, j)
                found_j[count] = max(i, j)
                count += 1
    key = found_i[:count] * n + found_j[:count]
    keep = np.argsort(key, kind="mergesort")
    return found_i[:count][keep], found_j[:count][keep]


@njit(cache=True)
def sensed_links(pos, verts, counts, boxes, s_r):
    """``seen[i, j]``: robots i and j within ``s_r`` (relative 1e-9) and in line of sight."""
    n = pos.shape[0]
    seen = np.zeros((n, n), dtype=np.bool_)
    reach = s_r * (1 + 1e-9)
    i, j = pairs_within(pos, reach)
    blocked, _ = blocked_segments(pos[i], pos[j], verts, counts, boxes, 0.0)
    for k in range(i.shape[0]):
        if not blocked[k]:
            seen[i[k], j[k]] = True
            seen[j[k], i[k]] = True
    return seen


# ------------------------------------------------------------------- contours
@njit(cache=True)
def ring_locate(ring, px, py):
    """Arc length along a closed ring (vertex rows, first = last) of its point nearest (px, py).

    GEOS's ``LengthIndexOfPoint``: the first segment at the least distance,
    measured from its start by the projection factor times its length.
    """
    best = math.inf
    where = 0.0
    start = 0.0
    for i in range(ring.shape[0] - 1):
        ax, ay, bx, by = ring[i, 0], ring[i, 1], ring[i + 1, 0], ring[i + 1, 1]
        length = segment_length(ax, ay, bx, by)
        d = point_segment_distance(px, py, ax, ay, bx, by)
        f = projection_factor(px, py, ax, ay, bx, by)
        if f <= 0.0:
            measure = start
        elif f <= 1.0:
            measure = start + f * length
        else:
            measure = start + length
        if d < best:
            best = d
            where = measure
        start += length
    return where


@njit(cache=True)
def ring_point_at(ring, s):
    """The point at arc length ``s`` (0 <= s <= length) along a closed ring (GEOS's interpolation)."""
    last = ring.shape[0] - 1
    if s <= 0.0:
        return ring[0, 0], ring[0, 1]
    total = 0.0
    for i in range(last):
        ax, ay, bx, by = ring[i, 0], ring[i, 1], ring[i + 1, 0], ring[i + 1, 1]
        length = segment_length(ax, ay, bx, by)
        if total + length > s:
            f = (s - total) / length
            if f <= 0.0:
                return ax, ay
            if f >= 1.0:
                return bx, by
            return (bx - ax) * f + ax, (by - ay) * f + ay
        total += length
    return ring[last, 0], ring[last, 1]
