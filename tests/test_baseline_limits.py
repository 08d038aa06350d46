"""The baseline model's own limits (issue 13): no contacts of its own, a leader on every obstacle side, a sound PHY band.

A COL or PHY violation on a baseline trace must be Rekleitis et al.'s, not
this model's: the baseline's robots keep apart at splits, merges, closed
cells and transitions; a side of one coverer still follows the obstacle's
side; and the PHY band is the one the model's clearance actually reaches into.
"""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from shapely.geometry import Point
from tracekit import make_trace

from covproof.baseline import centre_gap, physical_band, simulate_baseline
from covproof.layout import load_layout, make_layout
from covproof.model import SCENARIOS, regular_polygon
from covproof.params import Params
from covproof.properties import check_col, check_phy, physical_free_space

REF = Params()
LAYOUTS = sorted((Path(__file__).parent / "data" / "fingerprint_layouts").glob("*.geojson"))


def layout_of(name: str, params: Params):
    if name in SCENARIOS:
        return SCENARIOS[name](params)
    return load_layout(next(p for p in LAYOUTS if p.stem == name))


@pytest.mark.parametrize("name", [*SCENARIOS, *(p.stem for p in LAYOUTS)])
def test_the_baseline_never_brings_two_robots_or_a_robot_and_an_obstacle_into_contact(name):
    trace = simulate_baseline(REF, layout_of(name, REF))
    col = check_col(trace)
    assert col.verdict == "holds", col.message


def one_obstacle(params: Params, sides: int = 5, radius: float = 2.5):
    return make_layout(
        (0.0, 0.0, params.width, 20.0),
        [regular_polygon(params.width / 2, 10.0, radius, sides, 0.3)],
        name="one",
    )


@pytest.mark.parametrize("n", [4, 5])
def test_a_side_of_one_coverer_still_gets_its_extra_leader_and_the_obstacles_foot_is_covered(n):
    p = REF.with_(N=n)
    trace = simulate_baseline(p, one_obstacle(p))
    (split,) = trace.events_of("split")
    made = trace.events_of("made_leader")
    # §3: "the splitting procedure includes the creation of two extra leader robots".
    assert len(made) == 2 and {e.robots[0] for e in made} == set(split.robots)
    phy = check_phy(trace)
    assert phy.verdict == "holds", phy.message
    assert check_col(trace).verdict == "holds"


def test_the_figure4_field_is_covered_physically_with_four_robots():
    p = REF.with_(N=4)
    trace = simulate_baseline(p, SCENARIOS["figure4"](p))
    phy = check_phy(trace)
    assert phy.verdict == "holds", phy.message


def test_the_phy_band_is_the_gap_the_baseline_keeps_and_a_few_millimetres():
    # The model's footprints reach past the band's edge (decided, positive margin),
    # and the band is no wider than the gap a robot keeps and 1 cm (sound).
    assert centre_gap(REF) < physical_band(REF) <= centre_gap(REF) + 0.01 + 1e-12


def beside_wall(gap: float) -> np.ndarray:
    """Two robots driving up beside a wall at x = 1, their discs ``gap`` from it, and back down the far side."""
    r = REF.robot_radius
    ys = np.linspace(0.0, 1.0, 11)
    near = np.column_stack([np.full(11, 1.0 - r - gap), ys])
    return np.stack([near, near], axis=1)


def test_phy_at_an_obstacles_foot_holds_when_the_footprint_reaches_into_the_band_and_fails_beyond_it():
    # A wall x >= 1 (an obstacle filling the right of a narrow field): the only free
    # space is a strip 0.28 m wide, which one robot beside the wall covers when
    # its disc keeps the model's gap, and does not when it keeps more than the band.
    field = (1.0 - 0.28, 0.0, 1.5, 1.0)
    wall = [(1.0, 0.0), (1.5, 0.0), (1.5, 1.0), (1.0, 1.0)]
    p = REF.with_(N=2)
    ok = make_trace(beside_wall(centre_gap(p)), params=p, field=field, obstacles=[wall])
    ok = replace(ok, algorithm="rekleitis2004")
    v = check_phy(ok)
    assert v.verdict == "holds" and v.margin > 0, v.message
    far = make_trace(beside_wall(physical_band(p) + 0.02), params=p, field=field, obstacles=[wall])
    far = replace(far, algorithm="rekleitis2004")
    v = check_phy(far)
    assert v.verdict == "violated", v.message
    assert physical_free_space(far).distance(Point(1.0, 0.5)) == pytest.approx(
        physical_band(p), abs=1e-3
    )


def paths_min_distance(engine, a: int, b: int) -> float:
    """Closest approach of robots ``a`` and ``b`` over the engine's recorded paths (exact, via the trace samples)."""
    _, pos = engine.samples()
    r0, r1 = pos[:-1, a] - pos[:-1, b], pos[1:, a] - pos[1:, b]
    d = r1 - r0
    dd = np.maximum((d**2).sum(-1), 1e-18)
    u = np.clip(-(r0 * d).sum(-1) / dd, 0.0, 1.0)
    return float(np.hypot(*(r0 + u[:, None] * d).T).min())


@pytest.mark.parametrize("in_turn", [False, True])
def test_the_separation_rule_sequences_two_robots_whose_ways_cross(in_turn):
    from covproof.baseline import BaselineEngine

    engine = BaselineEngine(REF, make_layout((0.0, 0.0, REF.width, 12.0), [], name="free"))
    engine.enter_strip(engine.strips[0])
    engine.place_start(0.0)
    slots = np.array([1, 2])
    here = engine.position(slots)
    there = here[::-1] + [0.0, 0.5]  # they swap lanes, half a metre on
    if in_turn:
        engine.move_in_turn(0.0, slots, here, there)
    else:  # both straight at once: their ways cross, and so do they
        engine.put(engine.move(0.0, slots, here, there), slots, there)
    robots = [int(engine.slot_robot[s]) for s in slots]
    closest = paths_min_distance(engine, *robots)
    if in_turn:
        assert closest >= REF.robot_diameter
    else:
        assert closest < REF.robot_diameter


def straddling_triangle(params: Params, apex_in: float):
    """Two strips; a triangle over their boundary whose far side comes back ``apex_in`` into strip 0 below its top."""
    w = params.width
    tri = [(w - 1.0, 18.0), (w + 2.0, 21.0), (w - apex_in, 24.0)]
    return make_layout((0.0, 0.0, 2 * w, 35.0), [tri], name="straddling")


@pytest.mark.parametrize("apex_in", [1.2, 2.0])
def test_the_cup_behind_a_boundary_obstacle_is_swept_and_covered_physically(apex_in):
    # Strip 0 takes the triangle as its right boundary's bound; above where its
    # far side comes back inside, the space between that side and the boundary
    # is open only at the top. Before the cup sweep nobody entered it (PHY
    # 0.35-0.43 m² on such fields, Figure 6's among them).
    trace = simulate_baseline(REF, straddling_triangle(REF, apex_in))
    (cup,) = [e for e in trace.events_of("cup_swept") if e.data["obstacle"] == 0]
    assert cup.data["until"] > cup.t
    phy = check_phy(trace)
    assert phy.verdict == "holds", phy.message
    assert check_col(trace).verdict == "holds"


@pytest.mark.parametrize("name", ["default", "figure6-passable", "figure6-dead-end", "generated-3"])
def test_the_baseline_covers_named_fields_physically(name):
    # default: 0.28 m² in the cups beside the obstacle on x = 39.6 and slivers at
    # hexagon vertices; figure 6: 0.40 and 0.43 m² cups; generated-3: a 3 cm band
    # under an extra leader held by a second obstacle. All the model's, not Rekleitis et al.'s.
    trace = simulate_baseline(REF, layout_of(name, REF))
    phy = check_phy(trace)
    assert phy.verdict == "holds", phy.message


def test_a_boundary_leader_turns_onto_the_obstacle_exactly_where_its_side_crosses_the_boundary():
    from covproof.baseline import BaselineEngine

    layout = SCENARIOS["default"](REF)
    engine = BaselineEngine(REF, layout)
    engine.enter_strip(engine.strips[2])
    pl = engine.first_platoon(0.0)
    pl = replace(pl, right=((-1, False), (4, False)))
    ob = engine.obs[4]
    path = engine.leader_path(pl, "right", np.array([engine.width, 45.0]), 49.0)
    # where the obstacle's near (left) side crosses x = W, the path has a vertex on it
    near = ob.left
    i = int(np.nonzero(near.xs < engine.width)[0][0])
    yc = near.ys[i - 1] + (near.ys[i] - near.ys[i - 1]) * (near.xs[i - 1] - engine.width) / (
        near.xs[i - 1] - near.xs[i]
    )
    assert np.min(np.hypot(path[:, 0] - engine.width, path[:, 1] - yc)) < 1e-9


def phy_beside_wall(gap: float):
    """PHY of one robot driving beside a wall with its disc ``gap`` from it (the only free space: 0.28 m wide)."""
    field = (1.0 - 0.28, 0.0, 1.5, 1.0)
    wall = [(1.0, 0.0), (1.5, 0.0), (1.5, 1.0), (1.0, 1.0)]
    p = REF.with_(N=2)
    trace = make_trace(beside_wall(gap), params=p, field=field, obstacles=[wall])
    return check_phy(replace(trace, algorithm="rekleitis2004"))


def test_the_phy_slack_is_the_smallest_centimetre_the_global_pass_decides():
    from covproof.properties.physical import decided_slack

    slack = physical_band(REF) - centre_gap(REF)
    assert decided_slack(REF) == pytest.approx(0.009, abs=1e-4)
    assert decided_slack(REF) < slack <= decided_slack(REF) + 0.001 + 1e-12


def test_the_phy_slack_is_exactly_what_separates_holds_from_violated():
    slack = physical_band(REF) - centre_gap(REF)
    # The model's own gap: decided in the global pass, margin its 5 % of r.
    at_gap = phy_beside_wall(centre_gap(REF))
    assert at_gap.verdict == "holds" and at_gap.margin == pytest.approx(0.05 * REF.robot_radius)
    # A robot that keeps up to the slack more than the model's gap still holds (the
    # zone the band hides), one that keeps a millimetre more than that does not.
    inside = phy_beside_wall(centre_gap(REF) + slack - 0.003)
    assert inside.verdict == "holds", inside.message
    beyond = phy_beside_wall(centre_gap(REF) + slack + 0.001)
    assert beyond.verdict == "violated", beyond.message
    assert beyond.witness["distance"] == pytest.approx(REF.robot_radius + 0.001, abs=2e-4)


@pytest.mark.slow
@pytest.mark.skipif(not os.environ.get("COVPROOF_SLOW"), reason="heavy: set COVPROOF_SLOW=1 to run")
@pytest.mark.parametrize("name", ["default", "benchmark", "figure6-passable", "nested"])
def test_the_band_hides_no_hole_a_quarter_of_the_slack_would_show(name, monkeypatch):
    # The band's 1 cm beyond the gap is never asked for; with a 2.5 mm slack PHY
    # still holds on these fields, so no hole of the model hides in the zone
    # (before issue 13's cap passes, the benchmark hid two 4.25 cm from obstacles).
    import covproof.properties.physical as physical

    monkeypatch.setattr(physical, "physical_band", lambda p: centre_gap(p) + 0.0025)
    phy = check_phy(simulate_baseline(REF, layout_of(name, REF)))
    assert phy.verdict == "holds", phy.message


def test_a_lone_coverer_leader_goes_on_tracing_its_obstacle_after_a_merge_at_another():
    # Generated field (hypothesis seed 1, N = 10): a small obstacle splits a
    # sub-platoon into one coverer per side; the right one's platoon then merges
    # past the first obstacle. The merge reset its tracing, and the small
    # obstacle's right face was followed only by the pass ends (4.9e-3 m² bare).
    first = [(4.6228166761439535, 8.32260195915944), (5.721500482466222, 9.408512617243131)]
    first.append((5.5452520940499, 9.561723003854924))
    small = [
        (1.5069466190850456, 9.580712515210879),
        (1.5963952385708895, 10.040885769809778),
        (1.1930533809149546, 10.11928748478912),
        (1.1036047614291107, 9.659114230190221),
    ]
    trace = simulate_baseline(REF, make_layout((0.0, 0.0, 13.2, 50.0), [first, small], name="g"))
    assert len([e for e in trace.events_of("made_leader") if e.data.get("also_coverer")]) == 2
    phy = check_phy(trace)
    assert phy.verdict == "holds", phy.message
    assert check_col(trace).verdict == "holds"
