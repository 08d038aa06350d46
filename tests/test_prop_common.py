"""The checkers' shared pieces, one by one (issue 17: mutation testing of common.py).

Every checker's verdict goes through these: the tolerance, exact positions
between samples, ``judge`` at the bound, the split exemptions and the sweep
phases. A change that widens an exemption or a tolerance, or shifts an
instant, makes some verdict more lenient; each test pins one of them.
"""

from __future__ import annotations

import numpy as np
import pytest
from tracekit import event, make_trace

from covproof.properties.common import (
    SplitPeriod,
    TraceDataError,
    event_group,
    event_number,
    exempt_mask,
    interval_times,
    judge,
    make_verdict,
    model_limit_stop,
    phase_at,
    positions_at,
    robots_witness,
    split_periods,
    sweep_phases,
    tolerance,
)
from covproof.trace import Strip


def two_robots(times=(0.0, 1.0, 3.0, 4.0), **kw):
    a = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 2.0], [3.0, 2.0]])
    pos = np.stack([a, a + [0.0, 1.0]], axis=1)
    return make_trace(pos, list(times), **kw)


def test_tolerance_is_a_billionth_of_the_extent() -> None:
    assert tolerance(make_trace(np.zeros((2, 2, 2)), field=(0, 0, 20, 5))) == pytest.approx(2e-8)
    assert tolerance(make_trace(np.zeros((2, 2, 2)), field=(0, 0, 5, 30))) == pytest.approx(3e-8)
    # At least 1e-9 m on tiny fields; positions far outside widen it.
    assert tolerance(make_trace(np.zeros((2, 2, 2)), field=(0, 0, 0.2, 0.1))) == pytest.approx(1e-9)
    far = np.zeros((2, 2, 2))
    far[1, 1] = [-70.0, 3.0]
    assert tolerance(make_trace(far, field=(0, 0, 20, 5))) == pytest.approx(7e-8)
    # A field far from the origin: the extent is the field's width and height
    # (10 m) or the largest coordinate (105 m), not a sum of coordinates (210 m).
    off = np.full((2, 2, 2), 105.0)
    assert tolerance(make_trace(off, field=(100, 100, 110, 110))) == pytest.approx(1.05e-7)


def test_positions_between_samples_are_exact() -> None:
    trace = two_robots()
    np.testing.assert_allclose(positions_at(trace, 0.25), [[0.25, 0.0], [0.25, 1.0]])
    # Uneven intervals: t = 2 is halfway through [1, 3].
    np.testing.assert_allclose(positions_at(trace, 2.0), [[1.0, 1.0], [1.0, 2.0]])
    np.testing.assert_allclose(positions_at(trace, 3.0), [[1.0, 2.0], [1.0, 3.0]])
    np.testing.assert_allclose(positions_at(trace, 3.5), [[2.0, 2.0], [2.0, 3.0]])
    # Clamped to the trace.
    np.testing.assert_allclose(positions_at(trace, -1.0), trace.positions[0])
    np.testing.assert_allclose(positions_at(trace, 9.0), trace.positions[-1])
    many = positions_at(trace, np.array([0.5, 4.0]))
    assert many.shape == (2, 2, 2)
    np.testing.assert_allclose(many[1], trace.positions[-1])
    one = make_trace(np.array([[[1.0, 2.0], [3.0, 4.0]]]), [0.0])
    np.testing.assert_allclose(positions_at(one, 5.0), [[1.0, 2.0], [3.0, 4.0]])
    np.testing.assert_allclose(positions_at(one, np.array([0.0, 1.0])).shape, (2, 2, 2))


def test_interval_times() -> None:
    trace = two_robots()
    np.testing.assert_allclose(
        interval_times(trace, np.array([0, 1, 2]), np.array([0.5, 0.25, 1.0])), [0.5, 1.5, 4.0]
    )


@pytest.mark.parametrize(
    ("margin", "strict", "verdict"),
    [
        (2e-8, True, "holds"),
        (1e-8, True, "undecided"),
        (0.0, True, "undecided"),
        (-1e-8, True, "undecided"),
        (-2e-8, True, "violated"),
        (1e-8, False, "holds"),
        (-1e-8, False, "holds"),
        (-1.01e-8, False, "violated"),
        (-2e-8, False, "violated"),
    ],
)
def test_judge_at_the_tolerance(margin: float, strict: bool, verdict: str) -> None:
    assert judge("X", margin, 1e-8, strict) == verdict


def test_make_verdict_keeps_finite_margins_only() -> None:
    v = make_verdict("COL", "holds", np.float64(0.25), None, "m")
    assert v.margin == 0.25 and type(v.margin) is float
    assert v.details == {}
    assert make_verdict("COL", "holds", np.inf, None, "m").margin is None
    assert make_verdict("COL", "holds", np.nan, None, "m").margin is None
    assert make_verdict("COL", "holds", None, None, "m").margin is None
    v = make_verdict("COL", "violated", -1.0, {"time": 1.0}, "msg", {"a": 1})
    assert (v.code, v.verdict, v.witness, v.message, v.details) == (
        "COL",
        "violated",
        {"time": 1.0},
        "msg",
        {"a": 1},
    )


def test_event_fields_are_read_or_rejected() -> None:
    e = event(2.0, "split", (1, 2), size=3, group=[4, 1])
    assert event_number(e, "size", 0) == 3.0
    assert event_number(e, "absent", 7) == 7.0
    assert event_group(e) == (1, 4)
    assert event_group(event(2.0, "split", (1, 2))) is None
    for bad in (True, float("nan"), float("inf"), "3", None):
        with pytest.raises(TraceDataError, match="size"):
            event_number(event(2.0, "split", (1, 2), size=bad), "size", 0)
    for bad in ([1], [1, 2, 3], [1, True], [1.0, 2], "12", 5):
        with pytest.raises(TraceDataError, match="group"):
            event_group(event(2.0, "split", (1, 2), group=bad))


def test_split_periods_pair_splits_with_rejoins() -> None:
    events = [
        event(0.0, "start", (0, 1, 2), strip=0),
        event(0.5, "rejoin", (0, 1)),  # no split open: ignored
        event(1.0, "split", (2, 1)),
        event(1.5, "split", (1, 2)),  # already open: the first split counts
        event(2.0, "split", (0,)),  # one robot: ignored
        event(2.5, "rejoin", (1, 2)),
        event(3.0, "split", (0, 1)),
    ]
    pos = np.zeros((5, 3, 2)) + np.arange(3)[None, :, None]
    trace = make_trace(pos, [0.0, 1.0, 2.0, 3.0, 4.0], events=events)
    assert split_periods(trace) == [
        SplitPeriod(1.0, 2.5, (1, 2), True),
        SplitPeriod(3.0, 4.0, (0, 1), False),
    ]


def test_exempt_samples_are_strictly_inside_the_split() -> None:
    pos = np.zeros((6, 4, 2)) + np.arange(4)[None, :, None]
    trace = make_trace(pos, [0.0, 1.0, 2.0, 3.0, 4.0, 5.0])
    periods = [
        SplitPeriod(1.0, 3.0, (0, 1), True),
        SplitPeriod(2.5, 5.0, (2, 3), False),  # never rejoined: to the end
        SplitPeriod(0.0, 5.0, (0, 2), True),  # not a chain link
        SplitPeriod(0.0, 5.0, (3, 4), True),  # no such link
    ]
    mask = exempt_mask(trace, periods)
    assert mask.T.tolist() == [
        [False, False, True, False, False, False],
        [False] * 6,
        [False, False, False, True, True, True],
    ]


def strips3():
    return (Strip(0, 0.0, 4.0, 1), Strip(1, 4.0, 8.0, -1), Strip(2, 8.0, 12.0, 1))


def phased(events, end: float = 10.0):
    pos = np.zeros((2, 2, 2)) + [[[0.0, 0.0], [1.0, 0.0]]]
    return make_trace(pos, [0.0, end], field=(0, 0, 12, 5), events=events, strips=strips3())


def test_sweep_phases_run_from_start_or_transition_end_to_the_strip_end() -> None:
    events = [
        event(0.0, "start", (0, 1), strip=0),
        event(3.0, "strip_end", (0, 1), strip=0),
        event(3.0, "transition_start", (0, 1)),
        event(4.0, "transition_end", (0, 1), strip=1),
        event(5.0, "transition_end", (0, 1), strip=2),  # closes strip 1 early
        event(7.0, "stuck", (0, 1)),
        event(8.0, "transition_end", (0, 1), strip=1),  # runs to the end
    ]
    phases = sweep_phases(phased(events))
    assert [(p.strip.index, p.t0, p.t1) for p in phases] == [
        (0, 0.0, 3.0),
        (1, 4.0, 5.0),
        (2, 5.0, 7.0),
        (1, 8.0, 10.0),
    ]
    assert phase_at(phases, 3.5) is None
    assert phase_at(phases, 5.0).strip.index == 2  # the later one at a boundary
    assert phase_at(phases, 4.5).strip.index == 1
    assert phase_at(phases, 10.0).strip.index == 1
    assert phase_at(phases, 10.5) is None


def test_sweep_phases_without_events_are_one_sweep_of_the_first_strip() -> None:
    phases = sweep_phases(phased([event(2.0, "split", (0, 1))]))
    assert [(p.strip.index, p.t0, p.t1) for p in phases] == [(0, 0.0, 10.0)]
    # A strip index the trace does not list: the whole field as strip 0.
    phases = sweep_phases(phased([event(1.0, "start", (0, 1), strip=7)]))
    assert [(p.strip.x_min, p.strip.x_max, p.t0, p.t1) for p in phases] == [(0.0, 12.0, 1.0, 10.0)]


def test_model_limit_stop_is_the_first_stop_the_model_flagged() -> None:
    flagged = event(4.0, "time_limit", (0, 1), model_limit=True)
    assert model_limit_stop(phased([event(0.0, "start", (0, 1), strip=0), flagged])) == flagged
    plain = event(3.0, "stuck", (0, 1))
    assert model_limit_stop(phased([plain, flagged])) is None
    assert model_limit_stop(phased([event(4.0, "stuck", (0, 1), model_limit=False)])) is None
    stuck = event(4.0, "stuck", (0, 1), model_limit=True)
    assert model_limit_stop(phased([stuck])) == stuck


def test_witnesses_hold_plain_values() -> None:
    w = robots_witness(
        np.float64(1.5), (np.int64(2), 3), d=np.float32(0.5), p=np.array([1.0, 2.0]), q=(1, (2,))
    )
    assert w == {"time": 1.5, "robots": [2, 3], "d": 0.5, "p": [1.0, 2.0], "q": [1, [2]]}
    assert type(w["d"]) is float and type(w["robots"][0]) is int


def test_sweep_phases_end_at_the_last_sample_and_keep_the_listed_strip() -> None:
    # Round four (sweep_phases 4, 40, 92): an open sweep ended at the second
    # sample; a start without `strip` read strip 1; with no events the phase
    # used the whole field, not the trace's first strip.
    pos = np.zeros((3, 2, 2)) + [[[0.0, 0.0], [1.0, 0.0]]]
    trace = make_trace(
        pos,
        [0.0, 4.0, 10.0],
        field=(0, 0, 12, 5),
        events=[event(1.0, "start", (0, 1))],
        strips=strips3(),
    )
    assert [(p.strip, p.t0, p.t1) for p in sweep_phases(trace)] == [(strips3()[0], 1.0, 10.0)]
    bare = make_trace(pos, [0.0, 4.0, 10.0], field=(0, 0, 12, 5), events=[], strips=strips3())
    assert [(p.strip, p.t0, p.t1) for p in sweep_phases(bare)] == [(strips3()[0], 0.0, 10.0)]
