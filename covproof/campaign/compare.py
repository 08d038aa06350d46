"""The paper's second claim on one field: its algorithm against the complete-coverage baseline.

:func:`compare_field` runs the paper's algorithm (and any named variant of
its parameters) and the baseline of Rekleitis et al. (2004) on the same
field and measures each run (:class:`RunSummary`): time until every point is
sensed, time until the sweep ends, distance driven per robot, an energy
proxy and the verdicts of the properties that apply to it. The measures are
documented in docs/baseline.md ("Comparison method").

:class:`ComparisonEvaluator` is the campaign's evaluator for SPD: it
simulates both algorithms on each generated layout and returns the paper's
verdicts plus SPD, so ``covproof check --property SPD`` searches, shrinks
and writes out SPD counterexamples like any other property.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from covproof.layout import Layout
from covproof.params import Params
from covproof.trace import Trace
from covproof.verdicts import CODES, Verdict

#: Grid points of free space whose first sensing time estimates "every point sensed".
SENSED_POINTS = 4000


@dataclass(frozen=True, slots=True)
class RunSummary:
    """One run of the comparison and what it measured.

    Attributes
    ----------
    label
        ``"paper"``, ``"rekleitis2004"`` or a variant's name.
    trace
        The run.
    verdicts
        Of every property that applies to the algorithm (COV, STK, COL for
        both; OVL, CON, FRM, PRM for the paper's; PHY for the baseline).
    t_sensed
        Estimated time, s, at which every point of free space had been
        sensed (within s_t of a robot): the latest first-sensing time over a
        grid of about :data:`SENSED_POINTS` points of free space; ``inf`` if
        some grid point is never sensed.
    t_sweep
        Time of the ``finish`` event, s; ``None`` if the run did not finish.
    distance_mean, distance_max
        Path length driven per robot, m.
    energy
        Energy proxy per robot, mean, in wheel-metres: distance driven plus
        ``D/2`` times the total turn angle (a differential drive of track D
        turning by an angle a moves each wheel D a / 2).
    """

    label: str
    trace: Trace
    verdicts: tuple[Verdict, ...]
    t_sensed: float
    t_sweep: float | None
    distance_mean: float
    distance_max: float
    energy: float
    coverage_curve: list[list[float]] = field(default_factory=list)

    @property
    def algorithm(self) -> str:
        return self.trace.algorithm

    def to_json(self) -> dict[str, Any]:
        return {
            "label": self.label,
            "algorithm": self.algorithm,
            "t_sensed": self.t_sensed if math.isfinite(self.t_sensed) else None,
            "t_sweep": self.t_sweep,
            "distance_mean": self.distance_mean,
            "distance_max": self.distance_max,
            "energy_mean": self.energy,
            "verdicts": {v.code: v.verdict for v in self.verdicts},
            "coverage_curve": self.coverage_curve,
        }


@dataclass(frozen=True, slots=True)
class Comparison:
    """The runs of one field and the speed-ups.

    ``speedup`` is the baseline's sweep time over each paper run's;
    ``free_speedup`` the free-space progress ratio (paper leaders at v
    against the baseline's closed form), ``claimed`` the paper's (v_max
    against v_max/6: 6, when v = v_max).
    """

    layout: Layout
    runs: tuple[RunSummary, ...]
    spd: tuple[Verdict, ...]
    free_speed_paper: float
    free_speed_baseline: float
    claimed: float = 6.0

    @property
    def baseline(self) -> RunSummary:
        return next(r for r in self.runs if r.algorithm == "rekleitis2004")

    def speedup(self, run: RunSummary) -> float | None:
        base = self.baseline.t_sweep
        if base is None or run.t_sweep is None or run.t_sweep <= 0:
            return None
        return base / run.t_sweep

    @property
    def free_speedup(self) -> float:
        return self.free_speed_paper / self.free_speed_baseline

    def to_json(self) -> dict[str, Any]:
        from covproof.verdicts import jsonable

        return jsonable(
            {
                "schema": "covproof.compare/1",
                "layout": self.layout.name,
                "runs": [
                    {**r.to_json(), "speedup": self.speedup(r) if r.algorithm == "paper" else None}
                    for r in self.runs
                ],
                "spd": [v.to_json() for v in self.spd],
                "free_space": {
                    "paper_leader_speed": self.free_speed_paper,
                    "baseline_progress_speed": self.free_speed_baseline,
                    "speedup": self.free_speedup,
                    "claimed_speedup": self.claimed,
                    "claim": "v_max against v_max/6 (paper §3)",
                },
            }
        )


def summarize_run(label: str, trace: Trace) -> RunSummary:
    """Measure one run and check the properties that apply to its algorithm."""
    from covproof.coverage import first_sensed, grid_points
    from covproof.properties import APPLIES, DEFAULT_CODES, check_all

    codes = tuple(c for c in DEFAULT_CODES if trace.algorithm in APPLIES[c])
    verdicts = check_all(trace, codes=codes)
    free = trace.layout.free_space
    pts = grid_points(free, SENSED_POINTS)
    first = first_sensed(trace.positions, trace.times, pts, trace.params.s_t)
    t_sensed = float(first.max()) if len(first) else 0.0
    steps = np.diff(trace.positions, axis=0)
    lengths = np.hypot(steps[..., 0], steps[..., 1])
    per_robot = lengths.sum(axis=0)
    energy = per_robot + trace.params.robot_radius * turning(steps, lengths)
    ends = trace.events_of("finish")
    # COV's own curve (verify shows the same one): computing it again cost a second pass.
    cov = next((v for v in verdicts if v.code == "COV"), None)
    curve = (cov.details or {}).get("coverage_over_time", []) if cov is not None else []
    return RunSummary(
        label,
        trace,
        verdicts,
        t_sensed,
        float(ends[0].t) if ends else None,
        float(per_robot.mean()),
        float(per_robot.max()),
        float(energy.mean()),
        curve,
    )


def turning(steps: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """Total absolute heading change per robot, rad, over its moving segments."""
    out = np.zeros(steps.shape[1])
    for i in range(steps.shape[1]):  # per robot, vectorised over its segments
        moving = steps[lengths[:, i] > 1e-9, i]
        if len(moving) < 2:
            continue
        heading = np.arctan2(moving[:, 1], moving[:, 0])
        turn = np.angle(np.exp(1j * np.diff(heading)))
        out[i] = float(np.abs(turn).sum())
    return out


def compare_field(
    params: Params, layout: Layout, variants: tuple[tuple[str, Params], ...] = ()
) -> Comparison:
    """Run the paper's algorithm (and each variant) and the baseline on ``layout``."""
    from covproof.baseline import free_speed, simulate_baseline
    from covproof.model import simulate
    from covproof.properties import judge_spd

    runs = [summarize_run("paper", simulate(params, layout))]
    for name, p in variants:
        runs.append(summarize_run(name, simulate(p, layout)))
    base = summarize_run("rekleitis2004", simulate_baseline(params, layout))
    runs.append(base)
    spd = tuple(
        judge_spd(r.trace, next(v for v in r.verdicts if v.code == "COV"), base.trace)
        for r in runs
        if r.algorithm == "paper"
    )
    return Comparison(layout, tuple(runs), spd, params.v, free_speed(params))


@dataclass(frozen=True, slots=True)
class ComparisonEvaluator:
    """Campaign evaluator: the paper's verdicts on ``codes`` plus SPD against the baseline (picklable)."""

    codes: tuple[str, ...] = CODES

    def __call__(self, params: Params, layout: Layout) -> tuple[Verdict, ...]:
        from covproof.model import simulate

        return self.judge(simulate(params, layout))

    def judge(self, trace: Trace) -> tuple[Verdict, ...]:
        """The verdicts of one paper run (:meth:`__call__` without the simulation).

        A replay that has the paper's trace already judges it here instead of
        simulating it a second time.
        """
        from covproof.baseline import simulate_baseline
        from covproof.properties import check_all, check_cov, judge_spd

        params, layout = trace.params, trace.layout
        # PRM always, as evaluate_layout does: its run items decide inside/outside.
        own = tuple(dict.fromkeys((*(c for c in self.codes if c != "SPD"), "PRM")))
        verdicts = list(check_all(trace, codes=own)) if own else []
        if "SPD" in self.codes:
            cov = next((v for v in verdicts if v.code == "COV"), None) or check_cov(
                trace, time_points=0
            )
            verdicts.append(judge_spd(trace, cov, simulate_baseline(params, layout)))
        return tuple(verdicts)


def uses_baseline(codes: tuple[str, ...]) -> bool:
    """Whether a campaign over ``codes`` needs :class:`ComparisonEvaluator`."""
    return "SPD" in codes
