"""Refactors keep behaviour: every fingerprinted run gives the recorded trace, bit for bit.

The store is ``tests/data/fingerprints.json`` (see ``tests/fingerprints.py``).
A change meant to change the model re-records it and says so in its commit.
"""

from __future__ import annotations

import json

import fingerprints


def test_every_named_scenario_reproduces_its_recorded_trace():
    recorded = json.loads(fingerprints.STORE.read_text())
    assert fingerprints.differences(recorded, fingerprints.compute()) == []


def test_a_changed_trace_is_reported_with_its_first_differing_event():
    old = {"a": {"sha256": "1", "samples": 3, "events": ["0.0 start [0]", "1.0 split [4]"]}}
    new = {"a": {"sha256": "2", "samples": 3, "events": ["0.0 start [0]", "1.5 split [4]"]}}
    (line,) = fingerprints.differences(old, new)
    assert "event 1" in line and "1.5 split" in line
    assert fingerprints.differences(old, old) == []


def test_the_same_model_mode_checks_events_exactly_and_positions_within_a_nanometre():
    import numpy as np

    events = ["0.000000 start [0, 1] {}", "3.100000 split [1] {}"]
    times = np.array([0.0, 0.1, 0.2])
    pos = np.zeros((3, 2, 2))
    nudged = pos.copy()
    nudged[2, 1, 0] = 4e-10
    worst, problem = fingerprints.compare_runs("a", (events, times, pos), (events, times, nudged))
    assert problem is None and worst == 4e-10
    nudged[2, 1, 0] = 2e-9
    worst, problem = fingerprints.compare_runs("a", (events, times, pos), (events, times, nudged))
    assert worst == 2e-9 and "positions differ by 2e-09 m" in problem
    later = [events[0], "3.200000 split [1] {}"]
    _, problem = fingerprints.compare_runs("a", (events, times, pos), (later, times, pos))
    assert "event 1" in problem and "3.200000 split" in problem
    _, problem = fingerprints.compare_runs("a", (events, times, pos), (events, times[:2], pos[:2]))
    assert "samples 3 -> 2" in problem
