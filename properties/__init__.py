"""Certified property checks over a trace (DESIGN.md, "Verdicts").

One checker per property, each a function from a :class:`~covproof.trace.Trace`
to a frozen :class:`~covproof.verdicts.Verdict`: ``holds`` with a margin,
``violated`` with a witness, or ``undecided`` with the reason and how to
refine. Definitions, tolerances and defaults: ``docs/properties.md``.

>>> from covproof.properties import check_all          # doctest: +SKIP
>>> for v in check_all(trace): print(v.code, v.verdict, v.margin)
"""

from __future__ import annotations

from collections.abc import Callable

from covproof.properties.chain import check_con, check_los, check_ovl, los_bound
from covproof.properties.collision import check_col
from covproof.properties.common import TraceDataError, model_limit_stop
from covproof.properties.cov import check_cov
from covproof.properties.physical import check_phy, physical_free_space
from covproof.properties.preconditions import (
    LAYOUT_KEYS,
    RUN_KEYS,
    check_prm,
    layout_outside,
    outside_preconditions,
    paper_min_spacing,
    verdict_outside,
)
from covproof.properties.progress import check_stk
from covproof.properties.restore import check_frm
from covproof.properties.speed import check_spd, judge_spd, not_applicable, sweep_end
from covproof.properties.story import (
    attach_story,
    describe_robot,
    nearest_passes,
    robot_state,
    short_story,
    story_lines,
)
from covproof.trace import Trace
from covproof.verdicts import CODES, Verdict

#: The checker of each property code, in :data:`~covproof.verdicts.CODES` order.
PROPERTY_CHECKERS: dict[str, Callable[[Trace], Verdict]] = {
    "COV": check_cov,
    "OVL": check_ovl,
    "CON": check_con,
    "LOS": check_los,
    "STK": check_stk,
    "COL": check_col,
    "FRM": check_frm,
    "PRM": check_prm,
    "PHY": check_phy,
    "SPD": check_spd,
}

assert tuple(PROPERTY_CHECKERS) == CODES

#: The algorithms each property is a promise of; on any other algorithm's trace
#: the verdict is ``not applicable``. The baseline keeps no chain, no zigzag and
#: no paper preconditions; the paper's algorithm does not cover physically.
APPLIES: dict[str, tuple[str, ...]] = {
    "COV": ("paper", "rekleitis2004"),
    "OVL": ("paper",),
    "CON": ("paper",),
    "LOS": ("paper",),
    "STK": ("paper", "rekleitis2004"),
    "COL": ("paper", "rekleitis2004"),
    "FRM": ("paper",),
    "PRM": ("paper",),
    "PHY": ("rekleitis2004",),
    "SPD": ("paper",),
}

#: Why a property does not apply to an algorithm (the verdict's message).
NOT_APPLICABLE_WHY: dict[str, str] = {
    "OVL": "the baseline keeps no chain of overlapping sensor discs",
    "CON": "the baseline keeps no chain of sensed neighbours (its leaders keep line of sight only)",
    "FRM": "the baseline has no preferred formation to restore",
    "LOS": "the baseline keeps no chain of sensed neighbours whose sight must be restored",
    "PRM": "the paper's preconditions (1), d < s_r, obstacle diameter bound are about its own algorithm",
    "PHY": "the paper's algorithm promises sensor coverage only (§1: 'not necessarily physically covered')",
    "SPD": "SPD is the paper's claim about its own algorithm against this baseline",
}

#: Checked by default: all but SPD, which runs a second simulation (ask for it by code).
DEFAULT_CODES: tuple[str, ...] = tuple(c for c in CODES if c != "SPD")


def check_all(trace: Trace, codes: tuple[str, ...] = DEFAULT_CODES) -> tuple[Verdict, ...]:
    """Every property's verdict on ``trace``, in :data:`~covproof.verdicts.CODES` order.

    A property that is no promise of the trace's algorithm (:data:`APPLIES`)
    is ``not applicable``, without running its checker.

    Parameters
    ----------
    trace
        The run to check.
    codes
        A subset of the codes to check (still returned in CODES order);
        default :data:`DEFAULT_CODES` (SPD, which simulates the baseline too, on request).
    """
    unknown = set(codes) - set(CODES)
    if unknown:
        raise ValueError(
            f"unknown property code(s): {', '.join(sorted(unknown))}; known: {', '.join(CODES)}"
        )
    verdicts: dict[str, Verdict] = {}
    for code in CODES:
        if code not in codes:
            continue
        if code == "SPD" and "COV" in verdicts:
            # SPD needs COV's verdict: reuse it rather than certify coverage
            # twice (check_spd itself answers "not applicable" off the paper).
            verdicts[code] = check_spd(trace, cov=verdicts["COV"])
        else:
            verdicts[code] = check_one(trace, code)
    # A violated verdict's witness tells what the robots it names were doing.
    return tuple(attach_story(trace, v) for v in verdicts.values())


def check_one(trace: Trace, code: str) -> Verdict:
    """One property's verdict, ``not applicable`` when it is no promise of the trace's algorithm."""
    if trace.algorithm not in APPLIES[code]:
        return not_applicable(
            code, trace, NOT_APPLICABLE_WHY.get(code, "not a promise of this algorithm")
        )
    verdict = PROPERTY_CHECKERS[code](trace)
    stop = (
        model_limit_stop(trace) if code in SWEEP_CODES and verdict.verdict == "violated" else None
    )
    if stop is not None:
        # Free space left after the model stopped says nothing about the algorithm.
        why = stop.data.get("reason", "")
        msg = (
            f"{verdict.message}; but the model stopped the run at t = {stop.t:.3f} s ({why}), "
            "a case it does not model (docs/baseline.md, Limits): undecided"
        )
        witness = {**(verdict.witness or {}), "refine": "no refinement: extend the model"}
        return Verdict(code, "undecided", verdict.margin, witness, msg, verdict.details)
    return verdict


#: Codes about what the sweep covered: a run the model cut short cannot decide them.
SWEEP_CODES = ("COV", "PHY")


__all__ = [
    "APPLIES",
    "DEFAULT_CODES",
    "LAYOUT_KEYS",
    "PROPERTY_CHECKERS",
    "RUN_KEYS",
    "TraceDataError",
    "attach_story",
    "check_all",
    "check_col",
    "check_con",
    "check_cov",
    "check_frm",
    "check_los",
    "check_one",
    "check_ovl",
    "check_phy",
    "check_prm",
    "check_spd",
    "check_stk",
    "describe_robot",
    "judge_spd",
    "layout_outside",
    "los_bound",
    "nearest_passes",
    "not_applicable",
    "outside_preconditions",
    "paper_min_spacing",
    "physical_free_space",
    "robot_state",
    "short_story",
    "story_lines",
    "sweep_end",
    "verdict_outside",
]
