"""FRM: after each obstacle, the preferred formation is restored.

Definitions (docs/properties.md):

* *deviation* of robots R at time t: with ``o_i`` the preferred-formation
  offsets of the strip (:func:`covproof.model.formation.formation_offsets_world`)
  and ``q_i = p_i(t) - o_i``, the largest ``|q_i - mean(q)|`` over R. It is 0
  exactly when R stands in the preferred formation.
* *restored*: deviation <= ``tolerance`` (default 0.1 d, 0.33 m in the
  reference setting).
* *restoration distance*: the rejoined robots R (the ``group`` of the
  ``rejoin`` event, else all) must be restored within ``distance`` (default
  2 s_r) of forward travel of their centroid after the rejoin. A rejoin whose
  strip ends first is *not judged* (listed in ``details``); it does not
  violate FRM.

Deviation is convex in time on each sample interval (a maximum of norms of
affine functions), so its minimum over an interval is found by ternary search
and the first instant within tolerance by bisection; samples alone would
miss a restoration that happens between them.
"""

from __future__ import annotations

import math
from collections.abc import Generator
from typing import Any

import numpy as np

from covproof.model import formation_offsets_world
from covproof.properties.common import (
    MAX_LISTED,
    Phase,
    TraceDataError,
    event_group,
    event_number,
    make_verdict,
    phase_at,
    positions_at,
    robots_witness,
    sweep_phases,
    tolerance,
)
from covproof.trace import Event, Trace
from covproof.verdicts import Verdict

#: Default tolerance, in units of d.
TOLERANCE_D = 0.1
#: Default restoration distance, in units of s_r.
DISTANCE_SR = 2.0


def formation_deviation(
    positions: np.ndarray, offsets: np.ndarray, robots: np.ndarray
) -> np.ndarray:
    """Deviation from the preferred formation of ``robots`` (``positions`` ``(..., N, 2)``)."""
    q = positions[..., robots, :] - offsets[robots]
    c = q.mean(axis=-2, keepdims=True)
    return np.hypot(q[..., 0] - c[..., 0], q[..., 1] - c[..., 1]).max(axis=-1)


def _deviation_at(
    trace: Trace, t: np.ndarray, offsets: np.ndarray, robots: np.ndarray
) -> np.ndarray:
    return formation_deviation(positions_at(trace, t), offsets, robots)


class _Intervals:
    """Robots on known sample intervals: their deviation at times inside them.

    :func:`~covproof.properties.common.positions_at` looks up each time's
    sample interval; the searches below stay inside intervals known in
    advance, so the lookup and the robot selection are done once. The
    arithmetic is positions_at's, term for term, so the deviations are the
    same floats (at an interval's end, ``u = 1`` gives the end sample exactly,
    as positions_at's next interval does with ``u = 0``). Each row carries
    its own offsets, so the intervals of several rejoins of the same number
    of robots are searched in one pass (:func:`_search_together`).
    """

    def __init__(
        self, t0: np.ndarray, span: np.ndarray, p0: np.ndarray, p1: np.ndarray, offsets: np.ndarray
    ) -> None:
        self.t0, self.span, self.p0, self.p1, self.offsets = t0, span, p0, p1, offsets

    @classmethod
    def of(cls, trace: Trace, a: np.ndarray, offsets: np.ndarray, robots: np.ndarray) -> _Intervals:
        """The sample intervals holding the times ``a``, for ``robots``."""
        times = trace.times
        last = max(len(times) - 2, 0)
        k = np.clip(np.searchsorted(times, a, side="right") - 1, 0, last)
        p0 = trace.positions[k][:, robots, :]
        return cls(
            times[k],
            times[k + 1] - times[k],
            p0,
            trace.positions[k + 1][:, robots, :],
            np.broadcast_to(offsets[robots], p0.shape),
        )

    def rows(self, index: np.ndarray) -> _Intervals:
        return _Intervals(
            self.t0[index], self.span[index], self.p0[index], self.p1[index], self.offsets[index]
        )

    @staticmethod
    def joined(parts: list[_Intervals]) -> _Intervals:
        return _Intervals(
            *(np.concatenate([getattr(p, f) for p in parts]) for f in _Intervals.FIELDS)
        )

    FIELDS = ("t0", "span", "p0", "p1", "offsets")

    def deviation(self, t: np.ndarray) -> np.ndarray:
        """Deviation at ``t[j]`` inside interval j."""
        u = np.minimum(np.maximum((t - self.t0) / self.span, 0.0), 1.0)
        u = u[:, None, None]
        q = self.p0 * (1.0 - u) + self.p1 * u - self.offsets
        c = q.mean(axis=-2, keepdims=True)
        return np.hypot(q[..., 0] - c[..., 0], q[..., 1] - c[..., 1]).max(axis=-1)

    def floor(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """A lower bound of the deviation on each [a_j, b_j], in closed form.

        Robot i's distance from the centroid is ``|A_i + u B_i|`` (affine in
        the interval fraction u), so its minimum over [u(a), u(b)] is the
        distance from the origin to a segment; the deviation, their maximum,
        is at least the largest of these minima (min max >= max min).
        """
        p0 = self.p0 - self.offsets
        step = self.p1 - self.p0
        big_a = p0 - p0.mean(axis=-2, keepdims=True)
        big_b = step - step.mean(axis=-2, keepdims=True)
        ua = np.clip((a - self.t0) / self.span, 0.0, 1.0)[:, None]
        ub = np.clip((b - self.t0) / self.span, 0.0, 1.0)[:, None]
        bb = (big_b**2).sum(axis=-1)
        ab = (big_a * big_b).sum(axis=-1)
        u = np.clip(np.divide(-ab, bb, out=np.zeros_like(ab), where=bb > 0), ua, ub)
        x, y = big_a[..., 0] + u * big_b[..., 0], big_a[..., 1] + u * big_b[..., 1]
        return np.hypot(x, y).max(axis=-1)


def _minima(spans: _Intervals, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Smallest deviation on each [a_j, b_j] (inside one sample interval: convex, ternary search)."""
    lo, hi = a.astype(float).copy(), b.astype(float).copy()
    both = _Intervals.joined([spans, spans])
    n = len(lo)
    for _ in range(80):
        m1, m2 = lo + (hi - lo) / 3.0, hi - (hi - lo) / 3.0
        d = both.deviation(np.concatenate((m1, m2)))  # both probes in one pass
        left = d[:n] <= d[n:]
        hi = np.where(left, m2, hi)
        lo = np.where(left, lo, m1)
    t = 0.5 * (lo + hi)
    return spans.deviation(t), t


def _first_within(spans: _Intervals, a: np.ndarray, b: np.ndarray, tol: float) -> np.ndarray:
    """First time in each [a_j, b_j] with deviation <= tol, given dev(a) > tol >= dev(b) (bisection)."""
    lo, hi = a.astype(float).copy(), b.astype(float).copy()
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        within = spans.deviation(mid) <= tol
        hi = np.where(within, mid, hi)
        lo = np.where(within, lo, mid)
    return hi


#: Candidate intervals of one rejoin searched per round (a search costs the same for 1 or 8).
CANDIDATES = 8

#: What a rejoin's judgement asks for: ("minima" | "first", intervals, a, b).
Request = tuple[str, _Intervals, np.ndarray, np.ndarray]


def next_split(
    splits: list[tuple[float, tuple[int, int] | None, int | None]],
    t: float,
    robots: np.ndarray,
    obstacle: int | None,
) -> float | None:
    """When robots of ``robots`` split again after ``t`` for another obstacle, or ``None``.

    A split of any subgroup containing some of them, at an obstacle other than
    the one just passed (``obstacle``), counts: from then on the algorithm
    deforms their formation for the next obstacle (§2.2, §2.3), so the
    restoration of the last one can no longer be judged. A split at the same
    obstacle, or one whose obstacle is not known, excuses nothing.
    """
    if obstacle is None:
        return None
    lo, hi = int(robots[0]), int(robots[-1])
    for ts, group, other in splits:
        if ts <= t or other is None or other == obstacle:
            continue
        if group is None or (group[0] <= hi and lo <= group[1]):
            return ts
    return None


def event_obstacle(e: Event) -> int | None:
    """The obstacle index an event names, or ``None`` if it names none (bad data is a TraceDataError)."""
    if "obstacle" not in e.data:
        return None
    return int(event_number(e, "obstacle", -1.0))


def split_spans(trace: Trace) -> list[tuple[float, float, tuple[int, int] | None]]:
    """Every split as ``(t_split, t_rejoin, group)``; ``t_rejoin`` is inf if it never rejoined.

    A split is matched with the first later ``rejoin`` of the same group and
    obstacle (an obstacle splits a group at most once per strip).
    """
    rejoins = [(e.t, event_group(e), event_obstacle(e)) for e in trace.events_of("rejoin")]
    spans = []
    for e in trace.events_of("split"):
        group, ob = event_group(e), event_obstacle(e)
        t_back = next(
            (t for t, g, o in rejoins if t >= e.t and g == group and o == ob), float("inf")
        )
        spans.append((e.t, t_back, group))
    return spans


def nesting_at(
    spans: list[tuple[float, float, tuple[int, int] | None]], t: float, group: tuple[int, int]
) -> tuple[tuple[int, int] | None, float]:
    """The splits open at a rejoin of ``group`` at ``t``: an enclosing one, and when the nested ones end.

    Returns ``(enclosing, t_start)``: ``enclosing`` is the group of a split
    still open round ``group`` (its half is still stretched round that
    obstacle, §2.4; the enclosing rejoin judges these robots), else ``None``;
    ``t_start`` is when the last split nested inside ``group`` and open at
    ``t`` rejoins (``t`` if none): until then the algorithm still deforms
    part of the formation for that obstacle (§2.3), so the restoration is
    measured from there.
    """
    lo, hi = group
    enclosing, t_start = None, t
    for ts, tb, g in spans:
        if g is None or g == group or not ts <= t < tb:
            continue
        if g[0] <= lo and hi <= g[1]:
            enclosing = g
        elif lo <= g[0] and g[1] <= hi:
            t_start = max(t_start, tb)
    return enclosing, t_start


def restoration(
    trace: Trace,
    t_rejoin: float,
    robots: np.ndarray,
    phase: Phase,
    tol: float,
    distance: float,
    t_stop: float | None = None,
) -> Generator[Request, Any, dict[str, Any]]:
    """Judge one rejoin: the first time the formation is back within ``tol``, and the travel until then.

    The window ends at the phase end, or at ``t_stop`` if earlier (the next
    split of these robots); a window that ends before ``distance`` of travel
    is not judged unless the formation was restored in it.

    A generator: it yields the searches it needs (:data:`Request`) and is
    sent their answers, so :func:`_search_together` can run the searches of
    every rejoin together; it returns the judgement.
    """
    offsets = formation_offsets_world(trace.params, phase.strip)
    heading = float(phase.strip.heading)
    times = trace.times

    def travel_at(t: np.ndarray) -> np.ndarray:
        return heading * (positions_at(trace, t)[:, robots, 1].mean(axis=1) - y0)

    y0 = float(positions_at(trace, t_rejoin)[robots, 1].mean())
    # Candidate times: the rejoin, the samples of the phase after it, the phase end.
    t1 = phase.t1 if t_stop is None else max(t_rejoin, min(phase.t1, t_stop))
    ts = np.concatenate(([t_rejoin], times[(times > t_rejoin) & (times < t1)], [t1]))
    ts = ts[ts <= t1]
    travel = travel_at(ts)
    beyond = np.flatnonzero(travel >= distance)
    complete = len(beyond) > 0
    if complete:
        # Cut the window where travel reaches the distance (linear in between).
        j = int(beyond[0])
        if j > 0:
            f = (distance - travel[j - 1]) / (travel[j] - travel[j - 1])
            ts = np.append(ts[:j], ts[j - 1] + f * (ts[j] - ts[j - 1]))
        else:
            ts = ts[:1]
    dev = _deviation_at(trace, ts, offsets, robots)
    first: float | None = None
    if dev[0] <= tol:
        first = float(ts[0])
    elif len(ts) > 1:
        # Deviation is convex on each interval: the first crossing is either
        # into a sample that is within tolerance or down to an interior
        # minimum. Only intervals whose closed-form floor is within tol (plus
        # the rounding tolerance) can hold such a minimum: search those, in
        # order, a few at a time.
        a, b = ts[:-1], ts[1:]
        spans = _Intervals.of(trace, a, offsets, robots)
        dev_b = dev[1:]
        maybe = np.flatnonzero((dev_b <= tol) | (spans.floor(a, b) <= tol + tolerance(trace)))
        found = None
        for start in range(0, len(maybe), CANDIDATES):
            chunk = maybe[start : start + CANDIDATES]
            mins, at = yield ("minima", spans.rows(chunk), a[chunk], b[chunk])
            good = (dev_b[chunk] <= tol) | (mins <= tol)
            if good.any():
                g = int(np.argmax(good))
                found = int(chunk[g]), float(mins[g]), float(at[g])
                break
        if found is not None:
            j, min_j, at_j = found
            end = float(b[j]) if dev[j + 1] <= tol and not min_j <= tol else at_j
            end = min(end, float(b[j]))
            one = np.array([j])
            (hit,) = yield ("first", spans.rows(one), a[one], np.array([end]))
            first = float(hit[0])
        else:  # not restored: the closest approach over the whole window
            mins, at = yield ("minima", spans, a, b)
            best = int(np.argmin(mins))
            worst_dev, t_best = float(mins[best]), float(at[best])
    else:
        worst_dev, t_best = float(dev[0]), float(ts[0])
    if first is not None:
        d = float(_deviation_at(trace, np.array([first]), offsets, robots)[0])
        return {
            "t_rejoin": t_rejoin,
            "restored": True,
            "t_restored": first,
            "travel": float(travel_at(np.array([first]))[0]),
            "deviation": d,
            "judged": True,
        }
    return {
        "t_rejoin": t_rejoin,
        "restored": False,
        "t_end": float(ts[-1]),
        "deviation": worst_dev,
        "t_best": t_best,
        "judged": complete,
    }


def _search_together(
    judges: list[Generator[Request, Any, dict[str, Any]]], tol: float
) -> list[dict[str, Any]]:
    """Run every rejoin's judgement, batching the searches they ask for in the same round.

    Requests of the same kind and the same number of robots are joined into
    one search; every row is computed on its own, so each answer is the float
    a search of that rejoin alone would give.
    """
    results: list[dict[str, Any] | None] = [None] * len(judges)
    pending: dict[int, Request] = {}

    def advance(i: int, answer: Any) -> None:
        try:
            pending[i] = judges[i].send(answer)
        except StopIteration as done:
            results[i] = done.value

    for i in range(len(judges)):
        advance(i, None)
    while pending:
        groups: dict[tuple[str, int], list[int]] = {}
        for i, (kind, spans, _, _) in pending.items():
            groups.setdefault((kind, spans.p0.shape[1]), []).append(i)
        current, pending = pending, {}
        for (kind, _), members in groups.items():
            requests = [current[i] for i in members]
            spans = _Intervals.joined([r[1] for r in requests])
            a = np.concatenate([r[2] for r in requests])
            b = np.concatenate([r[3] for r in requests])
            answer = (
                _minima(spans, a, b) if kind == "minima" else (_first_within(spans, a, b, tol),)
            )
            cuts = np.cumsum([len(r[2]) for r in requests])[:-1]
            parts = list(zip(*(np.split(x, cuts) for x in answer), strict=True))
            for i, part in zip(members, parts, strict=True):
                advance(i, part)
    return [r for r in results if r is not None]


def check_frm(
    trace: Trace, tolerance: float | None = None, distance: float | None = None
) -> Verdict:
    """FRM: the preferred formation is restored within ``distance`` of travel after each rejoin.

    Margin: the smallest ``distance - travel needed`` over judged rejoins (m).
    """
    p = trace.params
    tol = TOLERANCE_D * p.d if tolerance is None else tolerance
    dist = DISTANCE_SR * p.s_r if distance is None else distance
    phases = sweep_phases(trace)
    results: list[dict[str, Any]] = []
    judges: list[tuple[int, Generator[Request, Any, dict[str, Any]]]] = []
    splits = [(e.t, event_group(e), event_obstacle(e)) for e in trace.events_of("split")]
    spans = split_spans(trace)
    for e in trace.events_of("rejoin"):
        group = event_group(e)
        lo, hi = group if group is not None else (0, trace.n_robots - 1)
        robots = np.arange(max(lo, 0), min(hi, trace.n_robots - 1) + 1)
        if len(robots) == 0:
            raise TraceDataError(
                e, "group", e.data.get("group"), f"within robots 0..{trace.n_robots - 1}"
            )
        phase = phase_at(phases, e.t)
        if phase is None:
            results.append(
                {
                    "t_rejoin": e.t,
                    "restored": False,
                    "judged": False,
                    "note": "rejoin outside any strip sweep",
                }
            )
            continue
        row: dict[str, Any] = {"robots": [int(robots[0]), int(robots[-1])], "t_rejoin": e.t}
        enclosing, t_start = nesting_at(spans, e.t, (int(robots[0]), int(robots[-1])))
        if enclosing is not None:
            results.append({**row, "restored": False, "judged": False, "inside": list(enclosing)})
            continue
        if t_start >= phase.t1:
            # The nested split rejoins only after the strip ends, or never
            # (then CON reports it): nothing to judge (kept finite for JSON).
            never = not math.isfinite(t_start)
            results.append(
                {**row, "restored": False, "judged": False, "nested_open": True}
                if never
                else {**row, "restored": False, "judged": False, "t_nested": t_start}
            )
            continue
        if t_start > e.t:
            row["t_nested"] = t_start
        t_split = next_split(splits, t_start, robots, event_obstacle(e))
        if t_split is not None and t_split < phase.t1:
            row["t_next_split"] = t_split
        results.append(row)
        judges.append(
            (len(results) - 1, restoration(trace, t_start, robots, phase, tol, dist, t_split))
        )
    judged_rows = _search_together([j for _, j in judges], tol)
    for (row, _), res in zip(judges, judged_rows, strict=True):
        results[row] = {**res, **results[row]}
        if res["judged"] or res["restored"]:
            results[row].pop("t_next_split", None)  # the split came too late to matter
    details: dict[str, Any] = {"tolerance": tol, "distance": dist, "rejoins": results[:MAX_LISTED]}
    failed = [r for r in results if r["judged"] and not r["restored"]]
    unjudged = [r for r in results if not r["judged"] and not r["restored"]]
    if failed:
        r = failed[0]
        lo, hi = r.get("robots", [0, trace.n_robots - 1])
        witness = robots_witness(
            r["t_best"],
            list(range(lo, hi + 1)),
            deviation=r["deviation"],
            bound=tol,
            t_rejoin=r["t_rejoin"],
            window_end=r["t_end"],
        )
        msg = f"after the rejoin at t = {r['t_rejoin']:.3f} s, robots {lo}-{hi} did not return within {tol:.3g} m of the preferred formation within {dist:.3g} m of travel (closest: {r['deviation']:.3g} m at t = {r['t_best']:.3f} s)"
        if "t_nested" in r:
            msg += (
                f", measured from t = {r['t_nested']:.3f} s, when the split nested in it rejoined"
            )
        return make_verdict("FRM", "violated", None, witness, msg, details)
    judged = [r for r in results if r["restored"]]
    margin = min((dist - r["travel"] for r in judged), default=None)
    inside = sum(1 for r in unjudged if "inside" in r)
    cut = sum(1 for r in unjudged if "t_next_split" in r and "inside" not in r)
    still_open = sum(1 for r in unjudged if "nested_open" in r)
    reasons = _unjudged_reasons(len(unjudged) - cut - inside - still_open, cut, inside, still_open)
    if results and not judged:
        # Rejoins happened but none could be judged: FRM has judged nothing,
        # so it cannot hold, whatever kept each rejoin from being judged.
        msg = f"none of {len(results)} rejoin(s) could be judged{reasons}"
        return make_verdict("FRM", "undecided", None, {"reason": msg}, msg, details)
    if not results:
        msg = "no obstacle was passed (no rejoin): nothing to restore"
    else:
        msg = f"the preferred formation (tolerance {tol:.3g} m) was restored after {len(judged)} rejoin(s) within {dist:.3g} m of travel"
        if margin is not None:
            msg += f" (margin {margin:.3g} m)"
        msg += reasons
        nested = sum(1 for r in results if "t_nested" in r and r["judged"])
        if nested:
            msg += f"; {nested} rejoin(s) judged from when the split nested in them rejoined"
    return make_verdict("FRM", "holds", margin, None, msg, details)


def _unjudged_reasons(strip_end: int, cut: int, inside: int, still_open: int) -> str:
    """Why rejoins were not judged, as a message tail ("" if all were)."""
    parts = [
        (strip_end, "rejoin(s) too close to a strip end to judge"),
        (cut, "rejoin(s) not judged: the group split again (next obstacle) before restoring"),
        (inside, "nested rejoin(s) judged with their enclosing rejoin"),
        (still_open, "rejoin(s) not judged: a split nested in the group never rejoined"),
    ]
    return "".join(f"; {n} {text}" for n, text in parts if n)
