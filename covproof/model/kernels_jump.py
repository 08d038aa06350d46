"""Compiled kernels of the event jump: first approach and first change of a sensed link.

They answer :meth:`World.first_approach` and :meth:`World.first_link_change`
on plain arrays (see :mod:`~covproof.model.kernels` for the obstacle table).
Where the shapely code drew a buffered obstacle, these kernels draw the same
polygon: GEOS's round-join buffer of a convex polygon puts, at each corner,
the two offset edge ends and ``round(turn / (pi / 2 / quad_segs))`` equal
steps of the arc between them, all on the true offset curve; a negative
buffer of a convex polygon is the intersection of its edges' inward half
planes. So the answers agree with the shapely ones to floating rounding,
and a jump that stops on the control-period grid stops on the same period.
Convex obstacles only (layouts guarantee it).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from covproof.model.kernels import box_gap


@njit(cache=True)
def grown_polygon(verts, count, r, quad_segs):
    """The round-join buffer of the convex CCW polygon ``verts[:count]`` by ``r`` > 0."""
    quantum = math.pi / 2.0 / quad_segs
    out = np.empty((3 * count + 4 * quad_segs + 4, 2))
    m = 0
    for i in range(count):
        prev = verts[(i - 1) % count]
        v = verts[i]
        nxt = verts[(i + 1) % count]
        dx0, dy0 = v[0] - prev[0], v[1] - prev[1]
        dx1, dy1 = nxt[0] - v[0], nxt[1] - v[1]
        l0, l1 = math.hypot(dx0, dy0), math.hypot(dx1, dy1)
        # outward normals of a counter-clockwise ring
        start = math.atan2(-dx0 / l0, dy0 / l0)
        end = math.atan2(-dx1 / l1, dy1 / l1)
        out[m, 0], out[m, 1] = v[0] + r * dy0 / l0, v[1] - r * dx0 / l0
        m += 1
        ex, ey = v[0] + r * dy1 / l1, v[1] - r * dx1 / l1
        # GEOS: a straight (or inward) corner, or offset ends closer than
        # r / 1000, gets no arc and only the first end.
        straight = dx0 * dy1 - dy0 * dx1 <= 0.0
        if straight or math.hypot(ex - out[m - 1, 0], ey - out[m - 1, 1]) < r * 1e-3:
            continue
        if start >= end:
            start -= 2.0 * math.pi
        total = end - start
        steps = int(total / quantum + 0.5)
        if steps >= 1:
            inc = total / steps
            for k in range(1, steps):
                angle = start + k * inc
                out[m, 0], out[m, 1] = v[0] + r * math.cos(angle), v[1] + r * math.sin(angle)
                m += 1
        out[m, 0], out[m, 1] = v[0] + r * dy1 / l1, v[1] - r * dx1 / l1
        m += 1
    return out[:m]


@njit(cache=True)
def shrunk_polygon(verts, count, r):
    """The convex CCW polygon ``verts[:count]`` eroded by ``r`` > 0 (maybe empty)."""
    poly = verts[:count].copy()
    for i in range(count):
        ax, ay = verts[i, 0], verts[i, 1]
        bx, by = verts[(i + 1) % count, 0], verts[(i + 1) % count, 1]
        length = math.hypot(bx - ax, by - ay)
        if length == 0.0:
            continue
        # keep the side at distance >= r to the left of a-b (inside)
        nx, ny = -(by - ay) / length, (bx - ax) / length
        c = nx * ax + ny * ay + r
        m = poly.shape[0]
        out = np.empty((2 * m + 1, 2))
        k = 0
        for j in range(m):
            px, py = poly[j, 0], poly[j, 1]
            qx, qy = poly[(j + 1) % m, 0], poly[(j + 1) % m, 1]
            sp = nx * px + ny * py - c
            sq = nx * qx + ny * qy - c
            if sp >= 0.0:
                out[k, 0], out[k, 1] = px, py
                k += 1
            if (sp >= 0.0) != (sq >= 0.0):
                f = sp / (sp - sq)
                out[k, 0], out[k, 1] = px + f * (qx - px), py + f * (qy - py)
                k += 1
        poly = out[:k].copy()
        if k < 3:
            return np.empty((0, 2))
    return poly


@njit(cache=True)
def vertical_span(poly, x):
    """Lowest and highest y of the closed polygon ``poly`` on the line at ``x`` (nan if it misses)."""
    lo, hi = math.inf, -math.inf
    m = poly.shape[0]
    for j in range(m):
        ax, ay = poly[j, 0], poly[j, 1]
        bx, by = poly[(j + 1) % m, 0], poly[(j + 1) % m, 1]
        if ax == x:
            lo, hi = min(lo, ay), max(hi, ay)
        if (ax < x < bx) or (bx < x < ax):
            y = ay + (x - ax) * (by - ay) / (bx - ax)
            lo, hi = min(lo, y), max(hi, y)
    if lo > hi:
        return math.nan, math.nan
    return lo, hi


@njit(cache=True)
def first_approach(points, travel, distance, verts, counts, boxes, quad_segs):
    """Smallest forward travel (+y) after which some point comes within ``distance``.

    The obstacles are grown by ``distance`` plus the margin of
    :meth:`World.first_approach` (their buffer polygons are inscribed in the
    true offset curve). ``inf`` if nothing is met within ``travel``.
    """
    margin = 0.02 * distance + 1e-6
    r = distance + margin
    best = math.inf
    for o in range(counts.shape[0]):
        zone = np.empty((0, 2))
        for k in range(points.shape[0]):
            px, py = points[k, 0], points[k, 1]
            if box_gap(px, py, px, py + travel, boxes[o]) > r:
                continue
            if zone.shape[0] == 0:
                zone = grown_polygon(verts[o], counts[o], r, quad_segs)
            lo, hi = vertical_span(zone, px)
            if math.isnan(lo) or hi < py or lo > py + travel:
                continue
            best = min(best, max(0.0, max(lo, py) - py))
    return best


@njit(cache=True)
def convex_hull(points):
    """Counter-clockwise convex hull of a point set (Andrew's monotone chain)."""
    n = points.shape[0]
    pts = points.copy()
    for i in range(1, n):  # insertion sort by (x, y): a few dozen points
        x, y = pts[i, 0], pts[i, 1]
        j = i - 1
        while j >= 0 and (pts[j, 0] > x or (pts[j, 0] == x and pts[j, 1] > y)):
            pts[j + 1] = pts[j]
            j -= 1
        pts[j + 1, 0], pts[j + 1, 1] = x, y
    hull = np.empty((2 * n + 1, 2))
    k = 0
    for i in range(n):
        while (
            k >= 2
            and (hull[k - 1, 0] - hull[k - 2, 0]) * (pts[i, 1] - hull[k - 2, 1])
            - (hull[k - 1, 1] - hull[k - 2, 1]) * (pts[i, 0] - hull[k - 2, 0])
            <= 0.0
        ):
            k -= 1
        hull[k] = pts[i]
        k += 1
    lower = k + 1
    for i in range(n - 2, -1, -1):
        while (
            k >= lower
            and (hull[k - 1, 0] - hull[k - 2, 0]) * (pts[i, 1] - hull[k - 2, 1])
            - (hull[k - 1, 1] - hull[k - 2, 1]) * (pts[i, 0] - hull[k - 2, 0])
            <= 0.0
        ):
            k -= 1
        hull[k] = pts[i]
        k += 1
    return hull[: max(k - 1, 1)]


@njit(cache=True)
def link_cover(poly, ax, ay, bx, by, travel):
    """The interval of t in [-1, travel + 1] at which the link a-b moved by (0, t) meets ``poly``.

    That is the ray x = 0 through conv((poly - a) U (poly - b)); nan if none.
    """
    m = poly.shape[0]
    if m == 0:
        return math.nan, math.nan
    shifted = np.empty((2 * m, 2))
    for j in range(m):
        shifted[j, 0], shifted[j, 1] = poly[j, 0] - ax, poly[j, 1] - ay
        shifted[m + j, 0], shifted[m + j, 1] = poly[j, 0] - bx, poly[j, 1] - by
    lo, hi = vertical_span(convex_hull(shifted), 0.0)
    if math.isnan(lo) or hi < -1.0 or lo > travel + 1.0:
        return math.nan, math.nan
    return max(lo, -1.0), min(hi, travel + 1.0)


@njit(cache=True)
def first_link_change(a, b, blocked, travel, wobble, verts, counts, boxes, quad_segs):
    """Smallest forward travel after which some link a[k]-b[k] may change sight.

    The kernel of :meth:`World.first_link_change` (which explains the rule).
    """
    reach = wobble * 1.01 + 1e-9 if wobble > 0.0 else 0.0
    touch = math.inf
    n = a.shape[0]
    cover_end = np.full(n, -math.inf)
    for k in range(n):
        ax, ay, bx, by = a[k, 0], a[k, 1], b[k, 0], b[k, 1]
        lox, loy = min(ax, bx) - reach, min(ay, by) - reach
        hix, hiy = max(ax, bx) + reach, max(ay, by) + travel + reach
        for o in range(counts.shape[0]):
            if box_gap(lox, loy, hix, hiy, boxes[o]) > 0.0:
                continue
            poly = verts[o, : counts[o]].copy()
            if reach > 0.0:
                if blocked[k]:
                    poly = shrunk_polygon(verts[o], counts[o], reach)
                else:
                    poly = grown_polygon(verts[o], counts[o], reach, quad_segs)
            start, end = link_cover(poly, ax, ay, bx, by, travel)
            if math.isnan(start):
                continue
            if not blocked[k] and end >= 0.0:
                touch = min(touch, max(start, 0.0))
            if blocked[k] and start <= 0.0 and end >= 0.0:
                cover_end[k] = max(cover_end[k], end)
    result = touch
    for k in range(n):
        if blocked[k]:
            result = min(result, max(cover_end[k], 0.0))
    return result
