"""FRM: the preferred formation is restored after each obstacle."""

from __future__ import annotations

import json

import numpy as np
import pytest
from tracekit import event, make_trace, marching_formation

from covproof.params import Params
from covproof.properties import check_frm

P = Params()  # N = 10, d = s_r = 3.3: tolerance 0.33 m, distance 6.6 m


def formation_trace(
    displace: np.ndarray | None = None, rejoin_at: float = 20.0, samples: int = 201
):
    times, pos, layout, strip = marching_formation(P, 60.0, samples=samples)
    if displace is not None:
        pos = pos.copy()
        pos[:, 5, 0] += displace(times)
    everyone = tuple(range(10))
    events = [
        event(0, "start", everyone, strip=0),
        event(10.0, "split", (4, 5), group=[0, 9]),
        event(rejoin_at, "rejoin", (4, 5), group=[0, 9]),
        event(times[-1], "strip_end", everyone, strip=0),
        event(times[-1], "finish", everyone),
    ]
    return make_trace(pos, times, params=P, layout=layout, events=events, strips=(strip,)), times


def test_formation_in_place_at_the_rejoin_holds_with_full_margin() -> None:
    trace, _ = formation_trace()
    v = check_frm(trace)
    assert v.verdict == "holds"
    assert v.margin == pytest.approx(2 * P.s_r, abs=1e-9)


def test_restored_after_some_travel_margin_is_the_distance_left() -> None:
    # Robot 5 is 1.5 m off at the rejoin (t = 20) and closes the gap at 0.25 m/s
    # (the group advances 0.5 m/s): the deviation 0.9 * offset falls to 0.33 m
    # when the offset is 0.3667 m, at t = 24.533 s, after 2.2667 m of travel.
    def offset(t: np.ndarray) -> np.ndarray:
        return np.clip(1.5 - 0.25 * (t - 20.0), 0.0, 1.5)

    trace, _ = formation_trace(offset, samples=1201)
    v = check_frm(trace)
    assert v.verdict == "holds"
    t_ok = 20.0 + (1.5 - 0.33 / 0.9) / 0.25
    assert v.margin == pytest.approx(6.6 - 0.5 * (t_ok - 20.0), abs=1e-6)


def test_not_restored_within_the_distance_is_violated() -> None:
    trace, _ = formation_trace(lambda t: np.where(t >= 15.0, 1.0, 0.0))
    v = check_frm(trace)
    assert v.verdict == "violated"
    assert v.witness["t_rejoin"] == pytest.approx(20.0)
    # Deviation of one robot displaced by 1 m among 10: 0.9 m.
    assert v.witness["deviation"] == pytest.approx(0.9, abs=1e-9)
    assert v.witness["bound"] == pytest.approx(0.33)


def test_restoration_is_found_between_samples() -> None:
    # Samples at t = 0, 20, 21, 26, 40, ...: robot 5 is 1 m off at 20 and 21
    # and -1 m off at 26, so every sample shows deviation 0.9 m > 0.33 m, but
    # in between it passes through the formation: back within 0.33 m (offset
    # 0.3667 m) at t = 21 + (1 - 0.3667) / 0.4 = 22.583 s.
    times, pos, layout, strip = marching_formation(P, 60.0, samples=201)
    pick = [0.0, 20.0, 21.0, 26.0, 40.0, 60.0, float(times[-1])]
    sel = np.array([int(np.argmin(abs(times - t))) for t in pick])
    t_s = np.array(pick)
    base = pos[sel] - np.array([0.0, 1.0]) * (times[sel] - t_s)[:, None, None] * P.v
    base[:, 5, 0] += np.interp(t_s, [0, 20.0, 21.0, 26.0, 1e9], [0.0, 1.0, 1.0, -1.0, -1.0])
    everyone = tuple(range(10))
    events = [
        event(0, "start", everyone, strip=0),
        event(10, "split", (4, 5), group=[0, 9]),
        event(20, "rejoin", (4, 5), group=[0, 9]),
        event(t_s[-1], "finish", everyone),
    ]
    trace = make_trace(base, t_s, params=P, layout=layout, events=events, strips=(strip,))
    v = check_frm(trace)
    assert v.verdict == "holds"
    t_ok = 21.0 + (1.0 - 0.33 / 0.9) / 0.4
    assert v.details["rejoins"][0]["t_restored"] == pytest.approx(t_ok, abs=1e-6)
    assert v.margin == pytest.approx(6.6 - P.v * (t_ok - 20.0), abs=1e-6)


def test_no_obstacle_means_nothing_to_restore() -> None:
    times, pos, layout, strip = marching_formation(P, 60.0)
    v = check_frm(make_trace(pos, times, params=P, layout=layout, strips=(strip,)))
    assert v.verdict == "holds"
    assert v.margin is None


def test_rejoin_too_close_to_the_strip_end_is_not_judged() -> None:
    # Rejoin 1 s (0.5 m) before the strip ends, still 1 m off: not enough
    # travel left to restore, so FRM does not call it a violation; and with
    # no other rejoin judged it has judged nothing, so it does not hold.
    times, pos, layout, strip = marching_formation(P, 60.0, samples=201)
    pos = pos.copy()
    pos[times >= 100.0, 5, 0] += 1.0
    t_end = float(times[-1])
    everyone = tuple(range(10))
    events = [
        event(0, "start", everyone, strip=0),
        event(100.0, "split", (4, 5), group=[0, 9]),
        event(t_end - 1.0, "rejoin", (4, 5), group=[0, 9]),
        event(t_end, "strip_end", everyone, strip=0),
        event(t_end, "finish", everyone),
    ]
    v = check_frm(make_trace(pos, times, params=P, layout=layout, events=events, strips=(strip,)))
    assert v.verdict == "undecided"
    assert "too close to a strip end" in v.message
    assert v.details["rejoins"][0]["judged"] is False


def test_heading_minus_one_strip_uses_the_mirrored_formation() -> None:
    from covproof.model.formation import formation_offsets_world
    from covproof.trace import Strip

    strip = Strip(0, 0.0, P.width, -1)
    offsets = formation_offsets_world(P, strip)
    times = np.linspace(0.0, 80.0, 81)
    ref = np.column_stack([np.full_like(times, P.width), 50.0 - 0.5 * times])
    pos = ref[:, None, :] + offsets[None]
    everyone = tuple(range(10))
    events = [
        event(0, "start", everyone, strip=0),
        event(10, "split", (4, 5), group=[0, 9]),
        event(20, "rejoin", (4, 5), group=[0, 9]),
        event(80, "strip_end", everyone, strip=0),
        event(80, "finish", everyone),
    ]
    trace = make_trace(
        pos, times, params=P, field=(0, -1, P.width, 60), events=events, strips=(strip,)
    )
    v = check_frm(trace)
    assert v.verdict == "holds"
    assert v.margin == pytest.approx(2 * P.s_r, abs=1e-9)
    # Shifting one robot by 1 m for the rest of the strip is a violation.
    moved = pos.copy()
    moved[times >= 15, 3, 0] += 1.0
    bad = make_trace(
        moved, times, params=P, field=(-2, -1, P.width + 2, 60), events=events, strips=(strip,)
    )
    assert check_frm(bad).verdict == "violated"


def test_rejoins_judged_together_are_judged_as_alone() -> None:
    """check_frm batches the searches of every rejoin; each result must be its own.

    Three rejoins of different groups (all ten robots, robots 0-4 and 5-9, so
    two group sizes) on a formation displaced differently after each, one of
    them never restored: judged together, each gives exactly the floats of
    its judgement alone.
    """
    from covproof.properties import restore

    times, pos, layout, strip = marching_formation(P, 80.0, samples=321)
    pos = pos.copy()
    pos[:, 5, 0] += np.where(times > 15.0, 0.8 * np.exp(-np.maximum(times - 20.0, 0.0) / 3.0), 0.0)
    pos[:, 2, 1] += np.where(times > 55.0, 0.6 * np.exp(-np.maximum(times - 60.0, 0.0) / 5.0), 0.0)
    pos[:, 8, 0] += np.where(times > 95.0, 0.5, 0.0)
    everyone = tuple(range(10))
    events = [
        event(0, "start", everyone, strip=0),
        event(10.0, "split", (4, 5), group=[0, 9]),
        event(20.0, "rejoin", (4, 5), group=[0, 9]),
        event(50.0, "split", (1, 2), group=[0, 4]),
        event(60.0, "rejoin", (1, 2), group=[0, 4]),
        event(90.0, "split", (7, 8), group=[5, 9]),
        event(100.0, "rejoin", (7, 8), group=[5, 9]),
        event(times[-1], "strip_end", everyone, strip=0),
        event(times[-1], "finish", everyone),
    ]
    trace = make_trace(pos, times, params=P, layout=layout, events=events, strips=(strip,))
    together = check_frm(trace).details["rejoins"]
    assert [r["restored"] for r in together] == [True, True, False]
    phase = restore.sweep_phases(trace)[0]
    tol, dist = restore.TOLERANCE_D * P.d, restore.DISTANCE_SR * P.s_r
    for row, (t, lo, hi) in zip(together, [(20.0, 0, 9), (60.0, 0, 4), (100.0, 5, 9)], strict=True):
        judge = restore.restoration(trace, t, np.arange(lo, hi + 1), phase, tol, dist)
        (alone,) = restore._search_together([judge], tol)
        assert {**alone, "robots": [lo, hi]} == row


def dense_deviation(trace, t: np.ndarray, offsets: np.ndarray, robots: np.ndarray) -> np.ndarray:
    """Deviation at times ``t``, from np.interp of each coordinate (independent of the checker)."""
    pos = trace.positions
    xy = np.stack(
        [
            np.stack([np.interp(t, trace.times, pos[:, r, c]) for c in (0, 1)], axis=-1)
            for r in robots
        ],
        axis=1,
    )  # (T, R, 2)
    q = xy - offsets[robots]
    return np.hypot(*(q - q.mean(axis=1, keepdims=True)).transpose(2, 0, 1)).max(axis=1)


def test_restoration_agrees_with_dense_sampling() -> None:
    outcomes = {assert_restoration_agrees_with_dense_sampling(seed) for seed in range(20)}
    # The generator must reach every outcome: restored, violated, not judged.
    assert outcomes == {(True, True), (False, True), (False, False)}, outcomes


def assert_restoration_agrees_with_dense_sampling(seed: int) -> tuple[bool, bool]:
    # Six robots marching in their preferred formation, displaced at random
    # and converging back (or not) at random speeds, with pauses and a
    # backward step; the rejoin falls between samples, for a subgroup or all.
    from covproof.model import formation_offsets_world
    from covproof.trace import Strip

    rng = np.random.default_rng(6000 + seed)
    p = Params(N=6)
    heading = int(rng.choice([-1, 1]))
    strip = Strip(0, 0.0, 2 * p.d, heading)
    offsets = formation_offsets_world(p, strip)
    k = int(rng.integers(8, 40))
    times = np.cumsum(np.concatenate(([0.0], rng.uniform(0.5, 3.0, k - 1))))
    forward = np.cumsum(rng.uniform(-0.3, 1.2, k) * (rng.random(k) > 0.2))
    base = np.column_stack([np.full(k, 4.0), 50.0 + heading * forward])
    shrink = np.clip(1.0 - rng.uniform(0.0, 0.1) * np.arange(k), 0.0, 1.0)[:, None, None]
    noise = rng.normal(0.0, rng.choice([0.3, 1.0]), (1, p.N, 2)) * shrink
    pos = base[:, None, :] + offsets[None] + noise
    t_rejoin = float(rng.uniform(times[0], times[k // 2]))
    group = [1, 4] if seed % 2 else [0, 5]
    everyone = tuple(range(p.N))
    events = [
        event(0.0, "start", everyone, strip=0),
        event(t_rejoin, "rejoin", (2, 3), group=group),
        event(times[-1], "strip_end", everyone, strip=0),
        event(times[-1], "finish", everyone),
    ]
    trace = make_trace(
        pos, times, params=p, field=(-10, 0, 20, 120), events=events, strips=(strip,)
    )
    tol = 0.1 * p.d
    robots = np.arange(group[0], group[1] + 1)
    t = np.linspace(t_rejoin, times[-1], 6001)
    y0 = np.mean([np.interp(t_rejoin, times, pos[:, i, 1]) for i in robots])
    travel = heading * (np.mean([np.interp(t, times, pos[:, i, 1]) for i in robots], axis=0) - y0)
    # Mostly a distance within 1 mm of the travel at the first restoration
    # (the dense one): the allowance alone separates holds from violated.
    ok = np.flatnonzero(dense_deviation(trace, t, offsets, robots) <= tol)
    dist = float(rng.uniform(1.0, 8.0))
    if len(ok) and travel[ok[0]] > 0.05 and seed % 4:
        dist = float(travel[ok[0]] + (1e-3 if seed % 2 else -1e-3))
    v = check_frm(trace, tolerance=tol, distance=dist)
    (r,) = v.details["rejoins"]
    reach = np.flatnonzero(travel >= dist)
    # Up to (not past) where the travel reaches the distance.
    window = t[: reach[0]] if len(reach) else t
    end = t[reach[0]] if len(reach) else t[-1]
    dev = dense_deviation(trace, window, offsets, robots)
    if r["restored"]:
        # Restored at a real instant, within the distance, and no earlier.
        assert r["deviation"] <= tol + 1e-9
        at = dense_deviation(trace, np.array([r["t_restored"]]), offsets, robots)[0]
        assert at <= tol + 1e-9
        assert r["t_restored"] <= end + 1e-9
        assert r["travel"] <= dist + 1e-9
        assert not (dev[window < r["t_restored"] - 1e-6] < tol - 1e-9).any()
        assert v.verdict == "holds"
        assert v.margin == pytest.approx(dist - r["travel"], abs=1e-12)
    else:
        assert dev.min() > tol - 1e-9, (seed, dev.min(), tol)
        # Judged exactly when the group travelled the whole distance in the sweep.
        assert r["judged"] == bool(len(reach)), (r, travel.max(), dist)
        # Not judged, the only rejoin: nothing proven, so undecided.
        assert v.verdict == ("violated" if len(reach) else "undecided")
    return r["restored"], r["judged"]


def split_again_trace(at: float, group: list[int], obstacle: int | None = 1):
    """Robot 5 1 m off from t = 15 s on; the rejoin (obstacle 0) at 20 s; a split at ``at``."""
    trace, times = formation_trace(lambda t: np.where(t >= 15.0, 1.0, 0.0))
    everyone = tuple(range(10))
    pair = (group[0] + group[1]) // 2 + np.array([0, 1])
    again = {} if obstacle is None else {"obstacle": obstacle}
    events = [
        event(0, "start", everyone, strip=0),
        event(10.0, "split", (4, 5), group=[0, 9], obstacle=0),
        event(20.0, "rejoin", (4, 5), group=[0, 9], obstacle=0),
        event(at, "split", pair, group=group, **again),
        event(times[-1], "strip_end", everyone, strip=0),
        event(times[-1], "finish", everyone),
    ]
    return make_trace(
        trace.positions, times, params=P, layout=trace.layout, events=events, strips=trace.strips
    )


def test_a_group_that_splits_again_before_restoring_is_not_judged() -> None:
    # The next obstacle comes 1 s (0.5 m of travel) after the rejoin: from
    # then on the algorithm deforms the formation for it (found by `covproof
    # check --seed 2`, tests/data/f2/open-frm-n10). Not judged, as a strip end.
    # With no other rejoin judged, FRM has judged nothing: undecided, not holds.
    v = check_frm(split_again_trace(21.0, [0, 9]))
    assert v.verdict == "undecided"
    assert "the group split again" in v.message
    assert v.details["rejoins"][0]["t_next_split"] == pytest.approx(21.0)
    assert v.details["rejoins"][0]["judged"] is False


@pytest.mark.parametrize("obstacle", [0, None])
def test_a_split_at_the_same_or_an_unnamed_obstacle_excuses_nothing(obstacle) -> None:
    # Splitting again at the obstacle just passed is no next obstacle: a model
    # that re-splits for ever would otherwise never have its formation judged.
    v = check_frm(split_again_trace(21.0, [0, 9], obstacle=obstacle))
    assert v.verdict == "violated"


def test_a_cut_rejoin_beside_a_restored_one_still_holds() -> None:
    trace, times = formation_trace(lambda t: np.where((t >= 55.0) & (t < 70.0), 1.0, 0.0))
    everyone = tuple(range(10))
    events = [
        event(0, "start", everyone, strip=0),
        event(10.0, "split", (4, 5), group=[0, 9], obstacle=0),
        event(20.0, "rejoin", (4, 5), group=[0, 9], obstacle=0),  # restored at once
        event(50.0, "split", (4, 5), group=[0, 9], obstacle=1),
        event(60.0, "rejoin", (4, 5), group=[0, 9], obstacle=1),  # robot 5 1 m off ...
        event(61.0, "split", (4, 5), group=[0, 9], obstacle=2),  # ... the next obstacle
        event(70.0, "rejoin", (4, 5), group=[0, 9], obstacle=2),
        event(times[-1], "strip_end", everyone, strip=0),
        event(times[-1], "finish", everyone),
    ]
    t = make_trace(
        trace.positions, times, params=P, layout=trace.layout, events=events, strips=trace.strips
    )
    v = check_frm(t)
    assert v.verdict == "holds", v.message
    assert "1 rejoin(s) not judged: the group split again" in v.message


def test_a_split_after_the_restoration_distance_does_not_excuse_it() -> None:
    # 6.6 m of travel at 0.5 m/s ends at t = 33.2 s: a split at 40 s is too late.
    v = check_frm(split_again_trace(40.0, [0, 9]))
    assert v.verdict == "violated"


def test_a_split_of_other_robots_does_not_excuse_a_rejoined_group() -> None:
    trace, times = formation_trace(lambda t: np.where(t >= 15.0, 1.0, 0.0))
    everyone = tuple(range(10))
    events = [
        event(0, "start", everyone, strip=0),
        event(10.0, "split", (1, 2), group=[0, 4]),
        event(20.0, "rejoin", (7, 8), group=[5, 9]),  # robot 5 is 1 m off
        event(21.0, "split", (1, 2), group=[0, 3]),
        event(times[-1], "strip_end", everyone, strip=0),
        event(times[-1], "finish", everyone),
    ]
    t = make_trace(
        trace.positions, times, params=P, layout=trace.layout, events=events, strips=trace.strips
    )
    assert check_frm(t).verdict == "violated"


def nested_trace(moved: int, back_at: float, events_mid: list):
    """Robot ``moved`` 1 m off from t = 15 s until ``back_at``; the given splits and rejoins."""
    trace, times = formation_trace(lambda t: 0.0 * t)
    pos = trace.positions.copy()
    pos[:, moved, 0] += np.where((times >= 15.0) & (times < back_at), 1.0, 0.0)
    everyone = tuple(range(10))
    events = [
        event(0, "start", everyone, strip=0),
        *events_mid,
        event(times[-1], "strip_end", everyone, strip=0),
        event(times[-1], "finish", everyone),
    ]
    return make_trace(pos, times, params=P, layout=trace.layout, events=events, strips=trace.strips)


#: The top-level pair meets at 20 s while the left half's nested split stays open until 30 s.
TOP_FIRST = [
    event(10.0, "split", (4, 5), group=[0, 9], obstacle=0),
    event(12.0, "split", (1, 2), group=[0, 4], obstacle=1),
    event(20.0, "rejoin", (4, 5), group=[0, 9], obstacle=0),
    event(30.0, "rejoin", (1, 2), group=[0, 4], obstacle=1),
]


def test_a_rejoin_with_a_nested_split_still_open_is_judged_from_when_that_rejoins() -> None:
    # Robot 5 back at 40 s: 20 s after the top-level rejoin (10 m of travel,
    # beyond 6.6 m), 10 s (5 m) after the nested one: the formation could not
    # be back while the left half still went round its obstacle (seed 3 of
    # the deep sample, docs/findings.md "Nested splits in the split-window
    # distribution").
    v = check_frm(nested_trace(5, 40.0, TOP_FIRST))
    assert v.verdict == "holds", v.message
    top = v.details["rejoins"][0]
    assert top["t_nested"] == pytest.approx(30.0)
    assert top["t_restored"] == pytest.approx(40.0, abs=0.3)
    assert "nested in them rejoined" in v.message


def test_a_rejoin_with_a_nested_split_open_is_still_judged_after_it() -> None:
    # Back only at 50 s: 10 m after the nested rejoin too.
    v = check_frm(nested_trace(5, 50.0, TOP_FIRST))
    assert v.verdict == "violated"
    assert "measured from t = 30.000 s" in v.message


#: The left half's nested pair meets at 20 s inside the top-level split, open until 45 s.
NESTED_FIRST = [
    event(10.0, "split", (4, 5), group=[0, 9], obstacle=0),
    event(12.0, "split", (1, 2), group=[0, 4], obstacle=1),
    event(20.0, "rejoin", (1, 2), group=[0, 4], obstacle=1),
    event(45.0, "rejoin", (4, 5), group=[0, 9], obstacle=0),
]


def test_a_nested_rejoin_inside_an_open_split_is_judged_with_the_enclosing_one() -> None:
    # Robot 2 back at 40 s, 20 s after its nested rejoin but before the top-level one.
    v = check_frm(nested_trace(2, 40.0, NESTED_FIRST))
    assert v.verdict == "holds", v.message
    nested, top = v.details["rejoins"]
    assert nested["judged"] is False and nested["inside"] == [0, 9]
    assert top["judged"] is True and top["restored"] is True
    assert "judged with their enclosing rejoin" in v.message


def test_a_nested_rejoin_s_robots_are_judged_by_the_enclosing_rejoin() -> None:
    # Robot 2 off until the end: the top-level rejoin at 45 s finds it.
    v = check_frm(nested_trace(2, 99.0, NESTED_FIRST))
    assert v.verdict == "violated"
    assert "rejoin at t = 45.000 s" in v.message


def test_a_split_at_the_rejoin_instant_is_not_a_next_split() -> None:
    # Only a split *after* the rejoin ends its window (mutation round four,
    # next_split 7: `ts < t` excused this violation).
    from covproof.properties.restore import next_split

    v = check_frm(split_again_trace(20.0, [0, 9]))
    assert v.verdict == "violated"
    robots = np.arange(0, 10)
    assert next_split([(20.0, (0, 9), 1)], 20.0, robots, 0) is None
    assert next_split([(20.0, (0, 9), 1), (20.5, (0, 9), 1)], 20.0, robots, 0) == 20.5


# Mutation round four (issue 17): where the window ends decides the verdict.
# Samples every 0.5853 s (0.293 m of travel); the distance 6.6 m is reached
# 13.2 s after the rejoin at t = 20 s.


@pytest.mark.parametrize("at, verdict", [(33.25, "violated"), (33.15, "undecided")])
def test_a_split_just_past_or_before_the_distance_decides_judgement(at, verdict) -> None:
    # The split falls between samples, 0.025 m of travel after (or before) the
    # distance: only the window's last, partial interval reaches the distance
    # (restoration 43, 51 dropped it and called the rejoin not judged; with
    # every rejoin cut short FRM is undecided).
    v = check_frm(split_again_trace(at, [0, 9]))
    assert v.verdict == verdict
    assert v.details["rejoins"][0]["judged"] is (verdict == "violated")


def test_a_strip_end_just_past_the_distance_leaves_the_rejoin_judged() -> None:
    trace, times = formation_trace(lambda t: np.where(t >= 15.0, 1.0, 0.0))
    t_end = float(times[-1])  # a sample; the one before is 0.5853 s earlier
    everyone = tuple(range(10))
    # 13.15 s before the end: not judged, the run's only rejoin, so undecided.
    for back, verdict in ((13.25, "violated"), (13.15, "undecided")):
        events = [
            event(0, "start", everyone, strip=0),
            event(10.0, "split", (4, 5), group=[0, 9]),
            event(t_end - back, "rejoin", (4, 5), group=[0, 9]),
            event(t_end, "strip_end", everyone, strip=0),
            event(t_end, "finish", everyone),
        ]
        t = make_trace(
            trace.positions,
            times,
            params=P,
            layout=trace.layout,
            events=events,
            strips=trace.strips,
        )
        assert check_frm(t).verdict == verdict, back


@pytest.mark.parametrize("travel, verdict", [(6.7, "violated"), (6.5, "holds")])
def test_restored_just_past_or_before_the_distance(travel, verdict) -> None:
    # Robot 5 is 1.5 m off at the rejoin and back within 0.33 m after `travel`
    # m, 0.1 m (a third of a sample interval) past or before the distance
    # (restoration 61 cut the window an interval late).
    rate = (1.5 - 0.33 / 0.9) / (travel / P.v)
    trace, _ = formation_trace(lambda t: np.clip(1.5 - rate * (t - 20.0), 0.0, 1.5))
    v = check_frm(trace)
    assert v.verdict == verdict
    if verdict == "holds":
        assert v.margin == pytest.approx(6.6 - travel, abs=1e-6)


def test_an_interval_whose_floor_but_not_minimum_is_within_tolerance_is_no_restoration() -> None:
    # From t = 20 to 22 robots 5 and 6 swap a 1 m x-offset: each alone comes
    # back to the formation in the interval (its floor is 0.1 m) but never
    # together (deviation at least 0.4 m > 0.33 m). Robot 6 then returns from
    # t = 24 to 30, within 0.33 m at t = 24 + 6 (1 - 0.3667) = 27.8 s
    # (restoration 142 took the swap interval for the restoration).
    times, pos, layout, strip = marching_formation(P, 60.0, samples=201)
    pick = [0.0, 20.0, 22.0, 24.0, 30.0, 40.0, 60.0, float(times[-1])]
    sel = np.array([int(np.argmin(abs(times - t))) for t in pick])
    t_s = np.array(pick)
    base = pos[sel] - np.array([0.0, 1.0]) * (times[sel] - t_s)[:, None, None] * P.v
    base[:, 5, 0] += np.interp(t_s, [0, 15.0, 20.0, 22.0, 1e9], [0.0, 1.0, 1.0, 0.0, 0.0])
    base[:, 6, 0] += np.interp(t_s, [0, 20.0, 22.0, 24.0, 30.0, 1e9], [0, 0, 1.0, 1.0, 0, 0])
    everyone = tuple(range(10))
    events = [
        event(0, "start", everyone, strip=0),
        event(10, "split", (4, 5), group=[0, 9]),
        event(20, "rejoin", (4, 5), group=[0, 9]),
        event(t_s[-1], "finish", everyone),
    ]
    trace = make_trace(base, t_s, params=P, layout=layout, events=events, strips=(strip,))
    v = check_frm(trace)
    assert v.verdict == "holds"
    t_ok = 24.0 + 6.0 * (1.0 - 0.33 / 0.9)
    assert v.details["rejoins"][0]["t_restored"] == pytest.approx(t_ok, abs=1e-6)
    assert v.details["rejoins"][0]["deviation"] <= 0.33 + 1e-9
    assert v.margin == pytest.approx(6.6 - P.v * (t_ok - 20.0), abs=1e-6)


def rejoin_trace(robot: int, off: float, rejoin_events):
    """Robot ``robot`` ``off`` m to the side from t = 15 s on; the given split/rejoin events."""
    trace, times = formation_trace()
    pos = trace.positions.copy()
    pos[times >= 15.0, robot, 0] += off
    everyone = tuple(range(10))
    events = [event(0, "start", everyone, strip=0), *rejoin_events]
    events += [
        event(times[-1], "strip_end", everyone, strip=0),
        event(times[-1], "finish", everyone),
    ]
    return make_trace(pos, times, params=P, layout=trace.layout, events=events, strips=trace.strips)


@pytest.mark.parametrize("robot", [0, 9])
def test_a_rejoin_without_group_judges_every_robot(robot: int) -> None:
    # check_frm 30, 32 (round four) left robot 0 or robot N-1 out.
    t = rejoin_trace(robot, 1.0, [event(10.0, "split", (4, 5)), event(20.0, "rejoin", (4, 5))])
    assert check_frm(t).verdict == "violated"


def test_the_tolerance_argument_is_used() -> None:
    # Robot 5 0.1 m off: deviation 0.09 m, within the default 0.33 m but not 0.05 m.
    t = rejoin_trace(5, 0.1, [event(10.0, "split", (4, 5)), event(20.0, "rejoin", (4, 5))])
    assert check_frm(t).verdict == "holds"
    v = check_frm(t, tolerance=0.05)
    assert v.verdict == "violated"
    assert v.witness["deviation"] == pytest.approx(0.09, abs=1e-9)


def test_a_rejoin_outside_any_sweep_does_not_end_the_judgement() -> None:
    # check_frm 87 (round four): `break` for `continue` skipped every later rejoin.
    trace, times = formation_trace()
    pos = trace.positions.copy()
    pos[times >= 15.0, 5, 0] += 1.0
    everyone = tuple(range(10))
    events = [
        event(0.5, "rejoin", (4, 5), group=[0, 9]),  # before the sweep starts
        event(1.0, "start", everyone, strip=0),
        event(10.0, "split", (4, 5), group=[0, 9]),
        event(20.0, "rejoin", (4, 5), group=[0, 9]),
        event(times[-1], "strip_end", everyone, strip=0),
        event(times[-1], "finish", everyone),
    ]
    t = make_trace(pos, times, params=P, layout=trace.layout, events=events, strips=trace.strips)
    v = check_frm(t)
    assert v.details["rejoins"][0]["note"] == "rejoin outside any strip sweep"
    assert v.verdict == "violated"


@pytest.mark.parametrize("pair, group, excused", [((1, 2), [0, 3], False), ((6, 7), [5, 9], True)])
def test_only_a_split_of_the_rejoined_robots_at_another_obstacle_excuses(pair, group, excused):
    # next_split 15, 16 (round four, on the obstacle-aware rule): any split
    # with a group, or one overlapping on one side only, excused the rejoin.
    trace, times = formation_trace(lambda t: np.where(t >= 15.0, 1.0, 0.0))
    everyone = tuple(range(10))
    events = [
        event(0, "start", everyone, strip=0),
        event(10.0, "split", (7, 8), group=[5, 9], obstacle=0),
        event(20.0, "rejoin", (7, 8), group=[5, 9], obstacle=0),  # robot 5 is 1 m off
        event(21.0, "split", pair, group=group, obstacle=1),
        event(times[-1], "strip_end", everyone, strip=0),
        event(times[-1], "finish", everyone),
    ]
    t = make_trace(
        trace.positions, times, params=P, layout=trace.layout, events=events, strips=trace.strips
    )
    v = check_frm(t)
    assert (v.verdict != "violated") is excused
    assert v.details["rejoins"][0]["judged"] is not excused


def test_a_split_overlapping_the_rejoined_group_on_one_side_does_not_postpone_its_judgement() -> (
    None
):
    # Splits nest (a subgroup's split lies inside its group's); one of robots
    # 3-6 reaching across the rejoined group 5-9 is neither nested in it nor
    # enclosing it, so it cannot delay when the formation of 5-9 is judged:
    # robot 7 back only at 40 s, 10 m after the rejoin at 20 s, is violated.
    partial = [
        event(10.0, "split", (6, 7), group=[5, 9], obstacle=0),
        event(12.0, "split", (4, 5), group=[3, 6], obstacle=1),
        event(20.0, "rejoin", (6, 7), group=[5, 9], obstacle=0),
        event(38.0, "rejoin", (4, 5), group=[3, 6], obstacle=1),
    ]
    v = check_frm(nested_trace(7, 40.0, partial))
    assert v.verdict == "violated", v.message


@pytest.mark.parametrize(
    "mid",
    [
        # the top-level split never rejoins: the nested rejoin waits on it for ever
        [
            event(10.0, "split", (4, 5), group=[0, 9], obstacle=0),
            event(12.0, "split", (1, 2), group=[0, 4], obstacle=1),
            event(20.0, "rejoin", (1, 2), group=[0, 4], obstacle=1),
        ],
        # the nested split never rejoins: the top-level rejoin is never judged
        [
            event(10.0, "split", (4, 5), group=[0, 9], obstacle=0),
            event(12.0, "split", (1, 2), group=[0, 4], obstacle=1),
            event(20.0, "rejoin", (4, 5), group=[0, 9], obstacle=0),
        ],
    ],
)
def test_rejoins_that_wait_on_a_split_that_never_rejoins_are_not_a_holds(mid) -> None:
    # Robot 2 (or 5) never back in formation: with no rejoin judged FRM has
    # proven nothing (CON reports the split that never rejoined).
    v = check_frm(nested_trace(2 if mid[-1].data["group"] == [0, 4] else 5, 99.0, mid))
    assert v.verdict == "undecided", v.message
    json.dumps(v.details, allow_nan=False)  # no infinite time in the details
