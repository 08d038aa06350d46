"""The "sparsely spread" precondition (§1) as numbers: which obstacles a split group can meet together.

One reading, used twice: by PRM's layout-level spacing items
(``covproof.properties``) and by the layout generators
(``covproof.generators``), so a generated layout is inside the preconditions
by construction. docs/interpretation.md §14 derives it from the paper.

Two clauses:

- *corridor*: any two obstacles at least ``d`` apart (:func:`paper_min_spacing`);
  a narrower passage is the "narrow corridor" §1 excludes.
- *split window*: two obstacles are *in one split window* when they are
  closer than a strip width across the strips (x) and closer than
  :func:`split_window` along them (y): a half still split around the first
  can meet the second. A group of ``N`` can nest :func:`split_levels` splits
  (§2.3: every subgroup keeps at least 3 robots), so no more obstacles than
  that may reach into one strip pairwise in one window (:func:`nesting_sets`,
  PRM's test). The generators keep the stricter transitive closure of the
  relation over all strips (:func:`window_clusters`) within that bound, so
  what they make PRM accepts.

Readings (:data:`SPACING_READINGS`): ``split-window`` (both clauses, the
default) and ``corridor`` (the first only, the reading before issue 10).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from itertools import combinations

import numpy as np
import shapely

from covproof.params import Params

#: The readings of "sparsely spread", default first.
SPACING_READINGS: tuple[str, ...] = ("split-window", "corridor")
#: Smallest subgroup §2.3 allows ("at least 3 robots").
MIN_SUBGROUP = 3
#: Default tolerance of the window predicates, m (below any sensor's resolution).
SPACING_TOL = 1e-9


def paper_min_spacing(params: Params) -> float:
    """The corridor clause: two obstacles at least ``d`` apart, m."""
    return params.d


def split_window(params: Params) -> float:
    """How far beyond the rear of an obstacle a group still split around it can detect another, m.

    The split ends when robots N/2 and N/2 + 1 meet again past the obstacle
    (§2.2): the rear one of the pair is then a wall-following offset
    ``robot_diameter / 2 + wall_clearance`` past it, the other one row of the
    zigzag ahead (``d cos(pi/4)``, eq. (3)); a leader is at most
    ``lag_bound`` ahead of its middle robot (§3, the "prespecified bound"),
    the robots beside it at most one row ahead of it; and a robot detects an
    obstacle ahead closer than ``d_o`` (§2.2). Their sum; 9.47 m on the
    reference setting.
    """
    row = params.d * math.cos(math.pi / 4.0)
    offset = params.robot_diameter / 2.0 + params.wall_clearance
    return offset + 2.0 * row + params.lag_bound + params.d_o


def split_levels(n: int) -> int:
    """How many splits can nest in a group of ``n`` robots, each half keeping >= 3 robots.

    §2.2's remark splits a group of N* into floor(N*/2) and ceil(N*/2); the
    smaller half decides. 10 robots: 1 (halves of 5 cannot split again);
    12 and 14: 2; 24: 3.
    """
    levels = 0
    while n // 2 >= MIN_SUBGROUP:
        n //= 2
        levels += 1
    return levels


def max_cluster(params: Params, reading: str = "split-window") -> int | None:
    """Most obstacles one split window may hold (``None``: no limit, the corridor reading)."""
    check_reading(reading)
    if reading == "corridor":
        return None
    return max(split_levels(params.N), 1)


def check_reading(reading: str) -> None:
    """Raise ``ValueError`` naming the readings if ``reading`` is not one of them."""
    if reading not in SPACING_READINGS:
        raise ValueError(f"unknown spacing reading {reading!r}; use one of {SPACING_READINGS}")


def box_gaps(a: Sequence[float], b: Sequence[float]) -> tuple[float, float]:
    """Gaps ``(across, along)`` the strips between two bounding boxes ``(x0, y0, x1, y1)``, m (0 if they overlap)."""
    across = max(b[0] - a[2], a[0] - b[2], 0.0)
    along = max(b[1] - a[3], a[1] - b[3], 0.0)
    return across, along


def is_in_one_window(
    params: Params, a: Sequence[float], b: Sequence[float], tol: float = SPACING_TOL
) -> bool:
    """Whether obstacles of bounding boxes ``a`` and ``b`` lie in one split window.

    Closer than the strip width ``params.width`` across the strips *and*
    closer than :func:`split_window` along them; ``tol`` (m) counts a gap
    that equals its bound as clear.
    """
    across, along = box_gaps(a, b)
    return across < params.width - tol and along < split_window(params) - tol


def window_pairs(
    params: Params, obstacles: Sequence[shapely.Polygon], tol: float = SPACING_TOL
) -> list[tuple[int, int]]:
    """Index pairs ``(i, j)``, ``i < j``, of obstacles in one split window."""
    boxes = [ob.bounds for ob in obstacles]
    return [
        (i, j)
        for (i, a), (j, b) in combinations(enumerate(boxes), 2)
        if is_in_one_window(params, a, b, tol)
    ]


def window_clusters(
    params: Params, obstacles: Sequence[shapely.Polygon], tol: float = SPACING_TOL
) -> list[tuple[int, ...]]:
    """Obstacles linked by :func:`is_in_one_window`, largest cluster first (singletons included)."""
    parent = list(range(len(obstacles)))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i, j in window_pairs(params, obstacles, tol):
        parent[root(i)] = root(j)
    groups: dict[int, list[int]] = {}
    for i in range(len(obstacles)):
        groups.setdefault(root(i), []).append(i)
    return sorted((tuple(g) for g in groups.values()), key=lambda g: (-len(g), g))


def nesting_sets(
    params: Params,
    obstacles: Sequence[shapely.Polygon],
    strips: Sequence[tuple[float, float]],
    tol: float = SPACING_TOL,
) -> list[tuple[int, ...]]:
    """Per strip, the largest set of obstacles pairwise in one split window; largest first.

    What PRM judges: a group sweeps one strip at a time (``strips``: the
    ``(x_min, x_max)`` of each), so only obstacles reaching into the same
    strip can be split around together (one straddling two strips counts in
    both), and it can only be split around obstacles that are *all* within
    a window of each other at once: a chain of obstacles each a window from
    the next nests no deeper than two. Along the strip that relation is an
    interval overlap (each obstacle's extent grown by half the window), so the
    largest such set is the most grown extents sharing a point, found at one
    of their starts. :func:`window_clusters` (their transitive closure, over
    all strips) is the generators' stricter, sufficient condition.
    """
    half = max(split_window(params) - tol, 0.0) / 2.0
    found: list[tuple[int, ...]] = []
    for x_min, x_max in strips:
        members = [
            i
            for i, ob in enumerate(obstacles)
            if min(ob.bounds[2], x_max) - max(ob.bounds[0], x_min) > tol
        ]
        starts = {i: obstacles[i].bounds[1] - half for i in members}
        ends = {i: obstacles[i].bounds[3] + half for i in members}
        best: tuple[int, ...] = ()
        for i in members:
            here = tuple(j for j in members if starts[j] <= starts[i] < ends[j])
            if len(here) > len(best):
                best = here
        if best:
            found.append(best)
    return sorted(set(found), key=lambda g: (-len(g), g))


def window_clearance(params: Params, box: Sequence[float], points: np.ndarray) -> np.ndarray:
    """Largest radius of a disc at each point whose obstacle leaves the split window of ``box``, m.

    An obstacle inside the disc of radius ``r`` about a point has gaps to
    ``box`` at least the point's gaps less ``r``; it is out of the window
    when either reaches its bound, so ``r <= max(gap_x - width, gap_y - window)``.
    Negative where no disc is clear. ``points`` has shape ``(k, 2)``.
    """
    x0, y0, x1, y1 = box
    px, py = points[:, 0], points[:, 1]
    gx = np.maximum.reduce([x0 - px, px - x1, np.zeros_like(px)])
    gy = np.maximum.reduce([y0 - py, py - y1, np.zeros_like(py)])
    return np.maximum(gx - params.width, gy - split_window(params))
