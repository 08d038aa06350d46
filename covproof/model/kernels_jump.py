"""Compiled kernels of the event jump: first approach and first change of a sensed link.

They answer :meth:`World.first_approach` and :meth:`World.first_link_change`
on plain arrays (see :mod:`~covproof.model.kernels` for the obstacle table).
Where the shapely code drew a buffered obstacle, these kernels draw the
polygon GEOS 3.14 draws: its buffer-input simplification first, then for a
positive distance the offset curve walked in stored order with round joins
(the offset edge ends and ``round(turn / (pi / 2 / quad_segs))`` equal arc
steps; no arc where the ends are closer than r / 1000; points closer than
r / 10^4 merged), and for a negative distance the intersection of the
simplified polygon's inward half planes. So the answers agree with the
shapely ones to floating rounding (``tests/test_kernels.py``), and a jump
that stops on the control-period grid stops on the same period. Convex
obstacles only (layouts guarantee it).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from covproof.model.kernels import box_gap, orient, point_segment_distance


@njit(cache=True)
def is_ccw_ring(ring, count):
    """Whether the closed ring ``ring[:count]`` runs counter-clockwise."""
    area = 0.0
    for i in range(count - 1):
        area += ring[i, 0] * ring[i + 1, 1] - ring[i + 1, 0] * ring[i, 1]
    return area > 0.0


@njit(cache=True)
def offset_segment(ax, ay, bx, by, side, r):
    """GEOS's offset of the segment a-b by ``r`` to the left (side 1) or right (side -1)."""
    dx, dy = bx - ax, by - ay
    length = math.sqrt(dx * dx + dy * dy)
    if length == 0.0:  # an edge too short to square (below 1e-154 m): no direction
        return ax, ay, bx, by
    ux, uy = side * r * dx / length, side * r * dy / length
    return ax - uy, ay + ux, bx - uy, by + ux


@njit(cache=True)
def add_point(out, m, x, y, min_gap):
    """Append (x, y) unless it is within ``min_gap`` of the last point; the new count."""
    if m > 0 and math.hypot(x - out[m - 1, 0], y - out[m - 1, 1]) < min_gap:
        return m
    out[m, 0], out[m, 1] = x, y
    return m + 1


@njit(cache=True)
def grown_polygon(ring, count, r, quad_segs):
    """GEOS's round-join ``buffer(polygon, r)``, r > 0, of the stored exterior ``ring[:count]``.

    The offset curve as GEOS 3.14 draws it before noding (for a convex
    polygon it is the buffer): shallow concavities simplified away, the ring
    walked in stored order, each outside corner joined by the offset ends and
    ``round(turn / (pi / 2 / quad_segs))`` equal arc steps (no arc where the
    ends are closer than r / 1000), points closer than r / 10^4 merged.
    """
    ccw = is_ccw_ring(ring, count)
    side = -1 if ccw else 1
    simp = geos_simplified(ring, count, 0.01 * r, side)
    n = simp.shape[0] - 1
    quantum = math.pi / 2.0 / quad_segs
    out = np.empty((n * (4 * quad_segs + 8) + 8, 2))
    m = 0
    min_gap = r * 1e-4
    s1x, s1y, s2x, s2y = simp[n - 1, 0], simp[n - 1, 1], simp[0, 0], simp[0, 1]
    for i in range(1, n + 1):
        px, py = simp[i, 0], simp[i, 1]
        if px == s2x and py == s2y:
            continue
        s0x, s0y, s1x, s1y, s2x, s2y = s1x, s1y, s2x, s2y, px, py
        b0x, b0y, e0x, e0y = offset_segment(s0x, s0y, s1x, s1y, side, r)
        b1x, b1y, e1x, e1y = offset_segment(s1x, s1y, s2x, s2y, side, r)
        turn = orient(s0x, s0y, s1x, s1y, s2x, s2y)
        if turn == 0.0:
            continue
        if (turn < 0.0) == (side == 1):  # outside turn
            if math.hypot(e0x - b1x, e0y - b1y) < r * 1e-3:
                m = add_point(out, m, e0x, e0y, min_gap)
                continue
            if i != 1:
                m = add_point(out, m, e0x, e0y, min_gap)
            start = math.atan2(e0y - s1y, e0x - s1x)
            end = math.atan2(b1y - s1y, b1x - s1x)
            if turn < 0.0:
                if start <= end:
                    start += 2.0 * math.pi
            elif start >= end:
                start -= 2.0 * math.pi
            m = add_point(out, m, e0x, e0y, min_gap)
            total = abs(start - end)
            steps = int(total / quantum + 0.5)
            if steps >= 1:
                inc = total / steps
                sign = -1.0 if turn < 0.0 else 1.0
                for k in range(steps):
                    angle = start + sign * k * inc
                    m = add_point(
                        out, m, s1x + r * math.cos(angle), s1y + r * math.sin(angle), min_gap
                    )
            m = add_point(out, m, b1x, b1y, min_gap)
        else:
            # inside turn (a concavity too deep to simplify): where the offsets meet
            den = (e0x - b0x) * (e1y - b1y) - (e0y - b0y) * (e1x - b1x)
            if den != 0.0:
                t = ((b1x - b0x) * (e1y - b1y) - (b1y - b0y) * (e1x - b1x)) / den
                m = add_point(out, m, b0x + t * (e0x - b0x), b0y + t * (e0y - b0y), min_gap)
            else:
                m = add_point(out, m, e0x, e0y, min_gap)
    return out[:m].copy()


@njit(cache=True)
def is_shallow(px, py, ax, ay, bx, by, tol):
    """GEOS's test: the point within ``tol`` of the segment a-b."""
    return point_segment_distance(px, py, ax, ay, bx, by) < tol


@njit(cache=True)
def geos_simplified(ring, count, tol, side):
    """The stored ring ``ring[:count]`` (closed) after GEOS's buffer-input simplification.

    GEOS (``BufferInputLineSimplifier``) deletes, in stored order and until
    nothing changes, a vertex that turns towards ``side`` (1: left, -1:
    right), lies within ``tol`` of the chord of its neighbours, and whose
    incoming edge is shorter than ``tol`` (GEOS's sampled test as GEOS calls
    it); the first two vertices and the last are never deleted.
    """
    deleted = np.zeros(count, dtype=np.bool_)
    changed = True
    while changed:
        changed = False
        index = 1
        mid = next_kept(deleted, index)
        last = next_kept(deleted, mid)
        while last < count:
            p0, p1, p2 = ring[index], ring[mid], ring[last]
            turn = orient(p0[0], p0[1], p1[0], p1[1], p2[0], p2[1])
            gone = False
            if (
                turn * side > 0.0
                and is_shallow(p1[0], p1[1], p0[0], p0[1], p2[0], p2[1], tol)
                and is_shallow_sampled(ring, index, mid, last, tol)
            ):
                deleted[mid] = True
                gone = True
                changed = True
            index = last if gone else mid
            mid = next_kept(deleted, index)
            last = next_kept(deleted, mid)
    kept = np.empty((count, 2))
    k = 0
    for i in range(count):
        if not deleted[i]:
            kept[k] = ring[i]
            k += 1
    return kept[:k].copy()


@njit(cache=True)
def next_kept(deleted, index):
    nxt = index + 1
    while nxt < deleted.shape[0] and deleted[nxt]:
        nxt += 1
    return nxt


@njit(cache=True)
def is_shallow_sampled(ring, i0, i1, i2, tol):
    """GEOS's sampled test, as GEOS calls it: the middle vertex near p0-ring[i], i0 <= i < i2."""
    p0 = ring[i0]
    p1 = ring[i1]
    inc = max((i2 - i0) // 10, 1)
    for i in range(i0, i2, inc):
        if not is_shallow(p1[0], p1[1], p0[0], p0[1], ring[i, 0], ring[i, 1], tol):
            return False
    return True


@njit(cache=True)
def shrunk_polygon(ring, ring_count, r):
    """The polygon with stored exterior ``ring[:ring_count]`` eroded by ``r`` > 0 as GEOS does it.

    GEOS's simplification first (:func:`geos_simplified`), then the exact
    erosion of that convex polygon: the intersection of its edges' inward
    half planes (maybe empty).
    """
    ccw = is_ccw_ring(ring, ring_count)
    # GEOS buffers a negative distance on the right, and a CCW ring mirrored.
    closed = geos_simplified(ring, ring_count, 0.01 * r, 1 if ccw else -1)
    verts = closed[:-1].copy() if ccw else closed[::-1][:-1].copy()
    count = verts.shape[0]
    if count < 3:
        return np.empty((0, 2))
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
def first_approach(points, travel, distance, verts, counts, boxes, rings, ring_counts, quad_segs):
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
                zone = grown_polygon(rings[o], ring_counts[o], r, quad_segs)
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
def first_link_change(
    a, b, blocked, travel, wobble, verts, counts, boxes, rings, ring_counts, quad_segs
):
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
                    poly = shrunk_polygon(rings[o], ring_counts[o], reach)
                else:
                    poly = grown_polygon(rings[o], ring_counts[o], reach, quad_segs)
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
