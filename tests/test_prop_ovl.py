"""OVL: chain neighbours' target discs overlap at all times."""

from __future__ import annotations

import numpy as np
import pytest
from tracekit import event, make_trace, straight

from covproof.params import Params
from covproof.properties import check_ovl


def pair(a_path: np.ndarray, b_path: np.ndarray) -> np.ndarray:
    return np.stack([a_path, b_path], axis=1)


def test_parallel_pair_holds_with_exact_margin() -> None:
    pos = pair(straight((0, 0), (0, 10), 5), straight((3.0, 0), (3.0, 10), 5))
    v = check_ovl(make_trace(pos))
    assert v.verdict == "holds"
    assert v.margin == pytest.approx(2 * 1.7 - 3.0, abs=1e-12)


def test_too_far_at_a_sample_is_violated_with_time_and_pair() -> None:
    b = straight((3.0, 0), (3.0, 10), 5)
    b[3, 0] = 3.9  # robot 1 drifts away at t = 3
    v = check_ovl(make_trace(pair(straight((0, 0), (0, 10), 5), b)))
    assert v.verdict == "violated"
    assert v.witness["time"] == pytest.approx(3.0)
    assert v.witness["robots"] == [0, 1]
    assert v.witness["distance"] == pytest.approx(3.9, abs=1e-12)
    assert v.margin == pytest.approx(3.4 - 3.9, abs=1e-12)


def test_violation_strictly_between_samples_at_the_rejoin() -> None:
    # Split pair (0, 1) is exempt from t = 1 until the rejoin at t = 2.5, but at
    # t = 2.5 (between samples 2 and 3) they are 4.25 m apart.
    a = np.array([[0, 0], [0, 1], [0, 2], [0, 3]], float)
    b = np.array([[3, 0], [3, 1], [8, 2], [0.5, 3]], float)
    events = [
        event(0, "start", (0, 1), strip=0),
        event(1, "split", (0, 1), group=[0, 1]),
        event(2.5, "rejoin", (0, 1), group=[0, 1]),
        event(3, "finish", (0, 1)),
    ]
    v = check_ovl(make_trace(pair(a, b), events=events))
    assert v.verdict == "violated"
    assert v.witness["time"] == pytest.approx(2.5)
    assert v.witness["distance"] == pytest.approx(4.25, abs=1e-12)
    # The non-exempt samples alone (t = 0, 1, 3) would all have passed.
    assert all(np.hypot(*(b[k] - a[k])) < 3.4 for k in (0, 1, 3))


SPLIT_B = np.array([[3, 0], [3, 1], [9, 2], [9, 3], [3, 4]], float)


def test_split_pair_is_exempt_while_split() -> None:
    a = straight((0, 0), (0, 4), 5)
    events = [
        event(1, "split", (0, 1), group=[0, 1]),
        event(4, "rejoin", (0, 1), group=[0, 1]),
        event(4, "finish", (0, 1)),
    ]
    v = check_ovl(make_trace(pair(a, SPLIT_B), events=events))
    assert v.verdict == "holds"
    assert v.margin == pytest.approx(0.4, abs=1e-12)


def test_without_the_split_the_same_motion_is_violated() -> None:
    a = straight((0, 0), (0, 4), 5)
    v = check_ovl(make_trace(pair(a, SPLIT_B)))
    assert v.verdict == "violated"
    assert v.witness["distance"] == pytest.approx(9.0)


def test_exempt_interval_boundaries_are_checked_exactly() -> None:
    a = straight((0, 0), (0, 4), 5)
    events = [
        event(1, "split", (0, 1), group=[0, 1]),
        event(3.9, "rejoin", (0, 1), group=[0, 1]),
        event(4, "finish", (0, 1)),
    ]
    v = check_ovl(make_trace(pair(a, SPLIT_B), events=events))
    # At t = 3.9: x = 9 - 0.9 * 6 = 3.6: too far, strictly between samples 3 and 4.
    assert v.verdict == "violated"
    assert v.witness["time"] == pytest.approx(3.9)
    assert v.witness["distance"] == pytest.approx(3.6, abs=1e-9)


def test_touching_discs_are_undecided() -> None:
    p = Params(N=2)
    pos = pair(straight((0, 0), (0, 1), 2), straight((3.4, 0), (3.4, 1), 2))
    v = check_ovl(make_trace(pos, params=p))
    assert v.verdict == "undecided"
    assert "refine" in v.message


def test_never_rejoined_split_stays_exempt_to_the_end() -> None:
    a = straight((0, 0), (0, 2), 3)
    b = np.array([[3, 0], [3, 1], [9, 2]], float)
    events = [event(1, "split", (0, 1), group=[0, 1])]
    v = check_ovl(make_trace(pair(a, b), events=events))
    assert v.verdict == "holds"  # CON reports the missing rejoin, not OVL
    assert v.margin == pytest.approx(0.4, abs=1e-12)
