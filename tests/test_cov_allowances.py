"""COV allowances: instances where the radius allowance alone separates the verdicts.

The certification (``covproof.coverage.certify``) buffers simplified paths at
``r (1 - slack) - e - delta``: ``e`` the measured simplification error,
``delta = 1e-5 r`` the rounding cushion. A point within that radius of a
simplified path is within ``r (1 - slack)`` of the raw path, so ``holds``
with margin ``slack * r`` is proved, and nothing more.

The instances here make ``e`` exactly known: one robot drives a trough
(0, w) -> (4, w - a) -> (6, w - a) -> (10, w) across the field
``[0, 10] x [0, 2 w]``. A simplification tolerance above ``2 a`` replaces the
trough by its chord (error exactly ``a``); the top edge above the trough's
floor is the farthest free point, at exactly ``w + a``. Choosing ``w``
within micrometres of the buffer radius makes any smaller allowance than
``e + delta`` cover the field (a wrong ``holds``, or a margin larger than the
truth), while the true allowance leaves a sliver (issue 17: with
``- simplified.max_error`` dropped from the global pass, the suite used to
pass).
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from shapely.geometry import box
from tracekit import brute_distance, make_trace

from covproof.coverage import DEFAULT_STEPS, Step, certify_coverage, simplify_paths
from covproof.coverage.certify import GEOS_ALLOWANCE
from covproof.params import Params
from covproof.properties import check_cov

R = 1.7
DELTA = GEOS_ALLOWANCE * R
#: Global-pass slack and tolerance of the default schedule.
SLACK, EPS = DEFAULT_STEPS[0].slack, DEFAULT_STEPS[0].eps


def trough(w: float, a: float) -> tuple[np.ndarray, object]:
    """One robot's trough path ``(K, 1, 2)`` and the field ``[0, 10] x [0, 2 w]``."""
    path = np.array([[0.0, w], [4.0, w - a], [6.0, w - a], [10.0, w]])[:, None, :]
    return path, box(0.0, 0.0, 10.0, 2.0 * w)


def true_farthest(path: np.ndarray, w: float) -> float:
    """Largest exact distance from free space to the path (farthest on the top edge)."""
    xs = np.linspace(0.0, 10.0, 2001)
    gx, gy = np.meshgrid(np.linspace(0.0, 10.0, 81), np.linspace(0.0, 2.0 * w, 41))
    pts = np.vstack(
        [
            np.column_stack([xs, np.full_like(xs, 2.0 * w)]),
            np.column_stack([gx.ravel(), gy.ravel()]),
        ]
    )
    return float(brute_distance(pts, path).max())


def assert_margin_is_proved(res, path: np.ndarray, w: float) -> None:
    """``holds`` and discs of radius ``r - margin`` really cover free space."""
    assert res.verdict == "holds"
    true_margin = R - true_farthest(path, w)
    assert 0.0 < res.margin <= true_margin, (res.margin, true_margin)


@pytest.mark.parametrize("a", [0.2 * EPS * R, 0.45 * EPS * R])
def test_margin_when_the_global_pass_barely_covers(a: float) -> None:
    # Covered at the global pass with a cushion of 0.001 delta: the proof gives
    # margin slack * r, and the truth is only 1.001 delta more. Counting the
    # buffer radius (or dropping e or delta from the proved radius) claims more.
    w = R * (1.0 - SLACK) - a - 1.001 * DELTA
    path, field = trough(w, a)
    res = certify_coverage(path, field, R)
    assert len(res.passes) == 1  # the global pass alone decided
    assert (res.radius, res.covered_fraction, res.uncovered, res.unresolved) == (R, 1.0, (), ())
    assert_margin_is_proved(res, path, w)
    assert res.margin == pytest.approx(SLACK * R, rel=1e-12)


@pytest.mark.parametrize("geos_allowance", [GEOS_ALLOWANCE, 0.0])
@pytest.mark.parametrize("a", [0.2 * EPS * R, 0.45 * EPS * R])
def test_margin_when_the_global_pass_misses_by_a_micrometre(
    a: float, geos_allowance: float
) -> None:
    # The truth: margin slack * r - 1.7 um. A global pass whose allowance is
    # short of e + delta by more than 1.7 um covers the field and claims
    # slack * r (with geos_allowance = 0, a shortfall of more than 1.7 um of
    # e alone). The true allowance leaves slivers for the next, smaller slack.
    tiny = 1e-6 * R
    w = R * (1.0 - SLACK) - a + tiny
    path, field = trough(w, a)
    res = certify_coverage(path, field, R, geos_allowance=geos_allowance)
    assert res.passes[0]["leftover_area"] > 0.0
    assert_margin_is_proved(res, path, w)
    assert res.margin == pytest.approx(DEFAULT_STEPS[1].slack * R, rel=1e-12)


#: Trough depths, each dropped by one pass of the default schedule and kept
#: by the next (tolerance eps r replaces troughs shallower than eps r / 2): the
#: global pass, the tight pass at 1e-3 r and the one at 1e-4 r.
DEPTHS = [0.45 * EPS * R, 0.4 * DEFAULT_STEPS[2].eps * R, 0.45 * DEFAULT_STEPS[3].eps * R]


@pytest.mark.parametrize("a", DEPTHS)
def test_a_hole_narrower_than_the_simplification_error_is_not_covered(a: float) -> None:
    # The floor of the trough is r + 1.7 um from the top edge: not covered.
    # Each pass whose tolerance drops the trough sees the chord at w = r - a +
    # tiny from the edge; with an allowance short of e + delta by more than
    # tiny its buffer reaches the edge and certifies the field. 1.7 um is
    # inside the documented undecided band (about 3e-5 r), so the verdict
    # may be undecided, never holds.
    tiny = 1e-6 * R
    w = R - a + tiny
    path, field = trough(w, a)
    assert true_farthest(path, w) == pytest.approx(R + tiny, abs=1e-12)
    res = certify_coverage(path, field, R)
    assert res.verdict in ("violated", "undecided")
    assert res.margin is None
    assert all(p["leftover_area"] > 0.0 for p in res.passes)


@pytest.mark.parametrize("a", DEPTHS[:2])
def test_a_hole_beyond_the_undecided_band_is_violated_with_a_witness(a: float) -> None:
    tiny = 1e-4 * R  # 0.17 mm, above the undecided band, below a - delta
    w = R - a + tiny
    path, field = trough(w, a)
    res = certify_coverage(path, field, R)
    assert res.verdict == "violated"
    worst = res.worst
    assert R < worst.distance <= R + tiny + 1e-12
    assert brute_distance(np.array([worst.witness]), path)[0] == pytest.approx(
        worst.distance, abs=1e-12
    )


@pytest.mark.parametrize("a", [0.2 * 0.05 * R, 0.45 * 0.05 * R])
def test_a_tight_global_pass_keeps_the_allowance(a: float) -> None:
    # A schedule whose first (global) pass is tight (slack 0) with a coarse
    # tolerance: only e keeps its buffer off the uncovered floor.
    steps = (Step(0.0, 0.05, 8), Step(0.0, 1e-6, 32))
    tiny = 1e-4 * R
    w = R - a + tiny
    path, field = trough(w, a)
    res = certify_coverage(path, field, R, steps=steps)
    assert res.passes[0]["leftover_area"] > 0.0
    assert res.verdict == "violated"


@pytest.mark.parametrize("a", [0.0, 0.2 * EPS * R])
def test_check_cov_reports_the_proved_margin(a: float) -> None:
    w = R * (1.0 - SLACK) - a - 1.001 * DELTA
    path, _ = trough(w, a)
    both = np.concatenate([path, path], axis=1)  # two robots on one path
    trace = make_trace(
        both,
        np.linspace(0.0, 30.0, len(path)),
        params=Params(N=2, s_t=R),
        field=(0.0, 0.0, 10.0, 2.0 * w),
    )
    v = check_cov(trace, time_points=0)
    assert v.verdict == "holds"
    assert 0.0 < v.margin <= R - true_farthest(path, w)
    assert v.margin == pytest.approx(SLACK * R, rel=1e-12)


@pytest.mark.parametrize("a", [0.2 * EPS * R, 0.45 * EPS * R])
def test_the_local_pass_buffers_the_sub_path_near_the_leftover(a: float) -> None:
    # The trough after a long lead-in from (0, -30), on the field [2, 10] x [0, 2w]:
    # the lead-in is nowhere near the sliver the global pass leaves, so the
    # local pass re-buffers the trough alone (a sub-path not starting at the
    # first sample) and certifies the next slack.
    tiny = 1e-6 * R
    w = R * (1.0 - SLACK) - a + tiny
    path = np.array([[0.0, -30.0], [0.0, w], [4.0, w - a], [6.0, w - a], [10.0, w]])[:, None, :]
    res = certify_coverage(path, box(2.0, 0.0, 10.0, 2.0 * w), R)
    assert res.passes[0]["leftover_area"] > 0.0
    assert res.verdict == "holds"
    assert (res.radius, res.covered_fraction, res.uncovered, res.unresolved) == (R, 1.0, (), ())
    assert res.free_area == pytest.approx(8.0 * 2.0 * w, rel=1e-12)
    assert res.margin == pytest.approx(DEFAULT_STEPS[1].slack * R, rel=1e-12)


def test_a_field_of_one_square_metre_is_not_covered_from_afar() -> None:
    # The empty-field shortcut is for empty (or zero-area) free space only.
    path = np.array([[[20.0, 20.0]], [[21.0, 20.0]]])
    res = certify_coverage(path, box(0.0, 0.0, 1.0, 1.0), R)
    assert res.verdict == "violated"
    assert res.covered_fraction == 0.0
    empty = certify_coverage(path, box(0.0, 0.0, 1.0, 1.0).difference(box(-1, -1, 2, 2)), R)
    assert (empty.verdict, empty.radius, empty.margin) == ("holds", R, R)
    assert (empty.covered_fraction, empty.free_area, empty.passes) == (1.0, 0.0, ())
    assert empty.uncovered == () and empty.unresolved == ()


@pytest.mark.parametrize("a", [0.2 * EPS * R, 0.45 * EPS * R])
def test_pass_records_show_each_allowance(a: float) -> None:
    # The report's buffer radii are r (1 - slack) - e - delta, pass by pass.
    tiny = 1e-6 * R
    w = R * (1.0 - SLACK) - a + tiny
    path, field = trough(w, a)
    res = certify_coverage(path, field, R)
    first = res.passes[0]
    assert first["buffer_radius"] == pytest.approx(R * (1.0 - SLACK) - a - DELTA, abs=1e-12)
    # Later passes: at most their slack's radius less delta (their error is measured).
    for p, step in zip(res.passes[1:], DEFAULT_STEPS[1:], strict=False):
        assert p["buffer_radius"] <= R * (1.0 - step.slack) - DELTA + 1e-15


def square_wave() -> np.ndarray:
    """One robot ``(K, 1, 2)`` on a square wave of amplitude r/2, sampled every 1.5 mm."""
    t = np.arange(1018) * 0.0015
    return np.column_stack([t, 0.5 * R * np.sign(np.sin(0.3 * t / 0.0015))])[:, None, :]


def test_the_global_pass_guards_against_geos_deleting_shallow_vertices() -> None:
    # GEOS deletes buffer-input vertices shallower than 1 % of the buffer
    # distance (only sampled ones checked). Douglas-Peucker at eps r alone
    # keeps such vertices on this wave, and GEOS's buffer of its line at
    # 0.95 r - e - delta covers this box, whose points are 1.1 mm farther than
    # 0.95 r from the raw wave: trusting it claims margin 0.05 r, more than the
    # truth. The global pass removes every vertex shallower than
    # SAFE_DEPTH * r (1 - slack) itself (certify_coverage mutants 34, 43:
    # min_depth dropped, or divided by r instead of multiplied).
    wave = square_wave()
    q = np.array([-1.599930209231017, -0.4813819856564439])
    h = 3.7e-5
    free = box(*(q - h), *(q + h))
    plain = simplify_paths(wave, EPS * R)
    trusting = shapely.buffer(
        shapely.LineString(wave[plain.keep[0], 0]),
        R * (1.0 - SLACK) - plain.max_error - DELTA,
        quad_segs=DEFAULT_STEPS[0].quad_segs,
    )
    assert trusting.contains(free)
    gx, gy = np.meshgrid(np.linspace(-h, h, 21), np.linspace(-h, h, 21))
    sample = q + np.column_stack([gx.ravel(), gy.ravel()])
    farthest = float(brute_distance(sample, wave).max())
    assert farthest > R * (1.0 - SLACK) + 1e-3
    res = certify_coverage(wave, free, R)
    assert res.verdict == "holds"
    assert res.margin <= R - farthest
