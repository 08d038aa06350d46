"""PHY (physical coverage), SPD (faster than the baseline) and the "not applicable" verdict."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from tracekit import brute_distance, event, make_trace

from covproof.baseline import physical_band
from covproof.params import Params
from covproof.properties import check_all, check_phy, judge_spd, physical_free_space
from covproof.trace import Trace
from covproof.verdicts import Verdict

P = Params(N=2)


def lawnmower(spacing: float, width: float = 2.0, height: float = 1.2) -> np.ndarray:
    """One robot mowing a width x height field in passes along x, ``spacing`` apart (centre on the edges)."""
    pts = []
    ys = np.arange(0.0, height + spacing, spacing)
    ys[-1] = min(ys[-1], height)
    for k, y in enumerate(ys):
        xs = (0.0, width) if k % 2 == 0 else (width, 0.0)
        pts += [(xs[0], y), (xs[1], y)]
    path = np.array(pts)
    both = np.stack([path, path + (0.0, 0.0)], axis=1)  # two robots on the same path (N = 2)
    return both


def as_baseline(trace: Trace) -> Trace:
    return replace(trace, algorithm="rekleitis2004")


def test_phy_holds_when_passes_overlap_and_fails_with_a_witness_when_they_do_not():
    field = (0.0, 0.0, 2.0, 1.2)
    good = as_baseline(make_trace(lawnmower(0.27), params=P, field=field))
    v = check_phy(good)
    assert v.verdict == "holds" and v.margin > 0
    bad = as_baseline(make_trace(lawnmower(0.4), params=P, field=field))
    v = check_phy(bad)
    assert v.verdict == "violated"
    point = np.array([v.witness["point"]])
    # The witness really is farther than the footprint radius from every path.
    assert brute_distance(point, bad.positions)[0] > P.robot_radius
    assert physical_free_space(bad).contains(__import__("shapely").Point(point[0]))


def test_phy_leaves_out_the_band_at_an_obstacles_foot():
    field = (0.0, 0.0, 2.0, 1.2)
    obstacle = [(0.8, 0.5), (1.2, 0.5), (1.2, 0.7), (0.8, 0.7)]
    trace = as_baseline(make_trace(lawnmower(0.27), params=P, field=field, obstacles=[obstacle]))
    region = physical_free_space(trace)
    band = physical_band(P)
    # the field less the obstacle grown by the band (Minkowski sum of a rectangle and a disc)
    grown = 0.4 * 0.2 + 2 * (0.4 + 0.2) * band + np.pi * band**2
    assert region.area == pytest.approx(2.0 * 1.2 - grown, rel=1e-3)


def test_properties_that_are_no_promise_say_not_applicable():
    paper = make_trace(lawnmower(0.27), params=P, field=(0.0, 0.0, 2.0, 1.2))
    verdicts = {v.code: v.verdict for v in check_all(paper, codes=("PHY", "COV"))}
    assert verdicts == {"COV": "holds", "PHY": "not applicable"}
    base = as_baseline(paper)
    verdicts = {v.code: v for v in check_all(base, codes=("OVL", "CON", "FRM", "PRM", "SPD"))}
    assert {v.verdict for v in verdicts.values()} == {"not applicable"}
    assert "rekleitis2004" in verdicts["OVL"].message
    assert verdicts["OVL"].is_fine and not Verdict("X", "undecided").is_fine


def finished_at(t: float, algorithm: str = "paper") -> Trace:
    pos = np.zeros((2, 2, 2))
    pos[:, 1, 0] = 1.0
    trace = make_trace(pos, [0.0, t], params=P, field=(-1.0, -1.0, 2.0, 1.0))
    return replace(trace, algorithm=algorithm)


COV_HOLDS = Verdict("COV", "holds", 0.1)


def test_spd_holds_when_the_paper_finishes_first_with_every_point_sensed():
    v = judge_spd(finished_at(100.0), COV_HOLDS, finished_at(300.0, "rekleitis2004"))
    assert v.verdict == "holds" and v.margin == pytest.approx(200.0)
    assert v.witness == {"paper_finish": 100.0, "baseline_finish": 300.0, "cov": "holds"}


def test_spd_is_violated_when_the_baseline_finishes_first_or_coverage_fails():
    v = judge_spd(finished_at(300.0), COV_HOLDS, finished_at(100.0, "rekleitis2004"))
    assert v.verdict == "violated" and v.margin == pytest.approx(-200.0)
    v = judge_spd(
        finished_at(100.0), Verdict("COV", "violated"), finished_at(300.0, "rekleitis2004")
    )
    assert v.verdict == "violated"
    unfinished = replace(finished_at(100.0), events=(event(0.0, "start", (0, 1), strip=0),))
    assert (
        judge_spd(unfinished, COV_HOLDS, finished_at(300.0, "rekleitis2004")).verdict == "violated"
    )


def test_spd_is_undecided_when_the_baseline_model_stops_on_a_case_it_does_not_model():
    stopped = replace(
        finished_at(50.0, "rekleitis2004"),
        events=(event(50.0, "stuck", (0, 1), reason="cell", model_limit=True),),
    )
    assert judge_spd(finished_at(100.0), COV_HOLDS, stopped).verdict == "undecided"
    assert (
        judge_spd(
            finished_at(100.0), Verdict("COV", "undecided"), finished_at(300.0, "rekleitis2004")
        ).verdict
        == "undecided"
    )


def test_spd_a_tie_is_not_faster() -> None:
    # "Performs faster" is strict: finishing at the same time violates SPD.
    v = judge_spd(finished_at(100.0), COV_HOLDS, finished_at(100.0, "rekleitis2004"))
    assert v.verdict == "violated" and v.margin == 0.0
    v = judge_spd(finished_at(100.0), COV_HOLDS, finished_at(100.001, "rekleitis2004"))
    assert v.verdict == "holds" and v.margin == pytest.approx(0.001)


def test_spd_a_baseline_trace_that_merely_ends_early_decides_nothing() -> None:
    """No finish and no stuck event, the trace ending before the paper's finish
    (a time limit, a truncated file): nothing says the baseline is slower."""
    ended = replace(
        finished_at(50.0, "rekleitis2004"),
        events=(event(50.0, "time_limit", (0, 1)),),
    )
    assert float(ended.times[-1]) < 100.0
    assert judge_spd(finished_at(100.0), COV_HOLDS, ended).verdict == "undecided"
    # A model-limit time stop is undecided too, and says why.
    limited = replace(ended, events=(event(50.0, "time_limit", (0, 1), model_limit=True),))
    v = judge_spd(finished_at(100.0), COV_HOLDS, limited)
    assert v.verdict == "undecided" and "does not model" in v.message
    # Still running when the paper finished: slower.
    assert judge_spd(finished_at(40.0), COV_HOLDS, ended).verdict == "holds"


def test_spd_a_baseline_stuck_counts_as_slower_only_if_still_going_when_the_paper_finished() -> (
    None
):
    stopped = replace(
        finished_at(50.0, "rekleitis2004"),
        events=(event(50.0, "stuck", (0, 1), reason="cell"),),
    )
    # Stuck at 50 s, the paper done at 100 s: the baseline model stalled,
    # which says nothing about the 2004 algorithm's speed.
    v = judge_spd(finished_at(100.0), COV_HOLDS, stopped)
    assert v.verdict == "undecided" and "stuck" in v.message
    # Stuck at 50 s, the paper done at 40 s: it was slower either way.
    v = judge_spd(finished_at(40.0), COV_HOLDS, stopped)
    assert v.verdict == "holds" and v.margin is None
    assert v.witness["baseline_finish"] is None
    # Unfinished paper runs and COV failures violate whatever the baseline did.
    unfinished = replace(finished_at(100.0), events=(event(0.0, "start", (0, 1), strip=0),))
    assert judge_spd(unfinished, COV_HOLDS, stopped).verdict == "violated"
    assert judge_spd(finished_at(100.0), Verdict("COV", "violated"), stopped).verdict == "violated"


def test_check_all_certifies_coverage_once_for_cov_and_spd(monkeypatch):
    # SPD needs COV's verdict; with both asked for, check_all hands COV's over
    # instead of certifying the coverage a second time inside SPD.
    import covproof.properties.cov as cov_module
    from covproof.layout import make_layout
    from covproof.model import simulate

    trace = simulate(Params(N=4), make_layout((0.0, 0.0, 12.0, 6.0)))
    calls: list[int] = []
    real = cov_module.check_cov
    monkeypatch.setattr(cov_module, "check_cov", lambda *a, **k: calls.append(1) or real(*a, **k))
    alone = check_all(trace, codes=("SPD",))[0]
    assert len(calls) == 1  # SPD on its own certifies COV itself
    both = {v.code: v for v in check_all(trace, codes=("COV", "SPD"))}
    assert len(calls) == 1  # ... but not again when COV was checked first
    assert both["SPD"].verdict == alone.verdict == "holds"
    assert both["SPD"].margin == alone.margin
