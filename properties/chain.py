"""OVL and CON: the chain links (i, i+1) at all times.

The distance between two robots moving linearly is a convex function of time
on each sample interval, so its maximum over any sub-interval is at one of
the sub-interval's ends: checking the samples, plus the exact times where a
split exemption starts or ends, finds the largest distance at any time. Line
of sight needs more than samples; :mod:`covproof.properties.sight` solves it
in closed form between samples.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from covproof.properties.common import (
    MAX_LISTED,
    SplitPeriod,
    exempt_mask,
    judge,
    make_verdict,
    positions_at,
    robots_witness,
    split_periods,
    tolerance,
)
from covproof.properties.sight import blocked_sightlines
from covproof.trace import Trace
from covproof.verdicts import Verdict


def link_distance_extremes(trace: Trace) -> tuple[np.ndarray, np.ndarray, list[SplitPeriod]]:
    """The largest distance of each chain link over its non-exempt time, and when.

    Returns ``(dmax, tmax, periods)``: ``dmax[i]`` is the largest distance
    between robots i and i+1 at any time outside the split periods that exempt
    that link (``-inf`` if always exempt); ``tmax[i]`` the time it occurs.
    """
    periods = split_periods(trace)
    n = trace.n_robots
    pos = trace.positions
    if n < 2:
        return np.full(0, -np.inf), np.full(0, np.nan), periods
    gaps = np.hypot(*(pos[:, 1:, :] - pos[:, :-1, :]).transpose(2, 0, 1))  # (K, N-1)
    gaps = np.where(exempt_mask(trace, periods), -np.inf, gaps)
    k = np.argmax(gaps, axis=0)
    dmax = gaps[k, np.arange(n - 1)]
    tmax = trace.times[k].astype(float)
    # The ends of each exemption are non-exempt instants between samples.
    for p in periods:
        i = p.pair[0]
        if p.pair[1] != i + 1 or not 0 <= i < n - 1:
            continue
        for t in (p.t0, p.t1) if p.rejoined else (p.t0,):
            xy = positions_at(trace, t)
            d = float(np.hypot(*(xy[i + 1] - xy[i])))
            if d > dmax[i]:
                dmax[i], tmax[i] = d, t
    return dmax, tmax, periods


def check_ovl(trace: Trace) -> Verdict:
    """OVL: target discs of chain neighbours overlap at all times (|p_i - p_i+1| < 2 s_t).

    The split pair is exempt while split. Margin: the smallest ``2 s_t - distance``.
    """
    bound = 2.0 * trace.params.s_t
    tol = tolerance(trace)
    dmax, tmax, _ = link_distance_extremes(trace)
    live = np.isfinite(dmax)
    if not live.any():
        return make_verdict(
            "OVL",
            "holds",
            None,
            None,
            "no chain link to check (fewer than 2 robots, or always exempt)",
        )
    margins = np.where(live, bound - dmax, np.inf)
    i = int(np.argmin(margins))
    margin = float(margins[i])
    verdict = judge("OVL", margin, tol, strict=True)
    t = float(tmax[i])
    witness = None
    details: dict[str, Any] = {
        "bound": bound,
        "link_margins": [float(m) if np.isfinite(m) else None for m in margins],
    }
    if verdict == "holds":
        msg = f"chain neighbours' target discs overlap at all times: closest to the bound {bound:g} m is robots {i}-{i + 1} at t = {t:.3f} s (distance {dmax[i]:.4f} m, margin {margin:.4g} m)"
    elif verdict == "violated":
        bad = np.flatnonzero(margins < -tol)
        details["violating_links"] = [
            [int(j), int(j + 1), float(dmax[j]), float(tmax[j])] for j in bad[:MAX_LISTED]
        ]
        witness = robots_witness(t, (i, i + 1), distance=float(dmax[i]), bound=bound)
        msg = f"robots {i} and {i + 1} are {dmax[i]:.4f} m apart at t = {t:.3f} s: their target discs (radius s_t = {trace.params.s_t:g} m) do not overlap (need < {bound:g} m)"
    else:
        witness = robots_witness(
            t,
            (i, i + 1),
            distance=float(dmax[i]),
            bound=bound,
            reason="distance equals 2 s_t within rounding",
        )
        msg = f"robots {i} and {i + 1} are {dmax[i]:.6f} m apart at t = {t:.3f} s, equal to 2 s_t = {bound:g} m within {tol:.1e} m: discs touch, overlap undecided (refine: re-run with exact positions or change s_t)"
    return make_verdict("OVL", verdict, margin, witness, msg, details)


def check_con(trace: Trace) -> Verdict:
    """CON: every non-exempt chain link within s_r and in line of sight, at all times;
    every split rejoined.

    Margin: the smallest ``s_r - distance`` over non-exempt time.
    """
    p = trace.params
    tol = tolerance(trace)
    dmax, tmax, periods = link_distance_extremes(trace)
    live = np.isfinite(dmax)
    margins = np.where(live, p.s_r - dmax, np.inf)
    i = int(np.argmin(margins)) if len(margins) else 0
    margin = float(margins[i]) if len(margins) and live.any() else None
    details: dict[str, Any] = {"bound": p.s_r}
    problems: list[tuple[float, dict[str, Any], str]] = []
    # Range.
    if margin is not None and judge("CON", margin, tol, strict=False) == "violated":
        bad = np.flatnonzero(margins < -tol)
        details["range_violations"] = [
            [int(j), int(j + 1), float(dmax[j]), float(tmax[j])] for j in bad[:MAX_LISTED]
        ]
        t = float(tmax[i])
        problems.append(
            (
                t,
                robots_witness(t, (i, i + 1), distance=float(dmax[i]), bound=p.s_r, reason="range"),
                f"robots {i} and {i + 1} are {dmax[i]:.4f} m apart at t = {t:.3f} s, beyond s_r = {p.s_r:g} m",
            )
        )
    # Line of sight, exactly between samples.
    blocked, n_blocked = blocked_sightlines(trace, periods, tol)
    if blocked:
        details["sight_violations"] = [b.to_json() for b in blocked[:MAX_LISTED]]
        details["sight_violation_count"] = n_blocked
        first = min(blocked, key=lambda b: b.t)
        problems.append(
            (
                first.t,
                robots_witness(
                    first.t,
                    first.pair,
                    obstacle=first.obstacle,
                    point=list(first.point),
                    reason="line of sight",
                ),
                f"robots {first.pair[0]} and {first.pair[1]} lose line of sight at t = {first.t:.3f} s: obstacle {first.obstacle} lies on the segment between them",
            )
        )
    # Groups reconnect after every split.
    never = [q for q in periods if not q.rejoined]
    if never:
        q = never[0]
        details["never_rejoined"] = [[q.pair[0], q.pair[1], q.t0] for q in never]
        problems.append(
            (
                q.t0,
                robots_witness(q.t0, q.pair, reason="never rejoined", end=float(trace.times[-1])),
                f"the split of robots {q.pair[0]}-{q.pair[1]} at t = {q.t0:.3f} s never rejoined (trace ends at t = {float(trace.times[-1]):.3f} s)",
            )
        )
    details["splits"] = [
        [q.pair[0], q.pair[1], q.t0, q.t1 if q.rejoined else None] for q in periods
    ]
    if problems:
        # Range first (it carries the margin), then the earliest other problem.
        t, witness, msg = problems[0]
        if len(problems) > 1:
            msg += f" (and {len(problems) - 1} more kind(s) of disconnection)"
        return make_verdict("CON", "violated", margin, witness, msg, details)
    if margin is None:
        return make_verdict("CON", "holds", None, None, "no chain link to check", details)
    t = float(tmax[i])
    boundary = abs(margin) <= tol
    msg = (
        f"every chain link within s_r = {p.s_r:g} m and in line of sight at all times; "
        f"{len(periods)} split(s), all rejoined; tightest: robots {i}-{i + 1} at t = {t:.3f} s, margin {margin:.4g} m"
    )
    if boundary:
        msg += " (links at exactly s_r: the d = s_r boundary case, counted as sensed)"
    return make_verdict("CON", "holds", margin, None, msg, details)
