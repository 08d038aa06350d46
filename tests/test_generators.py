"""covproof.generators: layouts valid by construction, meaningful shrinking."""

from __future__ import annotations

import math
import random
import subprocess
import sys

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, Phase, find, given, settings
from hypothesis import strategies as st

from covproof.generators import (
    FIGURE_SCENARIOS,
    KINDS,
    LayoutOptions,
    ShapeSpec,
    bounded_integers,
    centred_integers,
    convex_obstacles,
    layouts,
    make_shape,
    obstacle_gap,
    outside_options,
    paper_max_diameter,
    parameter_sets,
    place_obstacles,
    scenario_layouts,
    shape_specs,
)
from covproof.layout import Layout, validate_layout
from covproof.params import Params
from covproof.spacing import box_gaps, max_cluster, split_window, window_clusters

P = Params()
FAST = settings(
    max_examples=60,
    deadline=None,
    database=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
# No explain phase: it re-runs the strategy thousands of times to annotate a report we do not print.
FIND = settings(
    max_examples=400,
    database=None,
    deadline=None,
    derandomize=True,
    phases=(Phase.generate, Phase.shrink),
)


def diameter(polygon: shapely.Polygon) -> float:
    xy = np.asarray(polygon.exterior.coords)
    return float(np.max(np.linalg.norm(xy[:, None, :] - xy[None, :, :], axis=-1)))


def assert_valid(layout: Layout, params: Params, options: LayoutOptions) -> None:
    # validate_layout raises on any rule of the model's world (convex, inside, disjoint).
    validate_layout(layout.field, list(layout.obstacles))
    bound = paper_max_diameter(params) if options.max_diameter is None else options.max_diameter
    x0, y0, x1, y1 = layout.bounds
    end = params.d + params.robot_diameter if options.end_margin is None else options.end_margin
    for i, ob in enumerate(layout.obstacles):
        assert diameter(ob) <= bound + 1e-9
        bx0, by0, bx1, by1 = ob.bounds
        assert bx0 >= x0 + options.min_gap - 1e-9 and bx1 <= x1 - options.min_gap + 1e-9
        assert by0 >= y0 + end - 1e-9 and by1 <= y1 - end + 1e-9
        assert math.isclose(ob.convex_hull.area, ob.area, rel_tol=1e-9)
        for other in layout.obstacles[i + 1 :]:
            assert ob.distance(other) >= obstacle_gap(params, options) - 1e-9
    cap = max_cluster(params, options.sparse)
    if cap is not None and layout.obstacles:
        # Split window: no more obstacles within reach of one split than splits can nest.
        assert len(window_clusters(params, layout.obstacles)[0]) <= cap


@FAST
@given(layouts(P, max_obstacles=6))
def test_default_layouts_are_valid(layout: Layout) -> None:
    assert_valid(layout, P, LayoutOptions(max_obstacles=6))
    assert len(layout.obstacles) <= 6
    width = layout.bounds[2] - layout.bounds[0]
    assert round(width / P.width) in (1, 2) and math.isclose(
        width / P.width, round(width / P.width)
    )


@FAST
@given(st.data())
def test_custom_field_and_bounds_are_respected(data: st.DataObject) -> None:
    field = (5.0, -3.0, 25.0, 27.0)
    opts = LayoutOptions(
        field=field, max_obstacles=5, max_diameter=2.0, min_gap=0.5, end_margin=1.0
    )
    layout = data.draw(
        layouts(P, field=field, max_obstacles=5, max_diameter=2.0, min_gap=0.5, end_margin=1.0)
    )
    assert layout.bounds == field
    assert_valid(layout, P, opts)


@FAST
@given(shape_specs(), st.floats(0.05, 5.0))
def test_every_shape_is_convex_and_inside_its_disc(spec: ShapeSpec, radius: float) -> None:
    poly = make_shape(spec, (3.0, -2.0), radius)
    assert poly.is_valid and poly.area > 0
    assert math.isclose(poly.convex_hull.area, poly.area, rel_tol=1e-9)
    xy = np.asarray(poly.exterior.coords)
    assert np.all(np.hypot(xy[:, 0] - 3.0, xy[:, 1] + 2.0) <= radius * (1 + 1e-12))


def test_every_kind_is_drawn() -> None:
    for kind in KINDS:
        found = find(shape_specs(), lambda s, k=kind: s.kind == k, settings=FIND)
        assert found.kind == kind


def test_minimal_layout_with_an_obstacle_is_one_small_triangle() -> None:
    layout = find(layouts(P), lambda lay: len(lay.obstacles) >= 1, settings=FIND)
    assert len(layout.obstacles) == 1
    ob = layout.obstacles[0]
    assert len(ob.exterior.coords) - 1 == 3  # fewest vertices
    assert diameter(ob) <= 2 * 0.25 + 1e-9  # the smallest radius
    assert layout.bounds == (0.0, 0.0, P.width, 30.0)  # one strip, shortest field


def test_shrinking_removes_obstacles_down_to_what_is_needed() -> None:
    layout = find(layouts(P), lambda lay: len(lay.obstacles) >= 2, settings=FIND)
    assert len(layout.obstacles) == 2
    assert all(len(ob.exterior.coords) == 4 for ob in layout.obstacles)


def test_shrinking_a_large_obstacle_keeps_one_just_big_enough() -> None:
    layout = find(
        layouts(P), lambda lay: any(ob.area > 10.0 for ob in lay.obstacles), settings=FIND
    )
    assert len(layout.obstacles) == 1
    ob = layout.obstacles[0]
    # Fewer vertices and a smaller radius pull against each other here (a
    # triangle needs a larger radius for the same area): either way the area
    # ends just above the threshold, far below the largest obstacle allowed.
    assert 10.0 < ob.area < 11.0 < math.pi * (paper_max_diameter(P) / 2) ** 2
    assert len(ob.exterior.coords) - 1 <= 10


def test_some_layouts_straddle_a_strip_boundary() -> None:
    def straddles(lay: Layout) -> bool:
        return any(ob.bounds[0] < P.width < ob.bounds[2] for ob in lay.obstacles)

    layout = find(layouts(P, strips=(2, 2)), straddles, settings=FIND)
    assert straddles(layout)


@FAST
@given(st.integers(8, 14).flatmap(lambda n: st.tuples(st.just(n), layouts(Params(N=n)))))
def test_layouts_are_inside_the_preconditions_for_every_group_size(case) -> None:
    n, layout = case
    from covproof.properties import layout_outside

    q = Params(N=n)
    assert_valid(layout, q, LayoutOptions())
    assert layout_outside(q, layout) == ()


def test_some_layouts_cluster_a_second_obstacle_near_the_first() -> None:
    # Twelve robots nest two splits (halves of 6 split into 3 + 3, §2.3): a
    # cluster puts a second obstacle within s_r beyond the gap d, in the
    # first one's split window, so a split half meets both.
    q = Params(N=12)
    reach = obstacle_gap(q, LayoutOptions()) + q.s_r

    def clustered(lay: Layout) -> bool:
        obs = lay.obstacles
        return len(obs) >= 2 and obs[0].distance(obs[1]) <= reach and diameter(obs[0]) > 3.0

    layout = find(layouts(q), clustered, settings=FIND)
    assert clustered(layout)
    assert window_clusters(q, layout.obstacles)[0] == (0, 1)


def test_ten_robots_never_get_two_obstacles_in_one_split_window() -> None:
    # A half of 5 cannot split again (2 + 3): the cluster mode finds no room
    # near the first obstacle and the second goes one window away.
    rng = random.Random(5)
    strategy = layouts(P, max_obstacles=4)
    many = 0
    for _ in range(40):
        layout = _decode(strategy, rng.randbytes(2048))
        if layout is not None and len(layout.obstacles) >= 2:
            many += 1
            assert all(len(c) == 1 for c in window_clusters(P, layout.obstacles))
    assert many >= 10


def test_two_obstacles_shrink_to_one_split_window_apart() -> None:
    """The new spacing's shrink target: two smallest triangles in one strip,
    the second at the nearest grid cell one split window along from the first."""
    layout = find(layouts(P), lambda lay: len(lay.obstacles) >= 2, settings=FIND)
    a, b = layout.obstacles
    across, along = box_gaps(a.bounds, b.bounds)
    assert layout.bounds == (0.0, 0.0, P.width, 30.0)
    assert across == 0.0
    cell = LayoutOptions().cell
    assert split_window(P) <= along <= split_window(P) + cell


def test_default_layouts_are_inside_the_geometric_preconditions() -> None:
    from covproof.generators import paper_min_spacing as generator_spacing
    from covproof.properties import layout_outside, paper_min_spacing

    # One function, not two copies: PRM and the generator read the same clause.
    assert generator_spacing is paper_min_spacing
    assert obstacle_gap(P, LayoutOptions()) == paper_min_spacing(P) == P.d
    rng = random.Random(3)
    strategy = layouts(P, max_obstacles=4)
    for _ in range(40):
        layout = _decode(strategy, rng.randbytes(2048))
        if layout is not None:
            assert layout_outside(P, layout) == ()


def test_outside_options_reach_past_the_preconditions() -> None:
    from covproof.properties import layout_outside

    opts = outside_options(P, LayoutOptions(max_obstacles=4))
    assert opts.max_diameter > paper_max_diameter(P) and obstacle_gap(P, opts) == opts.min_gap
    assert opts.sparse == "corridor"
    wide = layouts(
        P,
        max_obstacles=4,
        max_diameter=opts.max_diameter,
        spacing=opts.spacing,
        sparse=opts.sparse,
    )
    close = find(
        wide,
        lambda lay: "obstacles sparsely spread (gap >= d)" in layout_outside(P, lay),
        settings=FIND,
    )
    assert len(close.obstacles) >= 2
    nested = find(
        wide,
        lambda lay: (
            layout_outside(P, lay)
            == ("obstacles sparsely spread (no more per split window than nested splits allow)",)
        ),
        settings=FIND,
    )
    assert len(nested.obstacles) == 2


def test_an_unknown_spacing_reading_is_refused() -> None:
    with pytest.raises(ValueError, match="unknown spacing reading 'sparse'"):
        LayoutOptions(sparse="sparse")


def _decode(strategy: st.SearchStrategy[Layout], buffer: bytes) -> Layout | None:
    seen: list[Layout] = []

    @settings(database=None, deadline=None, suppress_health_check=list(HealthCheck))
    @given(strategy)
    def capture(layout: Layout) -> None:
        seen.append(layout)

    capture.hypothesis.fuzz_one_input(buffer)  # type: ignore[attr-defined]
    return seen[-1] if seen else None


def test_no_room_gives_an_empty_layout_instead_of_an_error() -> None:
    tiny = place_obstacles(P, (0.0, 0.0, 1.0, 8.0), [], LayoutOptions())
    assert tiny.obstacles == ()
    small_n = Params(N=6)  # (N/2 - 3) d = 0: the paper allows no obstacle at all
    layout = find(layouts(small_n), lambda lay: True, settings=FIND)
    assert paper_max_diameter(small_n) == 0.0 and layout.obstacles == ()


@FAST
@given(convex_obstacles(center=(1.0, 1.0), max_radius=2.0, min_radius=0.5))
def test_convex_obstacles_stay_in_their_disc(poly: shapely.Polygon) -> None:
    xy = np.asarray(poly.exterior.coords)
    assert np.all(np.hypot(xy[:, 0] - 1.0, xy[:, 1] - 1.0) <= 2.0 + 1e-12)
    assert math.isclose(poly.convex_hull.area, poly.area, rel_tol=1e-9)


def test_convex_obstacles_shrink_to_the_smallest_triangle() -> None:
    poly = find(convex_obstacles(max_radius=2.0, min_radius=0.5), lambda p: True, settings=FIND)
    assert len(poly.exterior.coords) - 1 == 3 and math.isclose(
        diameter(poly), 0.5 * math.sqrt(3), rel_tol=1e-9
    )


@FAST
@given(parameter_sets(P))
def test_parameter_sets_are_valid_and_near(q: Params) -> None:
    assert q.N in (8, 10, 12)
    for key in ("d", "s_t", "s_r", "v", "robot_diameter"):
        assert abs(getattr(q, key) / getattr(P, key) - 1.0) <= 0.1 + 1e-12


def test_parameter_sets_shrink_to_the_centre_and_find_the_naive_width() -> None:
    assert find(parameter_sets(P), lambda q: True, settings=FIND) == P
    naive = find(parameter_sets(P), lambda q: q.width > 1.5 * P.width, settings=FIND)
    assert naive.width == pytest.approx((naive.N - 1) * naive.d)
    assert naive.with_(strip_width=None) == P  # nothing else changed


def test_scenarios_cover_the_papers_figures() -> None:
    assert find(scenario_layouts(P), lambda lay: True, settings=FIND).name == "figure7"
    names = {
        find(scenario_layouts(P), lambda lay, n=n: lay.name == n, settings=FIND).name
        for n in FIGURE_SCENARIOS
    }
    assert names == set(FIGURE_SCENARIOS)
    with pytest.raises(ValueError, match="unknown scenario"):
        scenario_layouts(P, names=("figure99",))


def test_import_covproof_does_not_import_hypothesis() -> None:
    code = "import sys, covproof, covproof.campaign, covproof.testing; print('hypothesis' in sys.modules)"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert out.strip() == "False"


def test_integer_draws_reach_their_whole_range_from_fuzzed_bytes() -> None:
    # The campaign feeds bytes through fuzz_one_input; hypothesis' byte-string
    # provider would never yield 8-10 from st.integers(3, 10).
    seen: set[tuple[int, int]] = set()

    @settings(database=None)
    @given(bounded_integers(3, 10), centred_integers(5))
    def probe(a: int, b: int) -> None:
        seen.add((a, b))

    for i in range(400):
        probe.hypothesis.fuzz_one_input(random.Random(i).randbytes(64))
    assert {a for a, _ in seen} == set(range(3, 11))
    assert {b for _, b in seen} == set(range(-5, 6))
    assert find(centred_integers(5), lambda x: True, settings=FIND) == 0
    assert find(centred_integers(5), lambda x: x < -2, settings=FIND) == -3
    assert find(bounded_integers(3, 10), lambda x: x > 5, settings=FIND) == 6
