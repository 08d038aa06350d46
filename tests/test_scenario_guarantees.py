"""The paper's own scenarios keep the paper's promises (issue 10).

Every named scenario on the reference setting, with the default readings,
satisfies COV, OVL, CON, STK, COL and FRM. A case that does not is a strict
xfail naming its entry in docs/findings.md. LOS is reported, not asserted
(docs/properties.md). The generated-layout version runs a handful of fixed
(derandomised) layouts by default and 50 under ``COVPROOF_CHECK_PROFILE=deep``
(a non-strict xfail there, docs/findings.md F2); a generated run with a §2.5
dead end may break F1's promises only. Layouts that once broke promises are
replayed from ``tests/data/f2/``.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from covproof.generators import layouts
from covproof.layout import load_layout
from covproof.model import SCENARIOS, simulate
from covproof.params import Params
from covproof.properties import check_all
from covproof.testing import current_profile

DATA = Path(__file__).resolve().parent / "data" / "f2"

#: The paper's promises every scenario must keep.
PROMISES = ("COV", "OVL", "CON", "STK", "COL", "FRM")

#: Cases that break promises: exactly which, and the docs/findings.md entry that explains why.
#: A case that breaks more, fewer or other promises fails, so the finding is kept true.
#: Empty since docs/findings.md F1 was resolved: every named case keeps every promise.
FINDINGS: dict[str, tuple[frozenset[str], str]] = {}

#: F1 on a generated layout: a run in which a strip leader met a dead end and
#: projected its boundary (§2.5) may break these promises and no others
#: (docs/findings.md F1, F2). Delete once F1 is closed.
F1_PROMISES = frozenset({"COV", "OVL", "CON"})

CASES = [(name, 10) for name in SCENARIOS] + [("figure4", 9), ("figure4", 11)]


def broken(params: Params, layout) -> dict[str, str]:
    """The promises a run breaks, with each verdict's message."""
    return broken_in(simulate(params, layout))


def broken_in(trace) -> dict[str, str]:
    """The promises a trace breaks, with each verdict's message."""
    return {v.code: v.message for v in check_all(trace, PROMISES) if v.verdict != "holds"}


def case_id(name: str, n: int) -> str:
    return name if n == 10 else f"{name}-N{n}"


@pytest.mark.parametrize(("name", "n"), CASES, ids=[case_id(name, n) for name, n in CASES])
def test_named_scenario_keeps_the_promises(name: str, n: int) -> None:
    params = Params(N=n)
    found = broken(params, SCENARIOS[name](params))
    finding = FINDINGS.get(case_id(name, n))
    if finding is None:
        assert found == {}
        return
    expected, reason = finding
    assert set(found) == expected, found
    pytest.xfail(reason)


#: Generated layouts on which the model once broke promises (docs/findings.md F2),
#: stored as files: the robots' team size for each.
F2_LAYOUTS = {
    "behind-its-place-n10": 10,
    "behind-its-place-n12": 12,
    "chatter-stuck-n10": 10,
    "open-hidden-follower-n10": 10,
    "open-hidden-middle-n10": 10,
    "open-back-face-pocket-n10": 10,
    "open-frm-n10": 10,
    "open-three-triangles-stuck-n11": 11,
    # the split-window distribution (docs/findings.md "Nested splits in the
    # split-window distribution"): deep sample, hypothesis seeds 2 and 3
    "nested-frm-n13": 13,
    "open-nested-held-at-back-n12": 12,
    "open-held-at-sliver-n14": 14,
    "open-made-leader-pinned-n14": 14,
    # `covproof check --examples 64 --seed 3` after the fifth session's merges
    "open-straddling-dead-end-n10": 10,
    "open-check-seed1-n10": 10,
}

#: Stored F2 layouts that still break promises: exactly which (docs/findings.md F2).
F2_OPEN = {
    "behind-its-place-n10": frozenset({"CON"}),  # link 5-6 at 3.35 m, middle robot at the back
    # link 7-8 at 3.35 m while robot 7 shuttles at the sliver's tip (docs/findings.md F2)
    "behind-its-place-n12": frozenset({"CON"}),
    # `covproof check --seed 1`: links 3-4 at 3.42 m, robot 4 round a sliver's far end
    "open-hidden-follower-n10": frozenset({"OVL", "CON"}),
    # `covproof check --seed 3`: links 5-6 at 3.78 m, robot 5 across a triangle's near face
    "open-hidden-middle-n10": frozenset({"OVL", "CON"}),
    # `covproof check --seed 2`: 0.16 m^2 unsensed under a slanted back face
    "open-back-face-pocket-n10": frozenset({"COV"}),
    # the deep test's shrunk failure (hypothesis seed 1): a nested split's made
    # leader stays behind the first obstacle, the run ends stuck
    "open-three-triangles-stuck-n11": frozenset({"COV", "CON", "STK"}),
    # nested middle robot 3 held by the rear rule at the back of the first
    # obstacle, its nested partner gone on: stuck (mechanism G)
    "open-nested-held-at-back-n12": frozenset({"COV", "CON", "STK"}),
    # middle robot 9 beside a sliver, its neighbour hidden by the tip, its
    # contour step backwards refused by the rear rule, its partner in place
    "open-held-at-sliver-n14": frozenset({"COV", "CON", "STK", "FRM"}),  # FRM: none judged
    # made leader 7 pinned against the second obstacle, 3.5 m from the first
    # one whose edge it is to follow (§2.3)
    "open-made-leader-pinned-n14": frozenset({"COV", "CON", "STK"}),
    # `covproof check --seed 3`: one triangle straddling the strip boundary
    # with its inner face 1.4 m inside; the leader projects twice, the run
    # ends stuck at 217 s with the split never rejoined (links 8-9 at 16.1 m)
    "open-straddling-dead-end-n10": frozenset({"COV", "OVL", "CON", "STK"}),
    # `covproof check --seed 1`: links 2-3 at 3.60 m at 46.7 s (robot 3 wall-following, condition 1)
    "open-check-seed1-n10": frozenset({"OVL", "CON"}),
}


@pytest.mark.parametrize("name", sorted(F2_LAYOUTS))
def test_f2_layouts_keep_the_promises(name: str) -> None:
    """A wall-follower behind its place, carried backwards by the contour with
    the obstacle in its way, waited for its place; its chain and its leader
    waited for it: the run ended stuck (docs/findings.md F2)."""
    layout = load_layout(DATA / f"{name}.geojson")
    found = broken(Params(N=F2_LAYOUTS[name]), layout)
    if name in F2_OPEN:
        # Pinned exactly: more, fewer or other broken promises fail the test.
        assert set(found) == F2_OPEN[name], found
        pytest.xfail(f"docs/findings.md F2 (open): {found}")
    assert found == {}


def test_a_follower_turned_back_at_the_same_spot_goes_round_the_sliver() -> None:
    """Robot 2 (N = 10, second strip), its neighbour hidden behind a 0.6 m
    sliver, shuttled between a step towards that neighbour (clear by 2 cm) and
    the contour step back (the next step that way was blocked) from t = 115 s;
    its chain waited behind it and the run ended stuck at 270.7 s (found by
    the deep profile, docs/findings.md F2). Turned back at the same spot
    twice, it now needs half the wall clearance to spare and goes round."""
    layout = load_layout(DATA / "chatter-stuck-n10.geojson")
    trace = simulate(Params(), layout)
    assert trace.events[-1].kind == "finish"
    assert broken_in(trace) == {}


def test_a_middle_robot_sent_to_an_obstacle_that_never_hid_its_partner_meets_it() -> None:
    """A 0.4 m triangle on the right leader's boundary (found by `covproof check
    --seed 3`): robot 4 was sent to it (middle_approach), but the obstacle never
    hid robot 5 from it, so the "met after losing sight" rule never fired; the
    pair never rejoined and the run ended stuck at 195 s with 57 % sensed
    (docs/findings.md). Now they meet once both are past it."""
    layout = load_layout(DATA / "never-hidden-approach-n10.geojson")
    trace = simulate(Params(), layout)
    assert any(
        e.kind == "wall_follow_on" and e.data.get("reason") == "approach" for e in trace.events
    )
    assert broken_in(trace) == {}


def test_a_middle_robot_cut_off_behind_an_obstacle_catches_up() -> None:
    """Robot 6 (N = 13), following the edge until it meets its partner, lost
    range to the neighbour it follows; the range limit refused every step along
    the edge (each led farther from it) and nobody waited for it: the run ended
    stuck at 187 s (docs/findings.md F2). It now catches up and the run ends."""
    layout = load_layout(DATA / "isolated-middle-n13.geojson")
    found = broken(Params(N=13), layout)
    assert "STK" not in found, found


def sparse_layouts(n: int):
    """Layouts inside the paper's preconditions, "sparsely spread" as
    docs/findings.md reads it: convex, diameter <= (N/2 - 3) d, one to three
    obstacles, every two (and each and the field's long edges) at least s_r
    apart, so that no robot senses two obstacles at once, and no more in one
    split window than N nests splits (the generator's default, PRM's
    reading: docs/interpretation.md §14; since issue 10's s5-gen)."""
    p = Params(N=n)
    return layouts(p, max_obstacles=3, min_gap=p.s_r, strips=(1, 2), length=(30, 45)).filter(
        lambda layout: len(layout.obstacles) > 0
    )


DEEP = current_profile().name == "deep"


@pytest.mark.xfail(
    DEEP,
    # Of 50 examples drawn without shrinking, hypothesis seeds 1, 2, 3 break
    # a promise in 0, 19 and 14 (docs/findings.md, "Nested splits in the
    # split-window distribution"): some seeds' 50 all pass, so an XPASS is no
    # signal here.
    strict=False,
    raises=AssertionError,  # a broken promise, not a crash
    reason="docs/findings.md F2 (open): some generated layouts still break promises "
    "(a nested split whose made leader stays at the first obstacle ends stuck; a hidden "
    "neighbour moving out of range)",
)
@settings(
    max_examples=50 if DEEP else 4,
    derandomize=not DEEP,
    # Shrinking a failing run costs minutes; the default suite only needs the verdict.
    phases=list(Phase) if DEEP else [Phase.explicit, Phase.generate],
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(st.integers(8, 14).flatmap(lambda n: st.tuples(st.just(n), sparse_layouts(n))))
def test_generated_sparse_layouts_keep_the_promises(case) -> None:
    n, layout = case
    trace = simulate(Params(N=n), layout)
    found = broken_in(trace)
    if any(e.kind == "boundary_projection" for e in trace.events):
        assert set(found) <= F1_PROMISES, found  # F1: the band beside a dead end
    else:
        assert found == {}


def test_a_rejoin_with_its_nested_split_still_open_is_judged_once_that_rejoins() -> None:
    """N = 13 (deep sample, hypothesis seed 3): the top-level pair meets at
    27.6 s while the left half's nested split stays open until 42.8 s; FRM
    judged the whole formation from 27.6 s and found it 0.49 m off, the half
    still going round its obstacle. It is judged from 42.8 s now, and holds."""
    layout = load_layout(DATA / "nested-frm-n13.geojson")
    trace = simulate(Params(N=13), layout)
    (frm,) = check_all(trace, ("FRM",))
    assert frm.verdict == "holds", frm.message
    top = frm.details["rejoins"][0]
    assert top["t_rejoin"] == pytest.approx(27.6) and top["t_nested"] == pytest.approx(42.8)
    assert top["restored"] is True
