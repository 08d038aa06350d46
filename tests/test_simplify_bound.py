"""The simplification's certified error, checked chord by chord (issue 17).

COV's ``holds`` rests on one claim of :mod:`covproof.coverage.simplify`: every
raw vertex lies within ``max_error`` of the chord that replaced it (hence,
by the module's lemma, chord and raw sub-path are within ``max_error`` of
each other), and with ``min_depth`` no kept interior vertex is shallower
than it (so GEOS buffers the line as given). A simplifier that keeps too
few vertices, measures the error with the line instead of the segment, or
under-reports the error breaks one of these checks.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from covproof.coverage import point_segment_distance, simplify_paths
from covproof.coverage.simplify import HALVING_LEVEL, simplify_flat


def chord_distances(path: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """Each raw vertex's distance to the chord (between kept vertices) that replaces it."""
    j = np.arange(len(path))
    seg = np.clip(np.searchsorted(keep, j, side="right") - 1, 0, max(len(keep) - 2, 0))
    if len(keep) == 1:
        return np.hypot(*(path - path[keep[0]]).T)
    return point_segment_distance(path, path[keep[seg]], path[keep[seg + 1]])


def assert_certified(pos: np.ndarray, eps: float, min_depth: float = 0.0) -> float:
    sp = simplify_paths(pos, eps, min_depth=min_depth)
    for i, keep in enumerate(sp.keep):
        path = pos[:, i]
        assert keep[0] == 0
        assert np.all(np.diff(keep) > 0)
        # The path's end is kept (an exact duplicate of it may stand in).
        assert np.array_equal(path[keep[-1]], path[-1])
        assert np.all(path[keep[-1] :] == path[-1])
        d = chord_distances(path, keep)
        assert d.max() <= sp.max_error + 1e-12, (i, int(np.argmax(d)), d.max(), sp.max_error)
        if min_depth > 0.0 and len(keep) >= 3:
            p = path[keep]
            depth = point_segment_distance(p[1:-1], p[:-2], p[2:])
            assert depth.min() >= min_depth, (i, depth.min(), min_depth)
    if min_depth == 0.0:
        assert sp.max_error <= eps
    return sp.max_error


def walks(seed: int, k: int = 200, n: int = 3) -> np.ndarray:
    """Random walks with pauses (exact duplicates), a straight run and a reversal."""
    rng = np.random.default_rng(seed)
    steps = rng.normal(size=(k, n, 2)) * rng.choice([0.003, 0.05, 0.5])
    steps[rng.random((k, n)) < 0.2] = 0.0
    steps[10:60] = steps[10]  # a straight run
    steps[60:80] = -steps[10]  # back along it
    return np.cumsum(steps, axis=0)


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("eps", [0.0, 1e-3, 2e-2, 0.3])
def test_every_raw_vertex_is_within_the_error_of_its_chord(seed: int, eps: float) -> None:
    assert_certified(walks(seed), eps)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("depth", [1e-3, 2e-2, 0.2])
def test_shallow_vertex_removal_keeps_the_error_measured(seed: int, depth: float) -> None:
    assert_certified(walks(seed), 1e-2, min_depth=depth)


def test_a_dense_zigzag_without_shallow_vertices() -> None:
    # A square wave sampled every 1.5 mm (the GEOS trap of test_coverage).
    x = np.arange(0.0, 3.0, 0.0015)
    wave = np.column_stack([x, 0.85 * (np.floor(x / 0.05) % 2)])
    assert_certified(wave[:, None, :], 1e-2 * 1.7, min_depth=1.05e-2 * 1.7)
    # With millimetre noise every vertex is shallow: the removal must still
    # leave none below the depth, and count what it removed.
    noisy = wave + np.random.default_rng(3).normal(0.0, 1e-3, wave.shape)
    err = assert_certified(noisy[:, None, :], 1e-2 * 1.7, min_depth=1.05e-2 * 1.7)
    assert err > 1e-3


@pytest.mark.parametrize("a", [1e-4, 3e-3, 0.2])
def test_the_error_of_a_dropped_trough_is_its_depth(a: float) -> None:
    # (0, 1) -> (4, 1 - a) -> (6, 1 - a) -> (10, 1): a tolerance above 2a
    # (half goes to Douglas-Peucker) replaces the trough by its chord.
    path = np.array([[0.0, 1.0], [4.0, 1.0 - a], [6.0, 1.0 - a], [10.0, 1.0]])
    sp = simplify_paths(path, 2.5 * a)
    assert sp.keep[0].tolist() == [0, 3]
    assert sp.max_error == pytest.approx(a, rel=1e-9)
    # Just below 2a the trough's first corner stays.
    sp = simplify_paths(path, 1.9 * a)
    assert sp.keep[0].tolist()[:2] == [0, 1]
    assert_certified(path[:, None, :], 1.9 * a)


@pytest.mark.parametrize("far", [10.0, 0.5])
def test_a_reversal_is_measured_to_the_segment_not_the_line(far: float) -> None:
    # (0, 0) -> (far, 0) -> (0.2, 0): every vertex is on one line; the chord
    # (0, 0)-(0.2, 0) misses the excursion by far - 0.2.
    path = np.array([[0.0, 0.0], [far, 0.0], [0.2, 0.0]])
    assert_certified(path[:, None, :], 0.1)
    assert simplify_paths(path, 0.1).keep[0].tolist() == [0, 1, 2]


AXES = [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)]


@pytest.mark.parametrize("u", AXES)
@pytest.mark.parametrize(("far", "back"), [(10.0, 0.2), (1.0, -0.2), (3.0, 0.0)])
@pytest.mark.parametrize("shift", [0.0, -0.495, 0.37])
def test_a_reversal_is_measured_to_the_segment_wherever_it_lies(
    u: tuple[float, float], far: float, back: float, shift: float
) -> None:
    # Collinear out and back, start -> far u -> back u: no turn, so the first
    # Douglas-Peucker level sees one chord and the excursion projects beyond
    # one of its ends (or onto a zero-length chord). The path is shifted along
    # its line by shift * far, so that vertices taken relative to the origin
    # instead of the chord's start (or to the wrong end) land inside the chord.
    d = np.array(u)
    path = shift * far * d + np.outer([0.0, far, back], d)
    assert_certified(path[:, None, :], 0.1)
    assert simplify_paths(path, 0.1).keep[0].tolist() == [0, 1, 2]


@pytest.mark.parametrize("u", AXES)
def test_the_error_of_a_reversal_near_the_origin_is_exact(u: tuple[float, float]) -> None:
    # -0.01 u -> 1.02 u -> 0.99 u: one chord at the first level, the excursion
    # 0.03 beyond its end. Measuring vertices from the origin instead of the
    # chord's start shifts every distance by 0.02 and reports 0.02.
    d = np.array(u)
    path = np.outer([-0.01, 1.02, 0.99], d)
    sp = simplify_paths(path, 0.1)
    assert sp.keep[0].tolist() == [0, 2]
    assert sp.max_error == pytest.approx(0.03, rel=1e-9)
    # Beside a robot on a round trip (a zero-length chord at the first level),
    # the excursion must still be measured to the chord's end.
    trip = np.array([[5.0, 5.0], [8.0, 9.0], [5.0, 5.0]])
    sp = simplify_paths(np.stack([trip, path], axis=1), 0.1)
    assert [k.tolist() for k in sp.keep] == [[0, 1, 2], [0, 2]]
    assert sp.max_error == pytest.approx(0.03, rel=1e-9)


def runs(seed: int) -> np.ndarray:
    """Straight runs, collinear reversals, returns to a run's start, pauses and wiggles,
    rotated and shifted to a random place in the plane."""
    rng = np.random.default_rng(seed)
    pts = [np.zeros(2)]
    for _ in range(12):
        kind = rng.integers(5)
        d = rng.normal(size=2)
        d /= np.hypot(*d)
        length = rng.choice([0.01, 0.3, 3.0])
        m = int(rng.integers(3, 30))
        p = pts[-1]
        if kind == 0:  # a straight run
            seg = p + np.outer(np.linspace(0.0, length, m)[1:], d)
        elif kind == 1:  # out and back along one line
            back = np.linspace(length, rng.uniform(-length, length), m)[1:]
            seg = p + np.outer(np.concatenate([np.linspace(0.0, length, m)[1:], back]), d)
        elif kind == 2:  # a straight run, a side step, back to its start exactly
            out = p + np.outer(np.linspace(0.0, length, m)[1:], d)
            side = out[-1] + rng.normal(size=2) * rng.choice([1e-4, 1e-2, 0.5])
            seg = np.vstack([out, side, p[None]])
        elif kind == 3:  # a pause
            seg = np.repeat(p[None], m, axis=0)
        else:  # a random wiggle
            seg = p + np.cumsum(rng.normal(size=(m, 2)) * rng.choice([1e-3, 0.05, 0.5]), axis=0)
        pts.extend(seg)
    th = rng.uniform(0.0, 2.0 * np.pi)
    rot = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    return np.array(pts) @ rot.T + rng.uniform(-100.0, 100.0, size=2)


@pytest.mark.parametrize("seed", range(12))
def test_straight_runs_and_reversals_anywhere_in_the_plane(seed: int) -> None:
    # Straight runs seed the first level's intervals; reversals and returns
    # put vertices beyond a chord's end or on a zero-length chord.
    path = runs(seed)
    for eps in (1e-4, 1e-2, 0.1, 1.0):
        assert_certified(path[:, None, :], eps)
    other = runs(seed + 100)
    k = min(len(path), len(other))
    assert_certified(np.stack([path[:k], other[:k]], axis=1), 0.05)


def test_a_round_trip_is_not_a_zero_length_chord() -> None:
    path = np.array([[0.0, 0.0], [3.0, 4.0], [0.0, 0.0]])
    assert simplify_paths(path, 1.0).keep[0].tolist() == [0, 1, 2]
    # A long round trip in a straight run, then back: all vertices collinear.
    out = np.linspace([0.0, 0.0], [5.0, 0.0], 40)
    path = np.concatenate([out, out[::-1][1:]])
    sp = simplify_paths(path, 0.01)
    assert chord_distances(path, sp.keep[0]).max() <= sp.max_error + 1e-12
    assert len(sp.keep[0]) >= 3


def test_a_spiral_deeper_than_the_halving_level_is_certified() -> None:
    # Turn angle shrinking geometrically: Douglas-Peucker splits one vertex
    # per level, so it runs past HALVING_LEVEL (halving by index).
    t = np.cumsum(0.7 ** np.arange(60))
    r = 1.0 + 0.01 * np.arange(60)
    path = np.column_stack([r * np.cos(t), r * np.sin(t)])
    path = np.concatenate([path, path[::-1] * 1.3])
    for eps in (1e-9, 1e-4, 1e-2):
        assert_certified(path[:, None, :], eps)


def test_robots_are_never_joined_by_a_chord() -> None:
    # Two robots whose concatenated paths would be one straight line.
    a = np.linspace([0.0, 0.0], [1.0, 0.0], 20)
    b = np.linspace([5.0, 3.0], [9.0, 3.0], 20)
    pos = np.stack([a, b], axis=1)
    sp = simplify_paths(pos, 0.5)
    assert [k.tolist() for k in sp.keep] == [[0, 19], [0, 19]]
    xs = np.concatenate([a[:, 0], b[:, 0]])
    ys = np.concatenate([a[:, 1], b[:, 1]])
    kept, err = simplify_flat(xs, ys, np.array([0, 20, 40]), 0.5)
    assert kept.tolist() == [0, 19, 20, 39]
    assert err == pytest.approx(0.0, abs=1e-12)


def test_flat_paths_with_uneven_bounds_keep_every_end() -> None:
    rng = np.random.default_rng(7)
    bounds = np.array([0, 1, 2, 30, 31, 90, 200])
    xs = np.cumsum(rng.normal(size=200))
    ys = np.cumsum(rng.normal(size=200))
    for eps in (0.0, 0.5, 5.0):
        kept, err = simplify_flat(xs, ys, bounds, eps)
        assert set(bounds[:-1]) | set(bounds[1:] - 1) <= set(kept.tolist())
        for lo, hi in itertools.pairwise(bounds):
            k = kept[(kept >= lo) & (kept < hi)] - lo
            path = np.column_stack([xs[lo:hi], ys[lo:hi]])
            assert chord_distances(path, k).max() <= err + 1e-12
        assert err <= eps


def test_a_path_deeper_than_the_halving_level_is_certified() -> None:
    # A logarithmic spiral (radius x 0.7 and a 0.5 rad turn per vertex):
    # Douglas-Peucker peels off about one vertex per level, far past
    # HALVING_LEVEL, where intervals are also halved by index.
    k = np.arange(70)
    path = np.column_stack([0.7**k * np.cos(0.5 * k), 0.7**k * np.sin(0.5 * k)])
    for eps in (1e-12, 1e-8):
        assert_certified(path[:, None, :], eps)
    sp = simplify_paths(path, 1e-12)
    assert len(sp.keep[0]) > 2 * HALVING_LEVEL
