"""Line of sight between chain neighbours, exactly in continuous time.

Between samples the robots A and B move linearly, so the sightline
``L(u) = [A(u), B(u)]`` sweeps a bilinear patch. A convex obstacle O blocks
it at time u iff the segment meets O's interior, iff no separating axis
exists (2-D separating-axis theorem for a segment and a convex polygon):

* an edge normal n_e of O with both ends outside that edge's half-plane:
  ``n_e . A(u) >= c_e`` and ``n_e . B(u) >= c_e`` (linear in u);
* the sightline's own normal, with every vertex v of O on one side:
  ``cross(B(u) - A(u), v - A(u))`` all >= 0 or all <= 0 (quadratic in u).

Each condition changes truth value only at a root of one of these linear or
quadratic functions, so testing the midpoints between consecutive roots (and
the roots themselves) decides every instant of the interval. Touching
(grazing a vertex, sliding along an edge) is not blocking; the tolerance
absorbs rounding.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from covproof.properties.common import SplitPeriod
from covproof.trace import Trace

#: Candidates handled per vectorised batch (memory: batch x tests x vertices).
BATCH = 512


def link_pieces(
    trace: Trace, periods: list[SplitPeriod]
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Non-exempt parts of every (link, sample interval): ``(link, k, u_lo, u_hi)``."""
    n, kk = trace.n_robots, len(trace.times) - 1
    if n < 2:
        e = np.empty(0)
        return e.astype(int), e.astype(int), e, e
    if kk < 1:
        # One sample: each link's only instant, a piece of zero length at u = 0
        # (a split exempts the open interval after its start, not the start).
        zero = np.zeros(n - 1)
        return np.arange(n - 1), zero.astype(int), zero, zero
    times = trace.times
    links, ks, los, his = [], [], [], []
    by_link: dict[int, list[SplitPeriod]] = {}
    for p in periods:
        if p.pair[1] == p.pair[0] + 1 and 0 <= p.pair[0] < n - 1:
            by_link.setdefault(p.pair[0], []).append(p)
    for i in range(n - 1):
        k = np.arange(kk)
        a, b = times[:-1].copy(), times[1:].copy()
        for p in by_link.get(i, []):
            t1 = p.t1 if p.rejoined else np.inf
            apart = (b <= p.t0) | (a >= t1)
            left = ~apart & (a <= p.t0)
            right = ~apart & (b >= t1)
            k = np.concatenate((k[apart], k[left], k[right]))
            a, b = (
                np.concatenate((a[apart], a[left], np.maximum(a[right], t1))),
                np.concatenate((b[apart], np.minimum(b[left], p.t0), b[right])),
            )
        span = times[k + 1] - times[k]
        links.append(np.full(len(k), i))
        ks.append(k)
        los.append((a - times[k]) / span)
        his.append((b - times[k]) / span)
    return (
        np.concatenate(links),
        np.concatenate(ks),
        np.clip(np.concatenate(los), 0, 1),
        np.clip(np.concatenate(his), 0, 1),
    )


@dataclass(frozen=True, slots=True)
class SightPieces:
    """Every non-exempt (link, time piece) with whether an obstacle hides the link.

    ``link[j]`` is the link (robots link, link+1), ``t0[j]..t1[j]`` the piece,
    ``some[j]`` whether the sightline is blocked at some instant of it,
    ``whole[j]`` whether one obstacle blocks it throughout (exact: blocking
    changes only at the roots of the separating-axis functions), ``at_end[j]``
    whether it is blocked at the piece's last instant ``t1[j]``.
    """

    link: np.ndarray
    t0: np.ndarray
    t1: np.ndarray
    some: np.ndarray
    whole: np.ndarray
    at_end: np.ndarray


def sight_pieces(trace: Trace, periods: list[SplitPeriod], tol: float) -> SightPieces:
    """Blocked-somewhere and blocked-throughout flags of every non-exempt piece, in
    (link, time) order."""
    link, k, lo, hi = link_pieces(trace, periods)
    some = np.zeros(len(link), dtype=bool)
    whole = np.zeros(len(link), dtype=bool)
    at_end = np.zeros(len(link), dtype=bool)
    pos, times = trace.positions, trace.times
    k1 = np.minimum(k + 1, len(pos) - 1)  # k itself for a one-sample trace
    if len(link) and trace.layout.obstacles:
        a0, a1 = pos[k, link], pos[k1, link]
        b0, b1 = pos[k, link + 1], pos[k1, link + 1]
        e0, e1 = a0 + lo[:, None] * (a1 - a0), a0 + hi[:, None] * (a1 - a0)
        e2, e3 = b0 + lo[:, None] * (b1 - b0), b0 + hi[:, None] * (b1 - b0)
        bmin = np.minimum(np.minimum(e0, e1), np.minimum(e2, e3))
        bmax = np.maximum(np.maximum(e0, e1), np.maximum(e2, e3))
        for ob in trace.layout.obstacles:
            ox0, oy0, ox1, oy1 = ob.bounds
            near = np.flatnonzero(
                (bmin[:, 0] < ox1 - tol)
                & (bmax[:, 0] > ox0 + tol)
                & (bmin[:, 1] < oy1 - tol)
                & (bmax[:, 1] > oy0 + tol)
            )
            verts = np.asarray(ob.exterior.coords)[:-1]
            quads = np.stack([e0[near], e1[near], e2[near], e3[near]], axis=1)
            near = near[~_hull_separated(quads, verts, tol)]
            for s in range(0, len(near), BATCH):
                c = near[s : s + BATCH]
                hit, full, last = _blocking(a0[c], a1[c], b0[c], b1[c], lo[c], hi[c], verts, tol)
                some[c] |= hit
                whole[c] |= full & hit
                at_end[c] |= last
    t0 = times[k] + lo * (times[k1] - times[k])
    t1 = times[k] + hi * (times[k1] - times[k])
    order = np.lexsort((t0, link))
    return SightPieces(link[order], t0[order], t1[order], some[order], whole[order], at_end[order])


def _hull_separated(pts: np.ndarray, verts: np.ndarray, tol: float) -> np.ndarray:
    """For each 4-point set (``(C, 4, 2)``): is its convex hull separated from the polygon ``verts``?

    Separating-axis test with the polygon's edge normals, then (for the sets
    not yet separated) the normals of the six point-pair directions, a
    superset of the hull's edge normals. A pre-filter of ``_blocking``: a
    separated set cannot be blocked at any instant.
    """
    edges = np.roll(verts, -1, axis=0) - verts
    axes_o = np.column_stack([edges[:, 1], -edges[:, 0]])
    axes_o = axes_o / np.hypot(axes_o[:, 0], axes_o[:, 1])[:, None]
    proj_v = verts @ axes_o.T  # (V, M)
    proj_p = pts @ axes_o.T  # (C, 4, M)
    gap = np.maximum(
        proj_p.min(axis=1) - proj_v.max(axis=0), proj_v.min(axis=0) - proj_p.max(axis=1)
    )
    separated = np.any(gap >= -tol, axis=1)
    rest = np.flatnonzero(~separated)
    if len(rest) == 0:
        return separated
    q = pts[rest]
    vx, vy = verts[:, 0], verts[:, 1]
    for i, j in ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)):
        nx = -(q[:, j, 1] - q[:, i, 1])
        ny = q[:, j, 0] - q[:, i, 0]
        norm = np.hypot(nx, ny)
        ok = norm > 0.0
        nx, ny = nx / np.where(ok, norm, 1.0), ny / np.where(ok, norm, 1.0)
        pq = q[:, :, 0] * nx[:, None] + q[:, :, 1] * ny[:, None]  # (R, 4)
        pv = vx[None, :] * nx[:, None] + vy[None, :] * ny[:, None]  # (R, V)
        g = np.maximum(pq.min(axis=1) - pv.max(axis=1), pv.min(axis=1) - pq.max(axis=1))
        separated[rest] |= ok & (g >= -tol)
    return separated


def _blocking(
    a0: np.ndarray,
    a1: np.ndarray,
    b0: np.ndarray,
    b1: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    verts: np.ndarray,
    tol: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For each candidate: is the sightline blocked somewhere in [lo, hi], is it
    blocked throughout [lo, hi], and is it blocked at u = hi.

    Blocking changes only at the roots, so the roots and the midpoints between
    them decide every instant: all of them blocked means blocked throughout.
    """
    m = len(verts)
    edges = np.roll(verts, -1, axis=0) - verts
    normal = np.column_stack([edges[:, 1], -edges[:, 0]])  # outward for a CCW ring
    normal /= np.hypot(normal[:, 0], normal[:, 1])[:, None]
    offset = (normal * verts).sum(axis=1)
    da, db = a1 - a0, b1 - b0
    # Linear roots: n . A(u) = c and n . B(u) = c.
    roots = [
        _linear_roots(a0 @ normal.T - offset, da @ normal.T),
        _linear_roots(b0 @ normal.T - offset, db @ normal.T),
    ]
    # Quadratic roots: cross(D(u), v - A(u)) = 0, D = B - A.
    d0, dd = b0 - a0, db - da
    w0 = verts[None, :, :] - a0[:, None, :]  # (C, M, 2)
    c0 = _cross(d0[:, None, :], w0)
    c1 = _cross(dd[:, None, :], w0) - _cross(d0, da)[:, None]
    c2 = np.repeat(-_cross(dd, da)[:, None], m, axis=1)
    roots += list(_quadratic_roots(c2, c1, c0))
    r = np.concatenate([lo[:, None], hi[:, None], *roots], axis=1)
    r = np.where((r >= lo[:, None]) & (r <= hi[:, None]), r, lo[:, None])
    r.sort(axis=1)
    mids = 0.5 * (r[:, 1:] + r[:, :-1])
    tests = np.concatenate([r, mids], axis=1)
    order = np.argsort(tests, axis=1, kind="stable")
    tests = np.take_along_axis(tests, order, axis=1)  # (C, P) in time order
    au = a0[:, None, :] + tests[..., None] * da[:, None, :]
    bu = b0[:, None, :] + tests[..., None] * db[:, None, :]
    sa = au @ normal.T - offset  # (C, P, M) signed distance outside edge m
    sb = bu @ normal.T - offset
    by_edge = np.any(np.minimum(sa, sb) >= -tol, axis=2)
    dvec = bu - au
    length = np.hypot(dvec[..., 0], dvec[..., 1])
    side = _cross(dvec[:, :, None, :], verts[None, None, :, :] - au[:, :, None, :])
    with np.errstate(invalid="ignore", divide="ignore"):
        side = side / length[..., None]
    proper = length > tol
    by_line = proper & (np.all(side >= -tol, axis=2) | np.all(side <= tol, axis=2))
    blocked = ~by_edge & ~by_line
    # tests are in time order and include hi: the last column is the piece's end.
    return blocked.any(axis=1), blocked.all(axis=1), blocked[:, -1]


def _cross(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    return p[..., 0] * q[..., 1] - p[..., 1] * q[..., 0]


def _linear_roots(c0: np.ndarray, c1: np.ndarray) -> np.ndarray:
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(c1 != 0.0, -c0 / np.where(c1 != 0.0, c1, 1.0), np.nan)


def _quadratic_roots(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Real roots of a u^2 + b u + c (NaN where none); linear when a = 0."""
    disc = b * b - 4.0 * a * c
    ok = disc >= 0.0
    sq = np.sqrt(np.where(ok, disc, 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        # Numerically stable form: q = -(b + sign(b) sqrt(disc)) / 2.
        q = -0.5 * (b + np.where(b >= 0.0, sq, -sq))
        r1 = np.where(
            a != 0.0,
            q / np.where(a != 0.0, a, 1.0),
            np.where(b != 0.0, -c / np.where(b != 0.0, b, 1.0), np.nan),
        )
        r2 = np.where((a != 0.0) & (q != 0.0), c / np.where(q != 0.0, q, 1.0), np.nan)
    r1 = np.where(ok | (a == 0.0), r1, np.nan)
    r2 = np.where(ok, r2, np.nan)
    return r1, r2
