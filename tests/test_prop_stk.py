"""STK: progress, termination, bounded dead-end projections."""

from __future__ import annotations

import numpy as np
import pytest
from tracekit import event, make_trace

from covproof.params import Params
from covproof.properties import check_stk
from covproof.properties.common import Phase
from covproof.properties.progress import progress_window, window_progress
from covproof.trace import Strip

P = Params(N=2)  # d = 3.3, v = 0.5: window 66 s


def marching(speed: float = 0.5, duration: float = 200.0, samples: int = 41) -> np.ndarray:
    times = np.linspace(0.0, duration, samples)
    a = np.column_stack([np.zeros(samples), speed * times])
    return times, np.stack([a, a + [3.0, 0.0]], axis=1)


def test_steady_march_holds_with_window_progress_as_margin() -> None:
    times, pos = marching()
    v = check_stk(make_trace(pos, times, params=P))
    assert progress_window(make_trace(pos, times, params=P)) == pytest.approx(66.0)
    assert v.verdict == "holds"
    assert v.margin == pytest.approx(0.5 * 66.0, rel=1e-9)


def test_time_limit_is_violated() -> None:
    times, pos = marching()
    events = [event(0, "start", (0, 1), strip=0), event(200, "time_limit", (0, 1), limit=200.0)]
    v = check_stk(make_trace(pos, times, params=P, events=events))
    assert v.verdict == "violated"
    assert v.witness["event"] == "time_limit"
    assert v.witness["time"] == pytest.approx(200.0)


def test_a_trace_without_finish_did_not_terminate() -> None:
    times, pos = marching()
    v = check_stk(make_trace(pos, times, params=P, finish=False))
    assert v.verdict == "violated"
    assert v.witness["reason"] == "no finish"


def test_a_robot_that_stops_for_longer_than_the_window_is_stuck() -> None:
    times, pos = marching(samples=201)
    # Robot 1 stops between t = 50 and t = 130 (80 s > 66 s), then catches up.
    stop = (times >= 50) & (times <= 130)
    pos[stop, 1, 1] = 25.0
    v = check_stk(make_trace(pos, times, params=P))
    assert v.verdict == "violated"
    assert v.witness["robots"] == [1]
    assert v.witness["reason"] == "no progress"
    lo, hi = v.witness["window"]
    assert lo >= 50.0 - 1e-9 and hi <= 130.0 + 1e-9
    assert v.witness["progress"] == pytest.approx(0.0, abs=1e-9)


def test_a_pause_shorter_than_the_window_is_progress() -> None:
    times, pos = marching(samples=201)
    stop = (times >= 50) & (times <= 100)  # 50 s < 66 s
    pos[stop, 1, 1] = 25.0
    v = check_stk(make_trace(pos, times, params=P))
    assert v.verdict == "holds"
    assert v.margin == pytest.approx(0.5 * 16.0, abs=1e-6)


def test_transitions_are_not_judged_for_progress() -> None:
    times, pos = marching(samples=201)
    stop = (times >= 50) & (times <= 150)
    pos[stop, :, 1] = 25.0
    events = [
        event(0, "start", (0, 1), strip=0),
        event(50, "strip_end", (0, 1), strip=0),
        event(50, "transition_start", (0, 1), strip=1),
        event(150, "transition_end", (0, 1), strip=1, heading=1),
        event(200, "strip_end", (0, 1), strip=1),
        event(200, "finish", (0, 1)),
    ]
    from covproof.trace import Strip

    strips = (Strip(0, -1.0, 4.0, 1), Strip(1, -1.0, 4.0, 1))
    v = check_stk(make_trace(pos, times, params=P, events=events, strips=strips))
    assert v.verdict == "holds"


def test_projections_beyond_the_limit_are_violated() -> None:
    times, pos = marching()
    events = [event(0, "start", (0, 1), strip=0)]
    events += [
        event(10 + k, "boundary_projection", (0,), offset=0.4 * (k + 1), count=k + 1)
        for k in range(P.projection_limit + 1)
    ]
    events += [event(200, "strip_end", (0, 1), strip=0), event(200, "finish", (0, 1))]
    v = check_stk(make_trace(pos, times, params=P, events=events))
    assert v.verdict == "violated"
    assert v.witness["reason"] == "projection limit"
    assert v.witness["count"] == P.projection_limit + 1


def test_projections_beyond_what_the_protrusion_needs_are_violated() -> None:
    p = Params(N=10)
    times = np.linspace(0, 200, 41)
    xs = np.linspace(0.0, 13.2, 10)
    pos = np.stack([np.column_stack([np.full_like(times, x), 0.5 * times]) for x in xs], axis=1)
    # An obstacle protruding 0.5 m past the right boundary x = 13.2: one step of
    # (N/2 - 1) d / 8 = 1.65 m covers 0.5 + 0.3 + 0.15.
    tri = [(12.0, 40.0), (13.7, 42.0), (12.2, 44.0)]
    everyone = tuple(range(10))
    events = [
        event(0, "start", everyone, strip=0),
        event(60, "dead_end", (9,), obstacle=0),
        event(61, "boundary_projection", (9,), offset=1.65, count=1),
        event(62, "boundary_projection", (9,), offset=3.3, count=2),
        event(200, "strip_end", everyone, strip=0),
        event(200, "finish", everyone),
    ]
    world = {
        "params": p,
        "field": (0, 0, 26.4, 110),
        "obstacles": [tri],
        "strips": (Strip(0, 0.0, 13.2, 1),),
    }
    v = check_stk(make_trace(pos, times, events=events, **world))
    assert v.verdict == "violated"
    assert v.witness["reason"] == "projections beyond need"
    assert v.witness["bound"] == 1
    ok = events[:3] + events[4:]
    assert check_stk(make_trace(pos, times, events=ok, **world)).verdict == "holds"


def test_backwards_motion_is_not_progress() -> None:
    times = np.linspace(0, 100, 21)
    y = np.where(times < 50, 0.5 * times, 25 - 0.5 * (times - 50))
    a = np.column_stack([np.zeros_like(times), y])
    pos = np.stack([a, a + [3.0, 0.0]], axis=1)
    v = check_stk(make_trace(pos, times, params=P))
    assert v.verdict == "violated"
    assert v.witness["progress"] < 0
    # Worst window [34, 100]: from y = 17 back to y = 0.
    assert v.margin == pytest.approx(-17.0, abs=1e-9)


@pytest.mark.parametrize("seed", range(6))
def test_window_progress_agrees_with_dense_windows(seed: int) -> None:
    # Irregular samples, pauses and backward steps, a sweep that starts and
    # ends between samples, heading +1 or -1: the reported smallest progress
    # is achieved by its own window and no window of a dense sweep does worse.
    rng = np.random.default_rng(5000 + seed)
    k = int(rng.integers(12, 60))
    times = np.cumsum(np.concatenate(([0.0], rng.uniform(0.2, 9.0, k - 1))))
    steps = rng.normal(0.4, 1.0, (k, 3)) * (rng.random((k, 3)) > 0.25)
    steps[0] = 0.0
    y = np.cumsum(steps, axis=0)
    pos = np.stack([np.column_stack([np.full(k, 2.0 * i), y[:, i]]) for i in range(3)], axis=1)
    heading = int(rng.choice([-1, 1]))
    strips = (Strip(0, -1.0, 6.0, heading),)
    t0, t1 = np.interp(rng.uniform([0.0, 0.8], [0.2, 1.0]), [0.0, 1.0], times[[0, -1]])
    trace = make_trace(pos, times, params=Params(N=3), strips=strips)
    # Windows from a few samples long to longer than the sweep (one window).
    window = float((1.3 if seed == 0 else rng.uniform(0.05, 0.5)) * (t1 - t0))
    gain, start = window_progress(trace, Phase(strips[0], t0, t1), window)
    w = min(window, t1 - t0)
    forward = heading * pos[:, :, 1]
    for i in range(3):
        s = np.concatenate((np.linspace(t0, t1 - w, 4001), [t0, t1 - w]))
        dense = np.interp(s + w, times, forward[:, i]) - np.interp(s, times, forward[:, i])
        assert gain[i] <= dense.min() + 1e-9, (i, gain[i], dense.min())
        assert t0 - 1e-12 <= start[i] <= t1 - w + 1e-12
        own = np.interp(start[i] + w, times, forward[:, i]) - np.interp(
            start[i], times, forward[:, i]
        )
        assert own == pytest.approx(gain[i], abs=1e-9)


def test_progress_at_the_tolerance_is_stuck() -> None:
    # Margin is the smallest window progress; progress not above the
    # tolerance (2e-7 m on this 200 m field) is no progress.
    times = np.linspace(0.0, 200.0, 5)
    for gain, verdict in ((1e-7, "violated"), (0.0, "violated"), (1e-6, "holds")):
        y = gain * times / 200.0
        a = np.column_stack([np.zeros_like(times), y])
        pos = np.stack([a, a + [3.0, 0.0]], axis=1)
        trace = make_trace(pos, times, params=P, field=(0, 0, 200, 200))
        v = check_stk(trace, window=200.0)
        assert v.verdict == verdict, (gain, v.margin)
        assert v.margin == pytest.approx(gain, abs=1e-12)


@pytest.mark.parametrize(
    ("t0", "t1", "still", "start"),
    [(0.0, 95.0, (0.0, 90.0), 75.0), (5.0, 100.0, (10.0, 100.0), 5.0)],
)
def test_the_worst_window_can_start_at_either_end_of_the_sweep(t0, t1, still, start) -> None:
    # Samples every 10 s, 0.5 m/s, standing still outside ``still``: a 20 s
    # window gains 10 m except at the sweep end that lies between samples
    # next to the standstill ([75, 95] or [5, 25]: 7.5 m).
    times = np.arange(0.0, 101.0, 10.0)
    y = 0.5 * np.clip(times, *still)
    a = np.column_stack([np.zeros_like(times), y])
    trace = make_trace(np.stack([a, a + [3.0, 0.0]], axis=1), times, params=P)
    g, s = window_progress(trace, Phase(Strip(0, -1.0, 5.0, 1), t0, t1), 20.0)
    np.testing.assert_allclose(g, [7.5, 7.5])
    np.testing.assert_allclose(s, [start, start])


# Mutation round four (issue 17): the window's length decides the verdict.


def test_the_baseline_progress_window_is_ten_spacings_at_its_own_speed() -> None:
    # A longer window asks for less: a robot parked for less than it is not stuck.
    from dataclasses import replace

    from covproof.baseline import free_speed

    p10 = Params()  # N = 10: free speed 0.14 m/s, not 1 (where / and * agree)
    times = np.linspace(0.0, 100.0, 11)
    pos = np.stack([np.column_stack([np.full(11, 3.0 * i), 0.5 * times]) for i in range(10)], 1)
    trace = replace(make_trace(pos, times, params=p10), algorithm="rekleitis2004")
    expected = 10.0 * p10.d / free_speed(p10)
    assert progress_window(trace) == pytest.approx(expected, rel=1e-12)
    assert expected > 10.0 * p10.d / p10.v  # not the paper's window


def test_a_robot_parked_through_a_window_under_one_second_is_stuck() -> None:
    # Window 0.5 s; robot 1 stands still from t = 50 to t = 51: no progress in
    # [50, 50.5], so STK is violated however short the window is.
    times = np.linspace(0.0, 100.0, 201)
    pos = np.stack([np.column_stack([np.zeros(201), 0.5 * times])] * 2, axis=1)
    pos[:, 1, 0] = 3.0
    pos[:, 1, 1] = 0.5 * np.clip(times, None, 50.0) + 0.5 * np.clip(times - 51.0, 0.0, None)
    v = check_stk(make_trace(pos, times, params=P), window=0.5)
    assert v.verdict == "violated"
    assert v.witness["robots"] == [1]
    assert v.margin == pytest.approx(0.0, abs=1e-9)


def test_a_sweep_of_zero_length_has_no_window_to_judge() -> None:
    times, pos = marching()
    trace = make_trace(pos, times, params=P)
    strip = trace.strips[0]
    gain, start = window_progress(trace, Phase(strip, 40.0, 40.0), 66.0)
    assert gain.shape == (2,) and np.all(gain == np.inf)
    assert start.shape == (2,) and np.all(start == 40.0)


def projection_world(counts: tuple[int, int, int]):
    """N = 6 (projection step (N/2 - 1) d / 8 = 0.825 m) on the strip x in [10, 16.6].

    Three obstacles protrude past the leaders' boundaries: 1.0 m past x = 10
    (leader 0), 1.0 m and 0.3 m past x = 16.6 (leader 5). Each needs
    ceil((protrusion + 0.3 + 0.15) / 0.825) projections: 2, 2 and 1.
    """
    p = Params(N=6)
    times = np.linspace(0, 200, 41)
    xs = np.linspace(10.0, 16.6, 6)
    pos = np.stack([np.column_stack([np.full_like(times, x), 0.5 * times]) for x in xs], axis=1)
    obstacles = [
        [(9.0, 30.0), (11.0, 32.0), (10.5, 34.0)],
        [(15.5, 40.0), (17.6, 42.0), (15.7, 44.0)],
        [(15.5, 50.0), (16.9, 52.0), (15.7, 54.0)],
    ]
    everyone = tuple(range(6))
    events = [event(0, "start", everyone, strip=0)]
    for j, (leader, t, count) in enumerate(
        zip((0, 5, 5), (61.0, 81.0, 101.0), counts, strict=True)
    ):
        events.append(event(t, "dead_end", (leader,), obstacle=j))
        events += [
            event(t + 0.1 * c, "boundary_projection", (leader,), offset=0.825 * c, count=c)
            for c in range(1, count + 1)
        ]
    events += [event(200, "strip_end", everyone, strip=0), event(200, "finish", everyone)]
    return make_trace(
        pos,
        times,
        params=p,
        field=(0.0, 0.0, 30.0, 110.0),
        obstacles=obstacles,
        events=events,
        strips=(Strip(0, 10.0, 16.6, 1),),
    )


def test_the_projections_a_protrusion_needs_are_exact() -> None:
    # A larger need lets unbounded projections through (mutation round four:
    # a smaller step, a 1 m floor on the protrusion, the side picked by y).
    from covproof.properties.progress import projection_need

    trace = projection_world((2, 2, 1))
    assert [projection_need(trace, 0, 0, 61.0), projection_need(trace, 5, 1, 81.0)] == [2, 2]
    assert projection_need(trace, 5, 2, 101.0) == 1
    # At the sweep's first and last instants too.
    assert projection_need(trace, 0, 0, 0.0) == 2
    assert projection_need(trace, 5, 2, 200.0) == 1
    assert check_stk(trace).verdict == "holds"


@pytest.mark.parametrize("counts", [(3, 2, 1), (2, 3, 1), (2, 2, 2)])
def test_one_projection_more_than_the_protrusion_needs_is_violated(counts) -> None:
    v = check_stk(projection_world(counts))
    assert v.verdict == "violated"
    assert v.witness["reason"] == "projections beyond need"
    assert v.witness["count"] == v.witness["bound"] + 1


def test_a_stuck_event_is_violated_even_if_a_finish_follows() -> None:
    # check_stk 15, 17 (round four) read only `time_limit`: a hand-made or
    # merged trace with `stuck` then `finish` passed.
    times, pos = marching()
    events = [
        event(0, "start", (0, 1), strip=0),
        event(150, "stuck", (0, 1), reason="stall"),
        event(200, "strip_end", (0, 1), strip=0),
        event(200, "finish", (0, 1)),
    ]
    v = check_stk(make_trace(pos, times, params=P, events=events))
    assert v.verdict == "violated"
    assert v.witness["event"] == "stuck"
