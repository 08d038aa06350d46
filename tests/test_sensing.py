"""The sensing step: each robot's observation depends only on what lies within its range.

The seed of issue 12's decentralisation test: a robot moved about where no
one senses it changes no other robot's observation, and robot i's row
depends only on robots within s_r of i.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Point, Polygon

from covproof.model.scenarios import regular_polygon
from covproof.model.sensing import sense
from covproof.model.world import World

S_R, D_O = 3.3, 2.5
OBSTACLES = [
    Polygon(regular_polygon(4.0, 6.0, 1.5, 8)),
    Polygon(regular_polygon(11.0, 3.0, 1.0, 5)),
    Polygon([(6.0, 11.0), (9.0, 11.0), (8.0, 13.0)]),
]
WORLD = World(OBSTACLES, 0.1, 0.15)

coord = st.integers(0, 16_000).map(lambda k: k * 1e-3)
positions = st.lists(st.tuples(coord, coord), min_size=2, max_size=14).map(np.array)


def rows_equal(a, b) -> bool:
    return all(np.array_equal(x, y, equal_nan=True) for x, y in zip(a, b, strict=True))


def test_an_observation_holds_neighbours_in_range_and_sight_and_obstacles_within_range():
    pos = np.array([[0.0, 0.0], [3.0, 0.0], [2.0, 6.0], [7.0, 6.0], [4.0, 9.5]])
    obs = sense(WORLD, pos, S_R, D_O)
    assert obs.seen[0, 1] and obs.seen[1, 0]
    assert np.allclose(obs.offsets[0, 1], [3.0, 0.0]) and np.allclose(
        obs.offsets[1, 0], [-3.0, 0.0]
    )
    assert not obs.seen[0, 2] and np.isnan(obs.offsets[0, 2]).all()  # 6.3 m apart
    assert not obs.seen[2, 3]  # 5 m apart, and the octagon between them
    # robot 2 at (2, 6) is 0.5 m from the octagon's west vertex (2.5, 6)
    assert obs.obstacle[2] == 0 and abs(obs.obstacle_distance[2] - 0.5) < 1e-9
    assert np.allclose(obs.obstacle_point[2], [2.5, 6.0]) and obs.detected[2]
    assert obs.obstacle[0] == -1 and np.isinf(obs.obstacle_distance[0])
    assert np.isnan(obs.obstacle_point[0]).all() and not obs.detected[0]
    assert not obs.seen.diagonal().any() and np.array_equal(obs.seen, obs.seen.T)


@settings(max_examples=80, deadline=None)
@given(positions)
def test_observations_match_shapely(pos):
    obs = sense(WORLD, pos, S_R, D_O)
    for i, p in enumerate(pos):
        for j, q in enumerate(pos):
            if i == j:
                continue
            close = np.hypot(*(p - q)) <= S_R * (1 + 1e-9)
            line = LineString([p, q]) if not np.array_equal(p, q) else Point(p)
            clear = not any(line.intersects(o) for o in OBSTACLES)
            assert obs.seen[i, j] == (close and clear)
        dists = [o.distance(Point(p)) for o in OBSTACLES]
        best = int(np.argmin(dists))
        if dists[best] <= S_R:
            assert abs(obs.obstacle_distance[i] - dists[best]) <= 1e-9
        else:
            assert obs.obstacle[i] == -1


@settings(max_examples=80, deadline=None)
@given(positions, st.integers(0, 13), st.tuples(coord, coord))
def test_moving_a_robot_no_one_senses_changes_no_other_observation(pos, k, where):
    k %= len(pos)
    # put robot k out of everyone's range, then move it somewhere else out of range
    far = np.array([40.0, 40.0]) + np.array(where)
    before = pos.copy()
    before[k] = far
    after = before.copy()
    after[k] = far + np.array([5.0, -3.0])
    a, b = sense(WORLD, before, S_R, D_O), sense(WORLD, after, S_R, D_O)
    for i in range(len(pos)):
        if i != k:
            assert rows_equal(a.row(i), b.row(i))
    assert not a.seen[:, k].any() and not b.seen[:, k].any()


@settings(max_examples=80, deadline=None)
@given(positions, st.integers(0, 13), st.tuples(coord, coord), st.integers(0, 13))
def test_a_robots_observation_depends_only_on_robots_within_its_range(pos, k, where, i):
    k %= len(pos)
    i %= len(pos)
    moved = pos.copy()
    moved[k] = np.array(where)
    if i == k:
        return
    if np.hypot(*(pos[k] - pos[i])) <= S_R * 1.01 or np.hypot(*(moved[k] - pos[i])) <= S_R * 1.01:
        return  # k is (or becomes) near i: i may perceive it
    a, b = sense(WORLD, pos, S_R, D_O), sense(WORLD, moved, S_R, D_O)
    assert rows_equal(a.row(i), b.row(i))
