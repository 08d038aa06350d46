"""SPD: the paper's second claim, "the present algorithm performs faster than the complete
coverage strategy" (§3): it finishes its sweep, all free space sensed, before the baseline does.

SPD needs two runs of one field: the paper's algorithm and the baseline of
Rekleitis et al. (2004) (:mod:`covproof.baseline`). :func:`judge_spd` compares
them (it is what ``covproof compare`` and the campaign's comparison evaluator
call); :func:`check_spd` is the one-trace form: on a paper trace it simulates
the baseline on the same parameters and layout, on a baseline trace it is
``not applicable`` (the claim is about the paper's algorithm).

Holds when the paper's run finishes (a ``finish`` event), COV holds, and its
finish time is strictly earlier than the baseline's; margin = baseline time
minus paper time, s. Violated otherwise, with both times. A baseline run
that itself does not finish counts as slower (the paper's run must still
finish with COV). A COV verdict of ``undecided`` makes SPD undecided.
"""

from __future__ import annotations

from covproof.properties.common import make_verdict, model_limit_stop
from covproof.trace import Trace
from covproof.verdicts import Verdict


def sweep_end(trace: Trace) -> float | None:
    """Time of the ``finish`` event, or ``None`` if the run did not finish."""
    ends = trace.events_of("finish")
    return float(ends[0].t) if ends else None


def judge_spd(paper: Trace, paper_cov: Verdict, baseline: Trace) -> Verdict:
    """SPD from the paper's trace, its COV verdict and the baseline's trace on the same field."""
    t_paper, t_base = sweep_end(paper), sweep_end(baseline)
    witness = {"paper_finish": t_paper, "baseline_finish": t_base, "cov": paper_cov.verdict}
    base_txt = f"{t_base:.1f} s" if t_base is not None else "never (it did not finish)"
    if t_paper is None:
        msg = f"the paper's run did not finish its sweep; the baseline finished at {base_txt}"
        return make_verdict("SPD", "violated", None, witness, msg)
    if paper_cov.verdict == "undecided":
        msg = f"paper finished at {t_paper:.1f} s, baseline at {base_txt}, but COV is undecided"
        return make_verdict("SPD", "undecided", None, {**witness, "reason": msg}, msg)
    if paper_cov.verdict == "violated":
        msg = f"the paper's run finished at {t_paper:.1f} s but left free space unsensed (COV violated); baseline {base_txt}"
        return make_verdict("SPD", "violated", None, witness, msg)
    stop = model_limit_stop(baseline)
    if t_base is None and stop is not None:
        msg = (
            f"paper finished at {t_paper:.1f} s; the baseline model stopped at {stop.t:.1f} s on a case "
            f"it does not model ({stop.data.get('reason', '')}), so no comparison"
        )
        return make_verdict("SPD", "undecided", None, {**witness, "reason": msg}, msg)
    if t_base is None:
        # Slower only if it was still going when the paper finished. A trace
        # that ends earlier proves nothing, also when it ends stuck: the
        # baseline model stalling is not Rekleitis et al.'s algorithm being slow.
        if float(baseline.times[-1]) > t_paper:
            msg = f"paper finished at {t_paper:.1f} s with every point sensed; the baseline never finished"
            return make_verdict("SPD", "holds", None, witness, msg)
        how = "stuck" if baseline.events_of("stuck") else "without finishing"
        msg = (
            f"paper finished at {t_paper:.1f} s; the baseline's trace ends at "
            f"{float(baseline.times[-1]):.1f} s {how}, so no comparison"
        )
        return make_verdict("SPD", "undecided", None, {**witness, "reason": msg}, msg)
    margin = t_base - t_paper
    ratio = t_base / t_paper if t_paper > 0 else float("inf")
    if margin > 0:
        msg = f"paper finished at {t_paper:.1f} s with every point sensed, {ratio:.2f}x faster than the baseline ({t_base:.1f} s)"
        return make_verdict("SPD", "holds", margin, witness, msg)
    msg = f"the baseline finished first: {t_base:.1f} s against the paper's {t_paper:.1f} s (x{ratio:.2f})"
    return make_verdict("SPD", "violated", margin, witness, msg)


def check_spd(trace: Trace, cov: Verdict | None = None) -> Verdict:
    """SPD on one trace: simulate the other run (the baseline) on the same field and compare.

    ``cov`` is the trace's COV verdict if the caller has it already (from
    :func:`~covproof.properties.check_one`, which would read a model-limit
    stop as undecided; the paper's model writes none); otherwise it is
    certified here.
    """
    if trace.algorithm != "paper":
        return not_applicable(
            "SPD", trace, "SPD is the paper's claim about its own algorithm against this baseline"
        )
    from covproof.baseline import simulate_baseline
    from covproof.properties.cov import check_cov

    baseline = simulate_baseline(trace.params, trace.layout)
    if cov is None:
        cov = check_cov(trace, time_points=0)
    return judge_spd(trace, cov, baseline)


def not_applicable(code: str, trace: Trace, why: str) -> Verdict:
    """The verdict of a property that is no promise of the trace's algorithm."""
    return make_verdict(
        code,
        "not applicable",
        None,
        {"algorithm": trace.algorithm, "reason": why},
        f"not applicable to {trace.algorithm!r}: {why}",
    )
