"""COL against brute force over every robot pair, interval and obstacle (issue 17).

The checker pre-filters by bounding boxes (per chunk of 64 intervals for
robot pairs, an expanded box per obstacle) and batches the rest; a
pre-filter or batch that drops a candidate makes the margin larger than the
truth and can turn ``violated`` into ``holds``. Here random traces (up to 7
robots, more than two chunks of samples, robots that meet or stay apart,
obstacles) are checked against an independent computation with no
pre-filter: every pair's closest approach on every interval (closed form on
the relative motion) and every path segment's exact distance to every
obstacle.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from tracekit import make_trace

from covproof.coverage import point_segment_distance
from covproof.errors import InputError
from covproof.params import Params
from covproof.properties import check_col
from covproof.properties.collision import CHUNK, obstacle_reach
from covproof.properties.common import judge, positions_at, tolerance

FIELD = (-5.0, -5.0, 45.0, 45.0)


def brute_pairs(pos: np.ndarray) -> float:
    """Smallest centre distance between any two robots at any time."""
    n = pos.shape[1]
    best = np.inf
    for i in range(n):
        for j in range(i + 1, n):
            r = pos[:, j] - pos[:, i]
            d = point_segment_distance(np.zeros_like(r[:-1]), r[:-1], r[1:])
            best = min(best, float(d.min()) if len(d) else np.inf, float(np.hypot(*r[0])))
    return best


def brute_obstacles(pos: np.ndarray, obstacles) -> list[float]:
    """Per obstacle, the smallest distance from any robot path to it."""
    out = []
    for ob in obstacles:
        d = np.inf
        for i in range(pos.shape[1]):
            line = shapely.LineString(pos[:, i]) if len(pos) > 1 else shapely.Point(pos[0, i])
            d = min(d, float(line.distance(ob)))
        out.append(d)
    return out


def random_trace(rng: np.random.Generator):
    n = int(rng.integers(2, 8))
    k = int(rng.choice([2, 3, CHUNK + 1, 2 * CHUNK + 3]))
    spread = rng.choice([1.5, 4.0, 15.0])
    start = rng.uniform(5.0, 35.0, 2) + rng.uniform(-spread, spread, (n, 2))
    step = rng.normal(0.0, rng.choice([0.02, 0.3]), (k, n, 2))
    step[0] = 0.0
    step[:, rng.random(n) < 0.3] = 0.0  # robots standing still
    pos = start[None] + np.cumsum(step, axis=0)
    obstacles = []
    # Obstacles among the robots (some paths run into them) or anywhere.
    near = pos[0, rng.integers(0, n, 3)] + rng.uniform(0.2, 1.0, (3, 2)) * rng.choice(
        [-1, 1], (3, 2)
    )
    places = np.vstack([near[: int(rng.integers(0, 3))], rng.uniform(0.0, 40.0, (2, 2))])
    for c in places[: int(rng.integers(0, 4))]:
        side = rng.uniform(0.3, 1.5)
        obstacles.append([tuple(c + p) for p in [(0, 0), (side, 0), (side, side), (0, side)]])
    mode = rng.random()
    if mode < 0.3:
        # Two robots made to run side by side within millimetres of the diameter.
        kk = int(rng.integers(0, k - 1))
        gap = 0.3 + rng.uniform(-0.003, 0.003)
        pos[kk + 1 :, 1] = pos[kk + 1 :, 0] + [gap, 0.0]
    elif mode < 0.7:
        # Robot 1 jumps across robot 0 within one interval (often at a chunk's
        # edge): they pass within millimetres of the diameter only there.
        kk = min(int(rng.choice([0, CHUNK - 2, CHUNK - 1, CHUNK, 2 * CHUNK - 1, k - 2])), k - 2)
        miss = 2.0 * (0.3 + rng.uniform(-0.003, 0.003))  # the midpoint passes at miss / 2
        pos[: kk + 1, 1] = pos[: kk + 1, 0] + [6.0, -0.5 * miss]
        pos[kk + 1 :, 1] = pos[kk + 1 :, 0] + [-6.0, 0.5 * miss]
    try:
        return make_trace(pos, params=Params(N=n), field=FIELD, obstacles=obstacles)
    except InputError:  # obstacles overlapping each other: draw again
        return None


@pytest.mark.parametrize("seed", range(6))
def test_col_agrees_with_brute_force(seed: int) -> None:
    rng = np.random.default_rng(4000 + seed)
    checked = obstacle_hits = 0
    seen = set()
    while checked < 12:
        trace = random_trace(rng)
        if trace is None:
            continue
        checked += 1
        pos, ra = trace.positions, trace.params.robot_radius
        rr = brute_pairs(pos) - 2 * ra
        ob = [d - ra for d in brute_obstacles(pos, trace.layout.obstacles)]
        truth = min([rr, *ob])
        v = check_col(trace)
        tol = tolerance(trace)
        # Obstacles beyond the pre-filter's reach count at that reach (a lower bound).
        floor = min([rr, *(min(m, obstacle_reach(trace) - ra) for m in ob)])
        assert v.margin <= truth + 1e-12, (seed, checked, v.margin, truth)
        assert v.margin >= floor - 1e-12, (seed, checked, v.margin, floor)
        assert v.verdict == judge("COL", v.margin, tol, strict=False)
        assert v.verdict == judge("COL", truth, tol, strict=False) or abs(truth) <= tol
        seen.add(v.verdict)
        obstacle_hits += bool(ob) and min(ob) < obstacle_reach(trace)
        if v.verdict == "violated":
            w = v.witness
            xy = positions_at(trace, w["time"])
            if w["reason"] == "robots overlap":
                i, j = w["robots"]
                assert np.hypot(*(xy[i] - xy[j])) == pytest.approx(w["distance"], abs=1e-9)
                assert w["distance"] == pytest.approx(rr + 2 * ra, abs=1e-12)
            else:
                (r,) = w["robots"]
                ob_poly = trace.layout.obstacles[w["obstacle"]]
                assert shapely.Point(xy[r]).distance(ob_poly) == pytest.approx(
                    w["distance"], abs=1e-9
                )
                assert w["distance"] < ra
        details = v.details["robot_robot"]
        if np.isfinite(rr):
            assert details["clearance"] == pytest.approx(rr, abs=1e-12)
            i, j = details["robots"]
            xy = positions_at(trace, details["time"])
            assert np.hypot(*(xy[i] - xy[j])) - 2 * ra == pytest.approx(rr, abs=1e-9)
    # The generator must exercise both sides, and the obstacle side too.
    assert seen == {"holds", "violated"}, seen
    assert obstacle_hits, "no case came near an obstacle"


def assert_col_matches_brute_force(trace) -> str:
    """COL's margin between the brute-force truth and its floor; returns the verdict."""
    pos, ra = trace.positions, trace.params.robot_radius
    rr = brute_pairs(pos) - 2 * ra
    ob = [d - ra for d in brute_obstacles(pos, trace.layout.obstacles)]
    truth = min([rr, *ob])
    floor = min([rr, *(min(m, obstacle_reach(trace) - ra) for m in ob)])
    v = check_col(trace)
    assert v.margin is not None and floor - 1e-12 <= v.margin <= truth + 1e-12, (v.margin, truth)
    assert v.verdict == judge("COL", v.margin, tolerance(trace), strict=False)
    return v.verdict


@pytest.mark.parametrize("seed", range(3))
def test_col_agrees_with_brute_force_about_the_origin_in_one_pair_batches(
    seed: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    # The same random traces, moved to straddle the origin (a start distance
    # taken from the sum of positions instead of their difference is then
    # small, and the fallback reach with it), measured one (chunk, pair)
    # batch at a time (the best distance must carry from batch to batch),
    # with the obstacles in reverse order (one no path comes near must not
    # end the search), and cut to their first sample (no interval at all).
    import covproof.properties.collision as collision

    monkeypatch.setattr(collision, "BATCH_INTERVALS", CHUNK)
    rng = np.random.default_rng(4100 + seed)
    seen: set[str] = set()
    checked = 0
    while checked < 8:
        trace = random_trace(rng)
        if trace is None:
            continue
        shift = -trace.positions[0].mean(axis=0)
        obstacles = [
            [tuple(np.asarray(p) + shift) for p in ob.exterior.coords[:-1]]
            for ob in trace.layout.obstacles
        ]
        obstacles = obstacles[::-1]  # obstacles far from every path first
        n = trace.n_robots
        for pos in (trace.positions + shift, trace.positions[:1] + shift):
            moved = make_trace(
                pos, params=Params(N=n), field=(-50.0, -50.0, 50.0, 50.0), obstacles=obstacles
            )
            seen.add(assert_col_matches_brute_force(moved))
        checked += 1
    assert seen == {"holds", "violated"}, seen


@pytest.mark.parametrize("gap", [0.9, 1.05, 1.12])
def test_an_obstacle_just_beyond_the_reach_counts_at_the_reach_less_the_radius(gap: float) -> None:
    # Two robots 10 m apart drive past a square whose nearest side is ``gap``
    # from the first one's path. Beyond the pre-filter's reach (1 m here) the
    # obstacle is not measured, and the margin is the lower bound reach - r;
    # within it, the true clearance gap - r. Either way at most the truth.
    pos = np.array([[(0.0, 0.0), (0.0, 10.0)], [(6.0, 0.0), (6.0, 10.0)]])
    square = [(2.0, gap), (3.0, gap), (3.0, gap + 1.0), (2.0, gap + 1.0)]
    trace = make_trace(pos, params=Params(N=2), field=FIELD, obstacles=[square])
    ra, reach = trace.params.robot_radius, obstacle_reach(trace)
    assert reach == 1.0
    v = check_col(trace)
    assert v.verdict == "holds"
    assert v.margin == pytest.approx(min(gap, reach) - ra, abs=1e-12)
    assert v.margin <= gap - ra + 1e-12
