"""Line of sight piece by piece against dense time sampling (issue 17).

:func:`covproof.properties.sight.sight_pieces` decides, for every
non-exempt (link, time piece), whether an obstacle blocks the sightline at
some instant, throughout, and at the piece's end; LOS builds its episodes
(and so its verdict) from these flags alone. Here three robots move
linearly over several sample intervals among two random convex obstacles,
link (1, 2) split for a while, and every flag is compared with dense
sampling of each piece:

* the pieces tile each link's time exactly, minus the split (a piece lost
  is an instant never examined);
* an instant where the sightline runs more than 1 um inside an obstacle lies
  in a piece flagged ``some`` (and ``at_end`` if it is the piece's end);
* a piece flagged ``whole`` has no instant whose sightline clears every
  obstacle by more than 1 um; likewise ``at_end`` at its end.

Half the cases slide one obstacle to where the dense sampling first sees
the sightline reach 0.5 um into it (bisection), where the blocked instants
are few and shallow.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from tracekit import event, make_trace

from covproof.params import Params
from covproof.properties import check_los
from covproof.properties.common import split_periods, tolerance
from covproof.properties.sight import sight_pieces

UM = 1e-6
OPEN = Params(N=3, d=6.0, s_t=6.0, s_r=30.0)
FIELD = (-15.0, -15.0, 25.0, 25.0)
TIMES = np.array([0.0, 1.0, 2.5, 3.0, 4.0])
SPLIT = (1.2, 2.7)  # link (1, 2) exempt from the middle of interval 1 to that of 2


def random_convex(rng: np.random.Generator, centre: np.ndarray) -> np.ndarray:
    n = int(rng.integers(3, 8))
    ang = np.sort(rng.uniform(0.0, 2 * np.pi, n))
    rad = rng.uniform(0.8, 2.2)
    return centre + rad * np.column_stack([np.cos(ang), np.sin(ang)])


def sightlines(pos: np.ndarray, link: int, t: np.ndarray) -> np.ndarray:
    """Linestrings between robots ``link`` and ``link + 1`` at times ``t``."""
    xy = np.stack(
        [
            np.column_stack([np.interp(t, TIMES, pos[:, r, c]) for c in (0, 1)])
            for r in (link, link + 1)
        ],
        axis=1,
    )
    return shapely.linestrings(xy)


def depth(lines: np.ndarray, poly) -> np.ndarray:
    """How deep each sightline runs into ``poly`` (its chord's midpoint to the boundary)."""
    chords = shapely.intersection(lines, poly)
    mids = shapely.line_interpolate_point(chords, 0.5, normalized=True)
    d = shapely.distance(mids, poly.exterior)
    return np.where(shapely.is_empty(chords) | (shapely.length(chords) == 0.0), 0.0, d)


def deepest(pos: np.ndarray, obstacles: list, t: np.ndarray) -> np.ndarray:
    """``(links, len(t))``: the largest depth over the obstacles."""
    return np.array(
        [
            np.max([depth(sightlines(pos, i, t), ob) for ob in obstacles], axis=0)
            for i in range(pos.shape[1] - 1)
        ]
    )


def clear_by(pos: np.ndarray, obstacles: list, t: np.ndarray) -> np.ndarray:
    """``(links, len(t))``: the sightline's distance to the nearest obstacle (0 if it touches)."""
    return np.array(
        [
            np.min([shapely.distance(sightlines(pos, i, t), ob) for ob in obstacles], axis=0)
            for i in range(pos.shape[1] - 1)
        ]
    )


def make_case(rng: np.random.Generator, to_edge: bool):
    """A trace and, for ``to_edge``, the (link, instant)s first seen blocked (or None)."""
    edge: list[tuple[int, float]] = []
    pos = rng.uniform(-3.0, 13.0, (len(TIMES), 3, 2))
    # Centres 5 m apart, radii at most 2.2 m: disjoint unless slid together.
    obstacles = [random_convex(rng, rng.uniform([1.5, 3.0], [2.5, 7.0])) for _ in range(2)]
    obstacles[1] = obstacles[1] + [6.0, 0.0]
    if to_edge:
        dense = np.linspace(TIMES[0], TIMES[-1], 401)
        step = rng.normal(size=2)
        step /= np.hypot(*step)

        def deep(s: float) -> bool:
            polys = [shapely.Polygon(obstacles[0] + s * step)]
            return bool(deepest(pos, polys, dense).max() > 0.5 * UM)

        grid = np.linspace(-14.0, 14.0, 29)
        hits = [s for s in grid if deep(s)]
        if not hits or deep(grid[0]):
            return None
        out, inside = grid[0], hits[0]
        for _ in range(26):
            mid = 0.5 * (out + inside)
            out, inside = (out, mid) if deep(mid) else (mid, inside)
        obstacles[0] = obstacles[0] + inside * step
        if shapely.Polygon(obstacles[0]).distance(shapely.Polygon(obstacles[1])) < 0.1:
            return None
        # The few shallow instants where the sightline first reaches in.
        d = deepest(pos, [shapely.Polygon(obstacles[0])], dense)
        edge = [(int(i), float(dense[k])) for i, k in zip(*np.nonzero(d > 0.5 * UM), strict=True)]
    events = [
        event(TIMES[0], "start", (0, 1, 2), strip=0),
        event(SPLIT[0], "split", (1, 2)),
        event(SPLIT[1], "rejoin", (1, 2)),
        event(TIMES[-1], "strip_end", (0, 1, 2), strip=0),
        event(TIMES[-1], "finish", (0, 1, 2), strip=0),
    ]
    trace = make_trace(
        pos,
        TIMES,
        params=OPEN,
        field=FIELD,
        obstacles=[[tuple(p) for p in ob] for ob in obstacles],
        events=events,
    )
    if len(trace.layout.obstacles) != 2:
        return None
    return trace, edge


def assert_pieces_agree_with_dense_sampling(trace, edge) -> tuple[int, int]:
    """Check every piece and the ``edge`` instants; returns (pieces blocked somewhere, pieces)."""
    tol = tolerance(trace)
    pieces = sight_pieces(trace, split_periods(trace), tol)
    pos, obstacles = trace.positions, list(trace.layout.obstacles)
    end = TIMES[-1]
    for i, exempt in ((0, None), (1, SPLIT)):
        mine = pieces.link == i
        t0, t1 = pieces.t0[mine], pieces.t1[mine]
        # Tiled in time order: from the start to the end, gaps only at the split.
        assert t0[0] == pytest.approx(TIMES[0]) and t1[-1] == pytest.approx(end)
        gaps = [(b, a) for b, a in zip(t1[:-1], t0[1:], strict=True) if a > b + 1e-12]
        assert np.all(t1 >= t0)
        if exempt is None:
            assert gaps == []
        else:
            assert gaps == [pytest.approx(exempt)]
    for i, t in edge:
        inside = (pieces.link == i) & (pieces.t0 <= t) & (pieces.t1 >= t)
        exempt = i == 1 and SPLIT[0] < t < SPLIT[1]
        assert exempt or pieces.some[inside].any(), (i, t)
    blocked = 0
    for j in range(len(pieces.link)):
        i, a, b = int(pieces.link[j]), pieces.t0[j], pieces.t1[j]
        t = np.linspace(a, b, 81)
        deep = deepest(pos, obstacles, t)[i]
        gap = clear_by(pos, obstacles, t)[i]
        if deep.max() > UM:
            assert pieces.some[j], (i, a, b, float(deep.max()))
        if deep[-1] > UM:
            assert pieces.at_end[j], (i, a, b)
        if pieces.whole[j]:
            assert gap.max() <= UM, (i, a, b, float(gap.max()))
        if pieces.at_end[j]:
            assert gap[-1] <= UM, (i, a, b)
        if pieces.whole[j] or pieces.at_end[j]:
            assert pieces.some[j]
        # Never blocked where the sightline stays farther from every obstacle
        # than its ends move between two dense instants.
        step = np.abs(np.diff(pos, axis=0)).max() * (b - a) / 80 * 3.0 + UM
        if gap.min() > step:
            assert not pieces.some[j], (i, a, b, float(gap.min()))
        blocked += bool(pieces.some[j])
    return blocked, len(pieces.link)


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("to_edge", [False, True])
def test_sight_pieces_agree_with_dense_sampling(seed: int, to_edge: bool) -> None:
    rng = np.random.default_rng(3000 + seed + 100 * to_edge)
    checked = blocked = clear = edges = 0
    for _ in range(8):
        case = make_case(rng, to_edge)
        if case is None:
            continue
        hit, total = assert_pieces_agree_with_dense_sampling(*case)
        checked += 1
        edges += len(case[1])
        blocked += hit
        clear += total - hit
    # The generator must produce what it is meant to: cases, blocked and clear pieces.
    assert checked >= 4
    assert blocked and clear
    assert edges or not to_edge


SQUARE = [(2.5, 4.5), (3.5, 4.5), (3.5, 5.5), (2.5, 5.5)]


@pytest.mark.parametrize("side", ["left", "right", "bottom", "top"])
@pytest.mark.parametrize(("depth", "blocked"), [(3 * UM, True), (0.0, False), (-3 * UM, False)])
def test_a_sightline_along_each_edge_of_a_square(side: str, depth: float, blocked: bool) -> None:
    # A fixed sightline parallel to one edge of the square, ``depth`` inside
    # it: the whole sightline's bounding box lies within micrometres of that
    # edge, so a pre-filter that trims the obstacle's box by more misses it.
    x0, y0, x1, y1 = 2.5, 4.5, 3.5, 5.5
    if side in ("left", "right"):
        x = x0 + depth if side == "left" else x1 - depth
        a, b = (x, 0.0), (x, 10.0)
    else:
        y = y0 + depth if side == "bottom" else y1 - depth
        a, b = (0.0, y), (6.0, y)
    pos = np.array([[a, b, (8.0, 8.0)], [a, b, (8.0, 8.0)]])
    trace = make_trace(pos, [0.0, 1.0], params=OPEN, field=FIELD, obstacles=[SQUARE])
    pieces = sight_pieces(trace, [], tolerance(trace))
    first = pieces.link == 0
    assert bool(pieces.some[first].any()) is blocked
    assert bool(pieces.whole[first].all()) is blocked


def test_only_a_split_of_chain_neighbours_exempts_their_link() -> None:
    # A split naming robots 0 and 2 exempts no link: link (0, 1) stays
    # checked throughout (and is blocked by the square all along).
    pos = np.array([[(3.0, 0.0), (3.0, 10.0), (8.0, 8.0)]] * 2)
    events = [
        event(0.0, "start", (0, 1, 2), strip=0),
        event(0.25, "split", (0, 2)),
        event(0.75, "rejoin", (0, 2)),
        event(1.0, "finish", (0, 1, 2), strip=0),
    ]
    trace = make_trace(pos, [0.0, 1.0], params=OPEN, field=FIELD, obstacles=[SQUARE], events=events)
    pieces = sight_pieces(trace, split_periods(trace), tolerance(trace))
    first = pieces.link == 0
    assert pieces.t0[first].tolist() == [0.0] and pieces.t1[first].tolist() == [1.0]
    assert pieces.whole[first].all()


@pytest.mark.parametrize(("depth", "blocked"), [(3 * UM, True), (-3 * UM, False)])
def test_short_edges_and_short_sightlines_keep_the_tolerance(depth: float, blocked: bool) -> None:
    # A 400-gon of radius 0.6 m (edges under 1 cm) and a sightline 5 cm long
    # just inside (or outside) one edge's middle: the tolerance (4e-8 m here)
    # must not grow with 1 / edge length or 1 / sightline length.
    n = 400
    ang = (np.arange(n) + 0.5) * 2 * np.pi / n
    poly = [(5.0 + 0.6 * np.cos(a), 5.0 + 0.6 * np.sin(a)) for a in ang]
    apothem = 0.6 * np.cos(np.pi / n)
    x = 5.0 + apothem - depth  # the edge straddling angle 0 is vertical at x = 5 + apothem
    a, b = (x, 4.975), (x, 5.025)
    pos = np.array([[a, b, (8.0, 8.0)], [a, b, (8.0, 8.0)]])
    trace = make_trace(pos, [0.0, 1.0], params=OPEN, field=FIELD, obstacles=[poly])
    pieces = sight_pieces(trace, [], tolerance(trace))
    assert bool(pieces.some[pieces.link == 0].any()) is blocked


def make_degenerate_case(rng: np.random.Generator):
    """Motions and obstacles that zero the root formulas' coefficients exactly.

    Robots translating in parallel (a formation's common case: the quadratic
    degenerates to a line), standing still (no roots at all), and an
    obstacle's vertices exactly on a sightline at a sample instant (a root at
    the interval's end, the constant term 0 there). Sightlines are levelled at
    random samples; each obstacle is a diamond whose left and right vertices
    lie on one of them.
    """
    pos = rng.uniform(-3.0, 13.0, (len(TIMES), 3, 2))
    for k in range(len(TIMES) - 1):
        mode = rng.integers(4)
        if mode == 0:  # all translate by robot 0's displacement
            pos[k + 1, 1:] = pos[k, 1:] + (pos[k + 1, 0] - pos[k, 0])
        elif mode == 1:  # one link translates, the other robot does not
            r = int(rng.integers(2))
            pos[k + 1, r + 1] = pos[k, r + 1] + (pos[k + 1, r] - pos[k, r])
        elif mode == 2:  # everybody stands still
            pos[k + 1] = pos[k]
    obstacles = []
    for cx in (4.0, 11.0):
        k, i = int(rng.integers(len(TIMES))), int(rng.integers(2))
        pos[k, i + 1, 1] = pos[k, i, 1]  # link i level at sample k ...
        y0 = float(pos[k, i, 1])
        lo, hi = sorted((float(pos[k, i, 0]), float(pos[k, i + 1, 0])))
        x = float(np.clip(cx, lo + 0.3, hi - 0.3)) if hi - lo > 0.8 else cx
        w, h = rng.uniform(0.2, 0.6), rng.uniform(0.3, 1.5)
        # ... with both side vertices of the diamond on it (exactly: same y).
        obstacles.append([(x - w, y0), (x, y0 - h), (x + w, y0), (x, y0 + h)])
    events = [
        event(TIMES[0], "start", (0, 1, 2), strip=0),
        event(SPLIT[0], "split", (1, 2)),
        event(SPLIT[1], "rejoin", (1, 2)),
        event(TIMES[-1], "strip_end", (0, 1, 2), strip=0),
        event(TIMES[-1], "finish", (0, 1, 2), strip=0),
    ]
    if shapely.Polygon(obstacles[0]).distance(shapely.Polygon(obstacles[1])) < 0.1:
        return None
    trace = make_trace(pos, TIMES, params=OPEN, field=FIELD, obstacles=obstacles, events=events)
    if len(trace.layout.obstacles) != 2:
        return None
    return trace, []


@pytest.mark.parametrize("seed", range(4))
def test_degenerate_motions_agree_with_dense_sampling(seed: int) -> None:
    rng = np.random.default_rng(5000 + seed)
    checked = blocked = clear = 0
    for _ in range(10):
        case = make_degenerate_case(rng)
        if case is None:
            continue
        hit, total = assert_pieces_agree_with_dense_sampling(*case)
        checked += 1
        blocked += hit
        clear += total - hit
    assert checked >= 6
    assert blocked and clear


@pytest.mark.parametrize("scale", [1.0, 0.1])
@pytest.mark.parametrize("turn", range(4))
@pytest.mark.parametrize("toward", [1.0, -1.0])
def test_a_sightline_translating_across_a_small_obstacle_is_blocked_mid_interval(
    turn: int, toward: float, scale: float
) -> None:
    # Robots 0 and 1 translate side by side (exactly equal displacements: the
    # quadratic's leading coefficient is 0) and sweep their 10 m sightline
    # across a diamond 0.2 m across, 30 % of the way: blocked only while the
    # diamond's vertices cross the sightline (u in [0.29, 0.31]), an instant
    # found only through those vertices' roots, not the edges' (0.79, 0.81)
    # nor their midpoints. At scale 0.1 the linear coefficient is exactly +-1.
    rot = scale * np.linalg.matrix_power(np.array([[0.0, -1.0], [1.0, 0.0]]), turn)
    a0, b0 = np.array([-5.0, -5.0]), np.array([5.0, -5.0])
    move = np.array([0.0, 10.0])
    c = np.array([0.0, -2.0])
    diamond = [c + (0.0, -0.1), c + (0.1, 0.0), c + (0.0, 0.1), c + (-0.1, 0.0)]
    start, end = [a0, b0, (9.0, 9.0)], [a0 + move, b0 + move, (9.0, 9.0)]
    if toward < 0:
        start, end = end, start  # sweeping the other way: at u in [0.69, 0.71]
    pos = np.array([start, end]) @ rot.T
    trace = make_trace(
        pos, [0.0, 1.0], params=OPEN, field=FIELD, obstacles=[[tuple(rot @ p) for p in diamond]]
    )
    pieces = sight_pieces(trace, [], tolerance(trace))
    first = pieces.link == 0
    assert pieces.some[first].tolist() == [True]
    assert not pieces.whole[first].any() and not pieces.at_end[first].any()


def test_a_one_sample_trace_checks_its_only_instant() -> None:
    # A trace of one sample has no interval; its instant is still an instant
    # of the run (and its end): a link hidden there is lost at the end. It
    # used to give no pieces at all, so LOS said holds.
    pos = np.array([[(3.0, 0.0), (3.0, 10.0), (8.0, 8.0)]])
    for obstacles, hidden in (([SQUARE], True), ([], False)):
        trace = make_trace(pos, [0.0], params=OPEN, field=FIELD, obstacles=obstacles)
        pieces = sight_pieces(trace, [], tolerance(trace))
        assert pieces.link.tolist() == [0, 1]
        assert pieces.t0.tolist() == [0.0, 0.0] and pieces.t1.tolist() == [0.0, 0.0]
        assert pieces.some.tolist() == [hidden, False]
        assert pieces.at_end.tolist() == [hidden, False]
        assert check_los(trace).verdict == ("violated" if hidden else "holds")
