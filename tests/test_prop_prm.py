"""PRM: the paper's preconditions, itemised with holds / boundary / violated."""

from __future__ import annotations

import pytest
from tracekit import event, make_trace, straight

from covproof.model.scenarios import regular_polygon
from covproof.params import Params
from covproof.properties import check_prm
from covproof.properties.preconditions import obstacle_diameter


def still_trace(params: Params, obstacles=(), field=(0.0, 0.0, 40.0, 40.0), events=None):
    import numpy as np

    n = params.N
    pos = np.stack([straight((1.0 + i, 1.0), (1.0 + i, 2.0), 2) for i in range(n)], axis=1)
    return make_trace(pos, params=params, field=field, obstacles=list(obstacles), events=events)


def items_by_name(v):
    return {it["name"]: it for it in v.details["items"]}


def test_reference_setting_holds_with_d_equal_s_r_as_boundary() -> None:
    v = check_prm(still_trace(Params()))
    assert v.verdict == "holds"
    assert v.margin == 0.0
    assert "d = s_r = 3.3: boundary case of d < s_r (§2.1); §3 uses it" in v.message
    items = items_by_name(v)
    assert items["d < s_r"]["status"] == "boundary"
    assert items["s_t < s_r"]["status"] == "holds"
    assert items["s_t < s_r"]["margin"] == pytest.approx(1.6)
    assert items["d < 2 s_t"]["margin"] == pytest.approx(0.1)
    # W = (N/2 - 1) d exactly is allowed by the closed bound, not a boundary case.
    assert items["strip width <= (N/2 - 1) d"]["status"] == "holds"


def test_d_inside_s_r_has_a_positive_margin() -> None:
    v = check_prm(still_trace(Params(d=3.0)))
    assert v.verdict == "holds"
    assert items_by_name(v)["d < s_r"]["margin"] == pytest.approx(0.3)
    assert "boundary" not in v.message or "d < s_r" not in v.message


def test_sensor_ranges_outside_1_are_violated() -> None:
    v = check_prm(still_trace(Params(s_t=3.5)))
    assert v.verdict == "violated"
    assert v.witness["item"] == "s_t < s_r"
    assert v.witness["value"] == pytest.approx(3.5)
    assert v.witness["bound"] == pytest.approx(3.3)
    v = check_prm(still_trace(Params(s_t=1.6)))
    assert v.verdict == "violated"
    assert v.witness["item"] == "s_t > s_r / 2"


def test_d_beyond_s_r_is_violated() -> None:
    v = check_prm(still_trace(Params(d=3.4, s_t=1.8)))
    assert v.verdict == "violated"
    assert items_by_name(v)["d < s_r"]["status"] == "violated"


def test_obstacle_diameter_is_the_largest_vertex_distance() -> None:
    square = [(10.0, 10.0), (14.0, 10.0), (14.0, 14.0), (10.0, 14.0)]
    from shapely.geometry import Polygon

    assert obstacle_diameter(Polygon(square)) == pytest.approx(4.0 * 2**0.5)
    # (N/2 - 3) d = 6.6: a 6.6 m octagon is at the (closed) bound, a 7 m one beyond.
    ok = check_prm(still_trace(Params(), [regular_polygon(20, 20, 3.3, 8)]))
    assert (
        items_by_name(ok)[next(n for n in items_by_name(ok) if n.startswith("obstacle diameter"))][
            "status"
        ]
        == "holds"
    )
    big = check_prm(still_trace(Params(), [regular_polygon(20, 20, 3.5, 8)]))
    assert big.verdict == "violated"
    assert big.witness["value"] == pytest.approx(7.0)
    assert big.witness["bound"] == pytest.approx(6.6)


def test_too_few_robots_for_subgroups_of_three() -> None:
    v = check_prm(still_trace(Params(N=4)))
    assert v.verdict == "violated"
    assert items_by_name(v)["subgroup size N/2 >= 3"]["status"] == "violated"


def test_splits_into_small_subgroups_are_violated() -> None:
    p = Params(N=10)
    events = [
        event(0, "start", range(10), strip=0),
        event(1, "split", (4, 5), group=[0, 9]),
        event(1.5, "split", (1, 2), group=[0, 4]),
        event(2, "finish", range(10)),
    ]
    v = check_prm(still_trace(p, events=events))
    assert v.verdict == "violated"
    it = items_by_name(v)["every subgroup formed has >= 3 robots"]
    assert it["value"] == 2.0


def test_touching_obstacles_are_not_disjoint() -> None:
    # The layout loader refuses touching obstacles, so build the trace's layout directly.
    from shapely.geometry import Polygon, box

    from covproof.layout import Layout

    a = Polygon([(10, 10), (12, 10), (12, 12), (10, 12)])
    b = Polygon([(12, 10), (14, 10), (14, 12), (12, 12)])
    layout = Layout(box(0, 0, 40, 40), (a, b))
    trace = still_trace(Params())
    trace = make_trace(trace.positions, trace.times, params=trace.params, layout=layout)
    v = check_prm(trace)
    assert v.verdict == "violated"
    assert items_by_name(v)["obstacles disjoint (closest: 0 and 1)"]["status"] == "violated"


# Every parameter item on both sides of its bound (relative 1e-6, far beyond
# the 1e-9 rounding band) and at it (within 1e-10): a strict bound is a
# boundary case there, a closed one holds; the item's margin is signed.
BASE = Params(s_t=2.0, s_r=3.3, d=3.0, d_o=2.5, gamma=0.5)
ITEMS = [
    # (item, parameter, bound as a function of the parameters, strict, upper)
    ("s_t > s_r / 2", "s_t", lambda p: p.s_r / 2.0, True, False),
    ("s_t < s_r", "s_t", lambda p: p.s_r, True, True),
    ("d < s_r", "d", lambda p: p.s_r, True, True),
    ("d < 2 s_t", "d", lambda p: 2.0 * p.s_t, True, True),
    ("d_o < s_r", "d_o", lambda p: p.s_r, True, True),
    ("gamma < pi/4", "gamma", lambda p: 0.7853981633974483, True, True),
    ("strip width <= (N/2 - 1) d", "strip_width", lambda p: (p.N / 2 - 1) * p.d, False, True),
]


@pytest.mark.parametrize(("name", "key", "bound", "strict", "upper"), ITEMS)
@pytest.mark.parametrize("rel", [-1e-6, -1e-10, 0.0, 1e-10, 1e-6])
def test_parameter_items_at_and_beside_their_bounds(name, key, bound, strict, upper, rel):
    # For d < s_r, s_t = 3 keeps d < 2 s_t out of the way.
    base = BASE.with_(s_t=3.0) if name == "d < s_r" else BASE
    b = bound(base)
    p = base.with_(**{key: b * (1.0 + rel)})
    it = items_by_name(check_prm(still_trace(p)))[name]
    inside = rel < 0 if upper else rel > 0
    if abs(rel) < 1e-9:
        assert it["status"] == ("boundary" if strict else "holds")
        assert it["margin"] == 0.0
    else:
        assert it["status"] == ("holds" if inside else "violated")
        assert it["margin"] == pytest.approx(-rel * b if upper else rel * b, rel=1e-6)
    assert it["value"] == pytest.approx(b * (1.0 + rel), rel=1e-12)


@pytest.mark.parametrize(
    ("gamma", "status"), [(0.0, "boundary"), (1e-6, "holds"), (-1e-6, "violated")]
)
def test_gamma_must_be_positive(gamma: float, status: str) -> None:
    p = Params(gamma=gamma)  # built directly: a file would be refused
    assert items_by_name(check_prm(still_trace(p)))["gamma > 0"]["status"] == status


@pytest.mark.parametrize(("n", "status"), [(5, "violated"), (6, "holds"), (7, "holds")])
def test_subgroups_of_three_need_six_robots(n: int, status: str) -> None:
    v = check_prm(still_trace(Params(N=n, d=3.0)))
    it = items_by_name(v)["subgroup size N/2 >= 3"]
    assert it["status"] == status
    assert it["margin"] == float(n // 2 - 3)
    assert (v.verdict == "violated") is (status == "violated")


def test_prm_margin_is_the_smallest_finite_item_margin() -> None:
    v = check_prm(still_trace(BASE.with_(strip_width=11.5)))
    finite = [it["margin"] for it in v.details["items"] if it["margin"] is not None]
    assert v.verdict == "holds"
    assert v.margin == pytest.approx(min(finite))
    assert v.margin == pytest.approx(0.7853981633974483 - 0.5)  # gamma < pi/4


# Mutation round four (issue 17): items that decide PRM or whether a run is
# inside the preconditions (a run outside them is no counterexample).


def test_an_item_beyond_its_bound_by_more_than_a_billionth_is_violated() -> None:
    from covproof.properties.preconditions import _item

    # The band is 1e-9 of max(1, |value|, |bound|): 1e-9 here, not 2e-9.
    assert _item("x <= 1", 1.0 + 1.5e-9, 1.0, False, "§")["status"] == "violated"
    assert _item("x <= 1", 1.0 + 0.5e-9, 1.0, False, "§")["status"] == "holds"
    assert _item("x < 1", 1.0 + 0.5e-9, 1.0, True, "§")["status"] == "boundary"


def test_the_largest_obstacle_decides_the_diameter_item_and_the_layout_is_outside() -> None:
    from covproof.properties.preconditions import DIAMETER, layout_outside, verdict_outside

    small = regular_polygon(10, 20, 1.0, 8)
    big = regular_polygon(30, 20, 3.5, 8)  # 7 m > (N/2 - 3) d = 6.6 m
    for obstacles in ([small, big], [big, small]):
        v = check_prm(still_trace(Params(), obstacles, field=(0.0, 0.0, 60.0, 40.0)))
        assert v.verdict == "violated"
        assert v.witness["value"] == pytest.approx(7.0)
        assert verdict_outside(v) == (DIAMETER,)
        layout = still_trace(Params(), obstacles, field=(0.0, 0.0, 60.0, 40.0)).layout
        assert layout_outside(Params(), layout) == (DIAMETER,)
    ok = check_prm(still_trace(Params(), [small], field=(0.0, 0.0, 60.0, 40.0)))
    assert verdict_outside(ok) == ()


@pytest.mark.parametrize("scale", [1.0, 0.1])
def test_a_non_convex_obstacle_is_outside_the_preconditions(scale: float) -> None:
    # A notched square, 4 m and 0.4 m wide (hull area below 1 m^2 too).
    from shapely.geometry import Polygon, box

    from covproof.layout import Layout
    from covproof.properties.preconditions import CONVEX, verdict_outside

    notch = [(0, 0), (4, 0), (4, 4), (2, 1), (0, 4)]
    poly = Polygon([(20 + scale * x, 20 + scale * y) for x, y in notch])
    trace = still_trace(Params())
    layout = Layout(box(0, 0, 40, 40), (poly,))  # the loader refuses it
    v = check_prm(make_trace(trace.positions, trace.times, params=trace.params, layout=layout))
    assert v.verdict == "violated"
    assert CONVEX in verdict_outside(v)
    item = next(it for it in v.details["items"] if it["key"] == CONVEX)
    assert item["status"] == "violated"
    assert item["value"] == pytest.approx(6.0 / 16.0, rel=1e-9)  # notch 6 of hull 16


@pytest.mark.parametrize(
    "splits",
    [
        [((1, 2), [0, 9]), ((5, 6), [2, 9])],  # 2 + 8, then 4 + 4
        [((4, 5), [3, 9])],  # 2 + 5
        [((4, 5), [0, 6])],  # 5 + 2
        [((4, 5), None), ((1, 2), [0, 9])],  # a split without group first
    ],
)
def test_a_subgroup_of_two_is_found_in_any_split(splits) -> None:
    from covproof.properties.preconditions import SUBGROUP, verdict_outside

    events = [event(0, "start", range(10), strip=0)]
    for k, (robots, group) in enumerate(splits):
        extra = {} if group is None else {"group": group}
        events.append(event(1 + k, "split", robots, **extra))
    events.append(event(5, "finish", range(10)))
    v = check_prm(still_trace(Params(), events=events))
    assert items_by_name(v)[SUBGROUP]["value"] == 2.0
    assert SUBGROUP in verdict_outside(v)


def test_subgroups_of_three_are_inside() -> None:
    from covproof.properties.preconditions import SUBGROUP

    events = [
        event(0, "start", range(10), strip=0),
        event(1, "split", (2, 3), group=[0, 9]),  # 3 + 7
        event(5, "finish", range(10)),
    ]
    v = check_prm(still_trace(Params(), events=events))
    assert items_by_name(v)[SUBGROUP]["status"] == "holds"
    assert v.verdict == "holds"


def test_a_refused_split_puts_the_run_outside() -> None:
    from covproof.properties.preconditions import REFUSED, verdict_outside

    events = [
        event(0, "start", range(10), strip=0),
        event(1, "split_refused", (4,), size=2),
        event(2, "split_refused", (4,), size=2),
        event(5, "finish", range(10)),
    ]
    v = check_prm(still_trace(Params(), events=events))
    assert v.verdict == "violated"
    assert verdict_outside(v) == (REFUSED,)
    item = items_by_name(v)[REFUSED]
    assert item["status"] == "violated" and item["margin"] == -2.0
    assert v.margin == -2.0


def test_touching_obstacles_put_the_layout_outside() -> None:
    from shapely.geometry import Polygon, box

    from covproof.layout import Layout
    from covproof.properties.preconditions import DISJOINT, SPACING, verdict_outside

    a = Polygon([(10, 10), (12, 10), (12, 12), (10, 12)])
    b = Polygon([(12, 10), (14, 10), (14, 12), (12, 12)])
    trace = still_trace(Params())
    layout = Layout(box(0, 0, 40, 40), (a, b))
    v = check_prm(make_trace(trace.positions, trace.times, params=trace.params, layout=layout))
    assert DISJOINT in verdict_outside(v) and SPACING in verdict_outside(v)


def test_the_diameter_reads_every_vertex_including_the_last() -> None:
    # Round four (obstacle_diameter 4): `coords[:-2]` dropped the last vertex,
    # here the far end of the only long chord.
    from shapely.geometry import Polygon

    assert obstacle_diameter(Polygon([(0, 0), (1, 0), (0.5, 7)])) == pytest.approx(
        (0.5**2 + 7**2) ** 0.5
    )
