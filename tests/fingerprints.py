"""Trace fingerprints of the named scenarios: proof that a refactor kept behaviour.

A fingerprint is the SHA-256 of the trace JSON exactly as ``save_trace``
writes it, plus the event list and sample count (so a mismatch says where
the runs part). The cases are every named scenario on the reference setting,
figure4 with N = 9 and N = 11, and the fixed generated layouts under
``tests/data/fingerprint_layouts/`` (stored as files, so a change to the
generators does not change them).

Usage::

    python tests/fingerprints.py --record   # write tests/data/fingerprints.json
    python tests/fingerprints.py            # compare; exit 1 and list any difference
    python tests/fingerprints.py --dump DIR      # save every case's events and positions
    python tests/fingerprints.py --against DIR   # events exactly, positions within 1e-9 m

The SHA mode asks for the same bits. The ``--against`` mode asks for the same
model: every case's events (kinds, robots, times to 1e-6 s, data) exactly as
dumped, the same number of samples, and every sampled position within
``POSITION_TOL`` of the dumped one; it prints the largest position
difference per case (a compiled kernel may round differently from GEOS).

Record before touching engine code, compare after. A change that is meant
to change the model re-records, and says so in its commit message.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import sys
from collections.abc import Iterator
from pathlib import Path

HERE = Path(__file__).resolve().parent
STORE = HERE / "data" / "fingerprints.json"
LAYOUTS = HERE / "data" / "fingerprint_layouts"
#: Largest position difference (m) the ``--against`` mode accepts.
POSITION_TOL = 1e-9


def cases() -> Iterator[tuple[str, object, object]]:
    """``(name, params, layout)`` for every fingerprinted run."""
    from covproof.layout import load_layout
    from covproof.model import SCENARIOS
    from covproof.params import Params

    reference = Params()
    for name, make in SCENARIOS.items():
        yield name, reference, make(reference)
    for n in (9, 11):
        p = reference.with_(N=n)
        yield f"figure4-N{n}", p, SCENARIOS["figure4"](p)
    for path in sorted(LAYOUTS.glob("*.geojson")):
        yield path.stem, reference, load_layout(path)


def fingerprint(params: object, layout: object) -> dict[str, object]:
    """The fingerprint of one run."""
    from covproof.model import simulate

    trace = simulate(params, layout)  # type: ignore[arg-type]
    doc = trace.to_json()
    # ``mode`` events annotate what the robots do (covproof.model.modes); they
    # are derived from the state, not part of it: the model's behaviour is the
    # rest, so they stay out of the fingerprint.
    doc["events"] = [e for e in doc["events"] if e["kind"] != "mode"]
    text = json.dumps(doc, sort_keys=True)
    return {
        "sha256": hashlib.sha256(text.encode()).hexdigest(),
        "samples": len(trace.times),
        "events": [
            f"{e.t:.6f} {e.kind} {list(e.robots)}" for e in trace.events if e.kind != "mode"
        ],
    }


def run_case(params: object, layout: object) -> tuple[list[str], object, object]:
    """One run's model-level content: event lines (no ``mode`` events), times, positions."""
    import numpy as np

    from covproof.model import simulate

    trace = simulate(params, layout)  # type: ignore[arg-type]
    events = [
        f"{e.t:.6f} {e.kind} {list(e.robots)} {json.dumps(e.data, sort_keys=True, default=str)}"
        for e in trace.events
        if e.kind != "mode"
    ]
    return events, np.asarray(trace.times), np.asarray(trace.positions)


def dump(folder: Path) -> int:
    """Save every case's events, times and positions under ``folder``."""
    import numpy as np

    folder.mkdir(parents=True, exist_ok=True)
    count = 0
    for name, p, lay in cases():
        events, times, positions = run_case(p, lay)
        np.savez(folder / f"{name}.npz", times=times, positions=positions)
        (folder / f"{name}.events.json").write_text(json.dumps(events, indent=0) + "\n")
        count += 1
    return count


def compare_runs(
    name: str, old: tuple[list[str], object, object], new: tuple[list[str], object, object]
) -> tuple[float, str | None]:
    """Largest position difference (m) of one case, and what breaks "same model" (or None)."""
    import numpy as np

    (ev_a, t_a, x_a), (ev_b, t_b, x_b) = old, new
    if ev_a != ev_b:
        first = next(
            (
                f"event {i}: {x!r} -> {y!r}"
                for i, (x, y) in enumerate(zip(ev_a, ev_b, strict=False))
                if x != y
            ),
            f"events {len(ev_a)} -> {len(ev_b)}",
        )
        return math.inf, f"{name}: events differ ({first})"
    if np.shape(x_a) != np.shape(x_b):
        return math.inf, f"{name}: samples {len(t_a)} -> {len(t_b)}"
    worst = float(np.abs(np.asarray(x_a) - np.asarray(x_b)).max(initial=0.0))
    worst_t = float(np.abs(np.asarray(t_a) - np.asarray(t_b)).max(initial=0.0))
    if worst > POSITION_TOL or worst_t > POSITION_TOL:
        return worst, f"{name}: positions differ by {worst:.3g} m, times by {worst_t:.3g} s"
    return worst, None


def against(folder: Path) -> int:
    """Compare every case with the runs dumped under ``folder``; print per-case maxima."""
    import numpy as np

    failures = 0
    for name, p, lay in cases():
        stored = folder / f"{name}.npz"
        if not stored.exists():
            print(f"{name}: not in {folder} (dump it first with --dump)")
            failures += 1
            continue
        with np.load(stored) as z:
            old = (
                json.loads((folder / f"{name}.events.json").read_text()),
                z["times"],
                z["positions"],
            )
        worst, problem = compare_runs(name, old, run_case(p, lay))
        print(problem or f"{name}: same events, max position difference {worst:.3g} m")
        failures += problem is not None
    return 1 if failures else 0


def compute() -> dict[str, dict[str, object]]:
    """Fingerprints of every case, by name."""
    return {name: fingerprint(p, lay) for name, p, lay in cases()}


def differences(old: dict, new: dict) -> list[str]:
    """One line per case whose fingerprint changed, naming the first differing event."""
    lines = []
    for name in sorted(set(old) | set(new)):
        a, b = old.get(name), new.get(name)
        if a is None or b is None:
            lines.append(f"{name}: {'new case' if a is None else 'case gone'}")
        elif a["sha256"] != b["sha256"]:
            first = next(
                (
                    f"event {i}: {x!r} -> {y!r}"
                    for i, (x, y) in enumerate(zip(a["events"], b["events"], strict=False))
                    if x != y
                ),
                f"events {len(a['events'])} -> {len(b['events'])}, "
                f"samples {a['samples']} -> {b['samples']}",
            )
            lines.append(f"{name}: trace differs ({first})")
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--record", action="store_true", help="write the store instead of comparing"
    )
    parser.add_argument("--dump", type=Path, metavar="DIR", help="save events and positions")
    parser.add_argument(
        "--against", type=Path, metavar="DIR", help="compare with a --dump (same model)"
    )
    args = parser.parse_args(argv)
    if args.dump is not None:
        print(f"dumped {dump(args.dump)} runs in {args.dump}")
        return 0
    if args.against is not None:
        return against(args.against)
    new = compute()
    if args.record:
        STORE.write_text(json.dumps(new, indent=1, sort_keys=True) + "\n")
        print(f"recorded {len(new)} fingerprints in {STORE}")
        return 0
    diffs = differences(json.loads(STORE.read_text()), new)
    for line in diffs:
        print(line)
    print(f"{len(new) - len(diffs)} of {len(new)} fingerprints identical")
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main())
