"""The complete-coverage baseline's speed next to the paper's algorithm (a script, not a test).

    python benchmarks/bench_baseline.py [--repeat 3]

For each scenario (``benchmark_layout``: 4 strips x 100 m, 10 obstacles;
``figure4``; the embedded default), the best of ``--repeat`` wall times of
``covproof.model.simulate`` (the paper's algorithm, event-driven) and of
``covproof.baseline.simulate_baseline``, with the samples each trace has and
the simulated seconds per wall second. The baseline is planned pass by pass
(numpy over a platoon's robots per pass), so its cost grows with the number
of passes: the field length over 0.27 m, per strip.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

from covproof.baseline import simulate_baseline
from covproof.layout import Layout
from covproof.model import benchmark_layout, default_layout, figure4, simulate
from covproof.params import Params
from covproof.trace import Trace


def best(run: Callable[[], Trace], repeat: int) -> tuple[float, float, Trace]:
    """Best wall time and best CPU time of ``repeat`` runs, and the last trace.

    The CPU time (this process only) is the steadier number on a shared machine.
    """
    walls, cpus, trace = [], [], None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        trace = run()
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    assert trace is not None
    return min(walls), min(cpus), trace


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    params = Params()
    scenarios: dict[str, Layout] = {
        "benchmark": benchmark_layout(params),
        "figure4": figure4(params),
        "default": default_layout(params),
    }
    print("| scenario | algorithm | wall s | CPU s | samples | simulated s | sim s / wall s |")
    print("|---|---|---|---|---|---|---|")
    for name, layout in scenarios.items():
        for label, fn in (("paper", simulate), ("rekleitis2004", simulate_baseline)):
            secs, cpu, trace = best(lambda fn=fn, lay=layout: fn(params, lay), args.repeat)
            sim = float(trace.times[-1])
            print(
                f"| {name} | {label} | {secs:.3f} | {cpu:.3f} | {len(trace.times)} | {sim:.0f} "
                f"| {sim / secs:.0f} |"
            )


if __name__ == "__main__":
    main()
