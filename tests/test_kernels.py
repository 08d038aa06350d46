"""The compiled kernels answer what shapely answered, on real engine calls and generated shapes.

Two checks. (1) Recorded real calls: a run of the engine with every
kernel-backed :class:`~covproof.model.world.World` method shadowed by the
shapely reference (``tests/shapely_world.py``, the World of 287cc2f); each
call's answers must agree within ``TOL``. (2) Generated convex polygons,
points and segments (hypothesis): each kernel against the shapely operation
it replaces (``COVPROOF_KERNEL_EXAMPLES`` sets how many examples; 150 by
default).
"""

from __future__ import annotations

import math
import os
from collections import Counter

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Point, Polygon
from shapely_world import World as ShapelyWorld

from covproof.model import SCENARIOS, simulate
from covproof.model import world as world_module
from covproof.model.compiled import kernels
from covproof.model.obstacles import ObstacleTable
from covproof.params import Params

#: Metres: two answers closer than this are the same answer up to rounding.
TOL = 1e-9

BASE, JUMP = kernels()


def shapely_distance(poly: Polygon, geom) -> float:
    return float(shapely.distance(poly, geom))


# ------------------------------------------------------------- recorded real calls
class Shadow:
    """Wraps World's methods so every call is also made on the shapely reference."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch):
        self.calls: Counter[str] = Counter()
        real_init = world_module.World.__init__
        shadow = self

        def init(world, obstacles, robot_radius, clearance):
            real_init(world, obstacles, robot_radius, clearance)
            world.reference = ShapelyWorld(obstacles, robot_radius, clearance)

        monkeypatch.setattr(world_module.World, "__init__", init)
        for name in (
            "nearest",
            "nearest_points",
            "blocked_segments",
            "first_approach",
            "first_link_change",
            "sensed_links",
            "contour",
        ):
            real = getattr(world_module.World, name)
            monkeypatch.setattr(world_module.World, name, shadow.wrap(name, real))

    def wrap(self, name, real):
        check = getattr(self, f"check_{name}")

        def method(world, *args, **kwargs):
            got = real(world, *args, **kwargs)
            check(world, got, *args, **kwargs)
            self.calls[name] += 1
            return got

        return method

    def check_nearest(self, world, got, points, within=math.inf):
        dist, idx = got
        ref_dist, _ = world.reference.nearest(points, within)
        finite = np.isfinite(ref_dist)
        assert np.array_equal(np.isfinite(dist), finite)
        assert np.abs(dist[finite] - ref_dist[finite]).max(initial=0) <= TOL
        for k in np.nonzero(finite)[0]:  # a tie may name another obstacle at the same distance
            own = shapely_distance(world.obstacles[idx[k]], Point(points[k]))
            assert abs(own - ref_dist[k]) <= TOL

    def check_nearest_points(self, world, got, points, obstacle_idx):
        ref = world.reference.nearest_points(points, obstacle_idx)
        assert np.abs(got - ref).max(initial=0) <= TOL

    def check_blocked_segments(self, world, got, a, b, buffer=0.0):
        mask, which = got
        ref_mask, _ = world.reference.blocked_segments(a, b, buffer)
        for k in np.nonzero(mask != ref_mask)[0]:  # only a graze within rounding may differ
            seg = LineString([a[k], b[k]])
            gap = min(shapely_distance(ob, seg) for ob in world.obstacles)
            assert abs(gap - buffer) <= TOL, (a[k], b[k], buffer, gap)
        for k in np.nonzero(mask & ref_mask)[0]:
            seg = LineString([a[k], b[k]])
            # any blocking obstacle is a right answer (the engine's runs agree,
            # fingerprints); it must really be within the buffer
            assert shapely_distance(world.obstacles[which[k]], seg) <= buffer + TOL
        assert np.all(which[~mask] == -1)

    def check_first_approach(self, world, got, points, travel, distance):
        ref = world.reference.first_approach(points, travel, distance)
        assert got == ref or abs(got - ref) <= TOL, (got, ref)

    def check_first_link_change(self, world, got, a, b, blocked, travel, wobble=0.0):
        ref = world.reference.first_link_change(a, b, blocked, travel, wobble)
        assert got == ref or abs(got - ref) <= TOL, (got, ref)

    def check_sensed_links(self, world, got, pos, s_r):
        assert np.array_equal(got, world.reference.sensed_links(pos, s_r))

    def check_contour(self, world, got, index):
        ref = world.reference.contour(index)
        assert abs(got.length - ref.length) <= TOL
        probes = np.random.default_rng(index).uniform(-1, 1, (20, 2)) * 5 + ref.point_at(0.0)
        for q in probes:
            assert abs(got.locate(q) - ref.locate(q)) <= 1e-7
        for s in np.linspace(-ref.length, 2 * ref.length, 31):
            assert np.abs(got.point_at(s) - ref.point_at(s)).max() <= TOL


@pytest.mark.parametrize("name", ["figure4", "figure6-dead-end", "nested"])
def test_every_world_call_of_a_real_run_agrees_with_shapely(monkeypatch, name):
    shadow = Shadow(monkeypatch)
    p = Params()
    simulate(p, SCENARIOS[name](p))
    # the run exercised every kernel-backed question
    for method in ("nearest", "nearest_points", "blocked_segments", "sensed_links", "contour"):
        assert shadow.calls[method] > 0, (method, shadow.calls)
    assert shadow.calls["first_approach"] + shadow.calls["first_link_change"] > 0


# ------------------------------------------------------------- generated shapes
#: Coordinates on a micrometre grid, as layouts have them: no edge is so short
#: that squaring it underflows (GEOS itself divides by zero there).
coord = st.integers(-10_000_000, 10_000_000).map(lambda k: k * 1e-6)


@st.composite
def convex_polygons(draw) -> Polygon:
    pts = draw(st.lists(st.tuples(coord, coord), min_size=3, max_size=12))
    hull = shapely.convex_hull(shapely.multipoints(pts))
    if not isinstance(hull, Polygon) or hull.area < 0.5:
        cx, cy = pts[0]
        hull = Polygon([(cx, cy), (cx + 1.5, cy), (cx + 0.7, cy + 1.3)])
    return hull


points = st.tuples(coord, coord).map(np.array)
FAST = settings(
    max_examples=int(os.environ.get("COVPROOF_KERNEL_EXAMPLES", "150")),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)


def table_of(*polys: Polygon) -> ObstacleTable:
    return ObstacleTable.from_polygons(list(polys))


@FAST
@given(convex_polygons(), convex_polygons(), st.lists(points, min_size=1, max_size=6))
def test_nearest_obstacle_and_point_agree_with_shapely(a, b, pts):
    t = table_of(a, b)
    pts = np.array(pts)
    dist, idx = BASE.nearest_obstacles(pts, t.verts, t.counts, t.boxes, math.inf)
    near = BASE.nearest_boundary_points(pts, idx, t.verts, t.counts, t.rings, t.ring_counts)
    for k, q in enumerate(pts):
        ref = min(shapely_distance(a, Point(q)), shapely_distance(b, Point(q)))
        assert abs(dist[k] - ref) <= TOL
        poly = (a, b)[idx[k]]
        line = shapely.shortest_line(poly, Point(q))
        assert np.abs(near[k] - np.asarray(line.coords[0])).max() <= 1e-7


@FAST
@given(convex_polygons(), points, points, st.floats(0.0, 3.0))
def test_segments_within_a_buffer_agree_with_shapely(poly, p, q, buffer):
    t = table_of(poly)
    mask, which = BASE.blocked_segments(p[None], q[None], t.verts, t.counts, t.boxes, buffer)
    gap = shapely_distance(poly, LineString([p, q])) if not np.array_equal(p, q) else None
    if gap is None:
        gap = shapely_distance(poly, Point(p))
    if abs(gap - buffer) > TOL:
        assert bool(mask[0]) == (gap <= buffer)
        assert which[0] == (0 if mask[0] else -1)


@FAST
@given(convex_polygons(), st.floats(0.05, 3.0))
def test_grown_and_shrunk_polygons_are_geos_buffers(poly, r):
    t = table_of(poly)
    grown = Polygon(JUMP.grown_polygon(t.rings[0], t.ring_counts[0], r, 8))
    ref = shapely.buffer(poly, r, quad_segs=8)
    assert grown.is_valid
    assert shapely.hausdorff_distance(grown.exterior, ref.exterior) <= 1e-7
    assert abs(grown.area - ref.area) <= 1e-6 * ref.area
    shrunk = JUMP.shrunk_polygon(t.rings[0], t.ring_counts[0], r)
    ref = shapely.buffer(poly, -r)
    if ref.is_empty or ref.area < 1e-6:
        assert len(shrunk) == 0 or Polygon(shrunk).area <= 1e-5
    else:
        assert shapely.hausdorff_distance(Polygon(shrunk).exterior, ref.exterior) <= 1e-7


@FAST
@given(
    st.lists(convex_polygons(), min_size=1, max_size=3),
    st.lists(points, min_size=1, max_size=5),
    st.floats(0.5, 30.0),
    st.floats(0.1, 3.0),
)
def test_first_approach_agrees_with_shapely(polys, pts, travel, distance):
    world = world_module.World(polys, 0.1, 0.15)
    ref = ShapelyWorld(polys, 0.1, 0.15)
    pts = np.array(pts)
    got, want = (
        world.first_approach(pts, travel, distance),
        ref.first_approach(pts, travel, distance),
    )
    assert got == want or abs(got - want) <= 1e-7


@FAST
@given(
    st.lists(convex_polygons(), min_size=1, max_size=3),
    st.lists(st.tuples(points, points), min_size=1, max_size=5),
    st.floats(0.5, 30.0),
    st.sampled_from([0.0, 0.0, 0.01, 0.2]),
)
def test_first_link_change_agrees_with_shapely(polys, links, travel, wobble):
    world = world_module.World(polys, 0.1, 0.15)
    ref = ShapelyWorld(polys, 0.1, 0.15)
    a = np.array([link[0] for link in links])
    b = np.array([link[1] for link in links])
    blocked, _ = ref.blocked_segments(a, b)
    got = world.first_link_change(a, b, blocked, travel, wobble)
    try:
        want = ref.first_link_change(a, b, blocked, travel, wobble)
    except ValueError:
        # The shapely code fails (a numpy broadcast) when the obstacles near
        # the blocked links shrink away. If every link is blocked, each may
        # clear at once: 0. Otherwise the reference has no answer to compare.
        if blocked.all():
            assert got == 0.0
            return
        assume(False)
    assert got == want or abs(got - want) <= 1e-7, (
        got,
        want,
        [p.wkt for p in polys],
        a.tolist(),
        b.tolist(),
        travel,
    )


@FAST
@given(st.lists(points, min_size=0, max_size=40), st.floats(0.1, 8.0))
def test_pairs_within_reach_are_all_pairs_in_row_major_order(pts, reach):
    pos = np.array(pts, dtype=float).reshape(-1, 2)
    i, j = BASE.pairs_within(pos, reach)
    diff = pos[:, None, :] - pos[None, :, :]
    want_i, want_j = np.nonzero(np.triu(np.hypot(diff[..., 0], diff[..., 1]) <= reach, 1))
    assert np.array_equal(i, want_i) and np.array_equal(j, want_j)


def test_a_robot_exactly_at_sensing_range_and_one_behind_an_obstacle():
    square = Polygon([(4, -1), (5, -1), (5, 1), (4, 1)])
    world = world_module.World([square], 0.1, 0.15)
    pos = np.array([[0.0, 0.0], [3.3, 0.0], [3.3, 5.0], [9.0, 0.0]])
    seen = world.sensed_links(pos, 3.3)
    assert seen[0, 1] and seen[1, 0]  # exactly s_r apart: sensed (closed range)
    assert not seen[0, 2]  # out of range
    assert not seen[1, 3]  # 5.7 m apart, and the square is between them
    world_far = world_module.World([square], 0.1, 0.15)
    assert not world_far.sensed_links(np.array([[3.0, 0.0], [6.0, 0.0]]), 3.3)[0, 1]
    assert world_far.sensed_links(np.array([[3.0, 2.0], [6.0, 2.0]]), 3.3)[0, 1]
