"""How many of `covproof check`'s examples are outside the paper's preconditions, and why.

Evaluates every example ``0 .. K-1`` of the check campaigns of the given seeds
(the same layouts `covproof check --seed S --examples K` draws, reference
setting unless ``--params``) without stopping at a counterexample, and prints
one row per example: obstacles, the layout- and run-level PRM items it breaks,
the properties violated, seconds of simulation. For every refused split it
names the obstacle being passed and the one met, and their gaps (Euclidean and
along the strip), which is what docs/interpretation.md §14 reads
"sparsely spread" from.

    python benchmarks/check_preconditions.py --seeds 1 2 3 --examples 64 --jobs 2
    python benchmarks/check_preconditions.py --sparse corridor   # the layouts before issue 10

With ``--sparse corridor`` the generator draws exactly the layouts it drew
before the split-window reading (the same choices, no window clearance).
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from typing import Any

import shapely

from covproof.campaign.executors import example_buffer, layout_decoder
from covproof.campaign.spec import default_layout_options
from covproof.params import Params, load_params
from covproof.verdicts import CODES


def measure(args: tuple[Params, int, int, str]) -> dict[str, Any]:
    """Simulate and check example ``index`` of campaign ``seed``."""
    from covproof.model import simulate
    from covproof.properties import check_all, verdict_outside

    params, seed, index, sparse = args
    options = replace(default_layout_options(), sparse=sparse)
    layout = layout_decoder(params, options)(example_buffer(seed, index))
    t0 = time.perf_counter()
    trace = simulate(params, layout)
    verdicts = tuple(check_all(trace, codes=tuple(c for c in CODES if c != "SPD")))
    seconds = time.perf_counter() - t0
    prm = next(v for v in verdicts if v.code == "PRM")
    outside = verdict_outside(prm)
    refused = []
    active: dict[int, int] = {}
    for e in trace.events:
        if e.kind == "split":
            active[int(e.data["obstacle"])] = int(e.data["obstacle"])
        elif e.kind == "rejoin":
            active.pop(int(e.data["obstacle"]), None)
        elif e.kind == "split_refused":
            b = int(e.data["obstacle"])
            ob_b = layout.obstacles[b]
            for a in active:
                ob_a = layout.obstacles[a]
                ya0, ya1 = ob_a.bounds[1], ob_a.bounds[3]
                yb0, yb1 = ob_b.bounds[1], ob_b.bounds[3]
                refused.append(
                    {
                        "t": round(e.t, 2),
                        "passing": a,
                        "met": b,
                        "gap": round(float(shapely.distance(ob_a, ob_b)), 2),
                        "y_gap": round(max(yb0 - ya1, ya0 - yb1, 0.0), 2),
                        "size": int(e.data.get("size", 0)),
                    }
                )
    return {
        "seed": seed,
        "index": index,
        "obstacles": len(layout.obstacles),
        "field": [round(v, 2) for v in layout.field.bounds],
        "splits": len(trace.events_of("split")),
        "wkt": [ob.wkt for ob in layout.obstacles],
        "outside": list(outside),
        "violated": [v.code for v in verdicts if v.verdict == "violated" and v.code != "PRM"],
        "seconds": round(seconds, 2),
        "refused": refused,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--examples", type=int, default=64)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--params", help="TOML parameter file (default: the reference setting)")
    ap.add_argument("--json", help="also write the rows to this file")
    ap.add_argument(
        "--sparse",
        default="split-window",
        choices=("split-window", "corridor"),
        help="reading of 'sparsely spread' the layouts are drawn with (corridor: before issue 10)",
    )
    a = ap.parse_args()
    params = load_params(a.params) if a.params else Params()
    tasks = [(params, s, i, a.sparse) for s in a.seeds for i in range(a.examples)]
    with ProcessPoolExecutor(a.jobs) as pool:
        rows = list(pool.map(measure, tasks))
    for r in rows:
        print(json.dumps(r))
    for s in a.seeds:
        for k in sorted({16, a.examples}):
            mine = [r for r in rows if r["seed"] == s and r["index"] < k]
            out = [r for r in mine if r["outside"]]
            reasons: dict[str, int] = {}
            for r in out:
                for name in r["outside"]:
                    reasons[name] = reasons.get(name, 0) + 1
            inside_bad = [r["index"] for r in mine if not r["outside"] and r["violated"]]
            secs = sum(r["seconds"] for r in mine) / max(len(mine), 1)
            print(
                f"seed {s} K={k}: {len(out)}/{len(mine)} outside {reasons}; "
                f"counterexamples inside at {inside_bad}; {secs:.1f} s/example"
            )
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
