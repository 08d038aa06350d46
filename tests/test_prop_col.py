"""COL: no robot disc overlaps an obstacle or another robot, at any time."""

from __future__ import annotations

import numpy as np
import pytest
from tracekit import make_trace, straight

from covproof.properties import check_col

RADIUS = 0.15  # reference robot diameter 0.3 m


def test_parallel_robots_hold_with_exact_clearance() -> None:
    pos = np.stack([straight((0, 0), (0, 10), 4), straight((1.0, 0), (1.0, 10), 4)], axis=1)
    v = check_col(make_trace(pos, field=(-5, -5, 5, 15)))
    assert v.verdict == "holds"
    assert v.margin == pytest.approx(1.0 - 2 * RADIUS, abs=1e-12)


def test_robots_crossing_between_samples_collide() -> None:
    # At both samples they are 2 m apart; at t = 0.5 both are at (1, 1).
    pos = np.stack([straight((0, 0), (2, 2), 2), straight((2, 0), (0, 2), 2)], axis=1)
    v = check_col(make_trace(pos))
    assert v.verdict == "violated"
    assert v.witness["time"] == pytest.approx(0.5, abs=1e-9)
    assert v.witness["robots"] == [0, 1]
    assert v.witness["distance"] == pytest.approx(0.0, abs=1e-9)
    assert v.margin == pytest.approx(-2 * RADIUS, abs=1e-9)


def test_robot_driving_through_an_obstacle_between_samples() -> None:
    square = [(4, 4), (6, 4), (6, 6), (4, 6)]
    pos = straight((0, 5), (10, 5), 2)[:, None, :]
    pos = np.concatenate([pos, pos + [0.0, 20.0]], axis=1)  # a second robot far away
    v = check_col(make_trace(pos, field=(-1, -1, 11, 26), obstacles=[square]))
    assert v.verdict == "violated"
    assert v.witness["robots"] == [0]
    assert v.witness["obstacle"] == 0
    assert 0.4 - 1e-9 <= v.witness["time"] <= 0.6 + 1e-9


def test_clearance_to_an_obstacle_is_the_margin() -> None:
    square = [(4, 4), (6, 4), (6, 6), (4, 6)]
    pos = np.stack([straight((0, 6.5), (10, 6.5), 3), straight((0, 9.5), (10, 9.5), 3)], axis=1)
    v = check_col(make_trace(pos, field=(-1, -1, 11, 11), obstacles=[square]))
    assert v.verdict == "holds"
    assert v.margin == pytest.approx(0.5 - RADIUS, abs=1e-12)


def test_touching_discs_are_allowed() -> None:
    pos = np.stack([straight((0, 0), (0, 1), 2), straight((0.3, 0), (0.3, 1), 2)], axis=1)
    v = check_col(make_trace(pos))
    assert v.verdict == "holds"
    assert abs(v.margin) < 1e-9


def test_many_robots_pre_filter_finds_the_one_close_pair() -> None:
    k, n = 200, 30
    rng = np.random.default_rng(3)
    base = np.column_stack([np.arange(n) * 2.0, np.zeros(n)])
    pos = (
        base[None]
        + np.linspace(0, 50, k)[:, None, None] * np.array([0.0, 1.0])
        + rng.normal(0, 0.01, (k, n, 2))
    )
    pos[120, 17] = pos[120, 16] + [0.2, 0.0]  # robot 17 lurches next to robot 16
    v = check_col(make_trace(pos))
    assert v.verdict == "violated"
    assert v.witness["robots"] == [16, 17]
    d = np.hypot(*(pos[120, 17] - pos[120, 16]))
    assert v.witness["distance"] <= d + 1e-12
