"""The compiled kernels against the shapely engine, side by side in one run (a script, not a test).

    python benchmarks/bench_kernels.py [--repeat 3] [--markdown] [--skip-n100]

Installs main at ``287cc2f`` (the engine before the kernels) in a temporary
venv as ``bench_toolkit.py`` does, and measures both sides alternately, so
that both see the same machine load:

1. the benchmark scenario (``benchmark_layout``, reference setting),
   ``simulate`` in-process, best of ``--repeat`` (wall and CPU);
2. N = 100 on the wide strip of ``bench_engine.py``, fixed stepping,
   robot-steps per second;
3. ``covproof simulate --scenario figure4 --trace OUT`` end to end, warm cache;
4. per call, each kernel-backed ``World`` method against the shapely code it
   replaced (``tests/shapely_world.py``), replaying the calls a benchmark run
   makes (their arguments recorded from the run).

Both sides must give the same events on the benchmark scenario; the script
says so. The load average is printed with each measure.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import shutil
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

from bench_toolkit import (
    CHILD_DIR,
    REPO,
    best_of,
    command,
    install_old,
    load_average,
    remove_old,
)

#: main just before the compiled kernels.
OLD_REVISION = "287cc2f"

#: Run by either side's python: time the engine in-process, print JSON.
ENGINE_CHILD = """
import json, sys, time
from covproof.layout import make_layout
from covproof.model import benchmark_layout, figure4, regular_polygon, simulate
from covproof.params import Params
which, repeat = sys.argv[1], int(sys.argv[2])
p = Params()
simulate(p, figure4(p))  # warm: imports, and compiled code loaded from the cache
if which == "benchmark":
    layout = benchmark_layout(p)
    run = lambda: simulate(p, layout)
else:
    p = Params(N=100, time_factor=1.0)
    w = p.width
    obs = [regular_polygon((k + 0.5) * w / 6, 8.0 + 3.0 * (k % 2), 1.5, 8) for k in range(6)]
    layout = make_layout((0.0, 0.0, w, 30.0), obs, name="wide-strip")
    run = lambda: simulate(p, layout, jump=False)
best = cpu = float("inf")
for _ in range(repeat):
    tick, tock = time.perf_counter(), time.process_time()
    trace = run()
    best = min(best, time.perf_counter() - tick)
    cpu = min(cpu, time.process_time() - tock)
events = [f"{e.t:.6f} {e.kind} {list(e.robots)}" for e in trace.events if e.kind != "mode"]
print(json.dumps({"seconds": best, "cpu": cpu, "samples": len(trace.times),
                  "n": p.N, "events": events}))
"""

METHODS = (
    "nearest",
    "nearest_points",
    "blocked_segments",
    "sensed_links",
    "first_approach",
    "first_link_change",
    "contour.locate",
    "contour.point_at",
)


def engine(python: Path, which: str, repeat: int) -> dict:
    done = subprocess.run(
        [str(python), "-c", ENGINE_CHILD, which, str(repeat)],
        cwd=CHILD_DIR,
        check=True,
        capture_output=True,
        text=True,
    )
    return json.loads(done.stdout)


def shapely_world_class() -> type:
    """The pre-kernel World (tests/shapely_world.py), loaded from its file."""
    path = REPO / "tests" / "shapely_world.py"
    spec = importlib.util.spec_from_file_location("shapely_world", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module.World


def record_calls() -> tuple[list, dict[str, list]]:
    """The worlds of a benchmark run and every kernel-backed call made on them."""
    import numpy as np

    from covproof.model import benchmark_layout, simulate
    from covproof.model import world as world_module
    from covproof.params import Params

    calls: dict[str, list] = defaultdict(list)
    worlds: list = []
    cls = world_module.World
    originals = {name: getattr(cls, name) for name in METHODS[:6]}
    real_init, real_contour = cls.__init__, cls.contour

    def init(self, obstacles, robot_radius, clearance):
        real_init(self, obstacles, robot_radius, clearance)
        worlds.append((obstacles, robot_radius, clearance))

    def spy(name):
        def method(self, *args, **kwargs):
            copied = tuple(np.array(a, copy=True) if isinstance(a, np.ndarray) else a for a in args)
            calls[name].append((len(worlds) - 1, copied, kwargs))
            return originals[name](self, *args, **kwargs)

        return method

    def contour(self, index):
        c = real_contour(self, index)
        return SpyContour(c, len(worlds) - 1, index, calls)

    try:
        cls.__init__ = init
        for name in originals:
            setattr(cls, name, spy(name))
        cls.contour = contour
        p = Params()
        simulate(p, benchmark_layout(p))
    finally:
        cls.__init__ = real_init
        cls.contour = real_contour
        for name, fn in originals.items():
            setattr(cls, name, fn)
    return worlds, calls


class SpyContour:
    """A Contour that records locate / point_at calls."""

    def __init__(self, contour, world: int, index: int, calls: dict[str, list]):
        self.c, self.world, self.index, self.calls = contour, world, index, calls
        self.length, self.offset, self.ring = contour.length, contour.offset, contour.ring

    def locate(self, point):
        self.calls["contour.locate"].append((self.world, (self.index, point.copy()), {}))
        return self.c.locate(point)

    def point_at(self, s):
        self.calls["contour.point_at"].append((self.world, (self.index, s), {}))
        return self.c.point_at(s)

    def tangent_at(self, s, direction, ds=0.05):
        """As Contour.tangent_at, through the recorded point_at."""
        import numpy as np

        t = self.point_at(s + direction * ds) - self.point_at(s)
        n = float(np.hypot(t[0], t[1]))
        return t / n if n > 0 else np.array([0.0, 1.0])


def replay(worlds: list, calls: dict[str, list], make) -> dict[str, float]:
    """Mean seconds per call of each method, replaying ``calls`` on worlds built by ``make``."""
    built = [make(*w) for w in worlds]
    out = {}
    for name in METHODS:
        todo = calls.get(name, [])
        if not todo:
            continue
        if name.startswith("contour."):
            attr = name.split(".")[1]
            contours = {(w, args[0]): built[w].contour(args[0]) for w, args, _ in todo}
            tick = time.perf_counter()
            for w, (index, arg), _ in todo:
                getattr(contours[(w, index)], attr)(arg)
        else:
            tick = time.perf_counter()
            for w, args, kwargs in todo:
                getattr(built[w], name)(*args, **kwargs)
        out[name] = (time.perf_counter() - tick) / len(todo)
    return out


def per_call(repeat: int) -> list[tuple[str, int, float, float, str]]:
    """(method, calls, shapely us, kernel us, load) for each method, best of ``repeat``."""
    from covproof.model import world as world_module

    worlds, calls = record_calls()
    old_cls = shapely_world_class()
    load = load_average()
    best_old: dict[str, float] = {}
    best_new: dict[str, float] = {}
    for _ in range(repeat):
        for side, make in ((best_old, old_cls), (best_new, world_module.World)):
            for name, sec in replay(worlds, calls, make).items():
                side[name] = min(side.get(name, float("inf")), sec)
    return [
        (name, len(calls[name]), best_old[name] * 1e6, best_new[name] * 1e6, load)
        for name in METHODS
        if name in best_new
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs per measure; the best counts")
    parser.add_argument("--markdown", action="store_true", help="print Markdown tables")
    parser.add_argument("--skip-n100", action="store_true", help="leave out the N = 100 run")
    args = parser.parse_args()

    where = Path(tempfile.mkdtemp(prefix="covproof-kernels-bench-"))
    rows = []
    try:
        old = install_old(OLD_REVISION, where)
        new = Path(sys.executable)  # run this script with the venv of this tree
        for which in ("benchmark", *(() if args.skip_n100 else ("n100",))):
            load = load_average()
            sides = {}
            for _ in range(args.repeat if which == "benchmark" else 1):
                for label, python in (("old", old), ("new", new)):
                    got = engine(python, which, 1)
                    kept = sides.get(label)
                    if kept is None or got["seconds"] < kept["seconds"]:
                        sides[label] = got
            same = sides["old"]["events"] == sides["new"]["events"]
            rows.append((which, sides["old"], sides["new"], load, same))
        trace = where / "figure4.json"
        cli = {}
        for _label, python in (("old", old), ("new", new)):
            command(python, "simulate", "--scenario", "figure4", "--trace", str(trace))()  # warm
        for label, python in (("old", old), ("new", new)):
            cli[label] = best_of(
                command(python, "simulate", "--scenario", "figure4", "--trace", str(trace)),
                args.repeat,
            )
        calls = per_call(args.repeat)
    finally:
        remove_old(where)
        shutil.rmtree(where, ignore_errors=True)
    report(rows, cli, calls, args.markdown)


def report(rows, cli, calls, markdown: bool) -> None:
    stamp = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    print(f"measured {stamp}; old = {OLD_REVISION} (shapely), new = this tree (numba kernels)")
    bar = "|" if markdown else ""
    print(
        f"{bar} measure {bar} old s {bar} new s {bar} old/new {bar} old CPU s {bar} new CPU s {bar} load {bar}"
    )
    if markdown:
        print("|---|---:|---:|---:|---:|---:|---|")
    for which, o, n, load, same in rows:
        if which == "benchmark":
            name = "benchmark scenario, in-process"
        else:
            name = "N = 100 wide strip, fixed stepping"
        print(
            f"{bar} {name} {bar} {o['seconds']:.3f} {bar} {n['seconds']:.3f} {bar} "
            f"{o['seconds'] / n['seconds']:.2f} {bar} {o['cpu']:.3f} {bar} {n['cpu']:.3f} {bar} {load} {bar}"
        )
        if which == "n100":
            rate = lambda s: (s["samples"] - 1) * s["n"] / s["seconds"]  # noqa: E731
            print(
                f"{bar} N = 100 robot-steps/s {bar} {rate(o):.3g} {bar} {rate(n):.3g} {bar} "
                f"{rate(n) / rate(o):.2f} {bar} {bar} {bar} {load} {bar}"
            )
        print(f"  ({which}: events {'identical' if same else 'DIFFER'} between old and new)")
    (ow, oc, load), (nw, nc, _) = cli["old"], cli["new"]
    print(
        f"{bar} covproof simulate --scenario figure4, warm {bar} {ow:.3f} {bar} {nw:.3f} {bar} "
        f"{ow / nw:.2f} {bar} {oc:.3f} {bar} {nc:.3f} {bar} {load} {bar}"
    )
    print()
    print(
        f"{bar} World method {bar} calls per benchmark run {bar} shapely us/call {bar} kernel us/call {bar} speed-up {bar} load {bar}"
    )
    if markdown:
        print("|---|---:|---:|---:|---:|---|")
    for name, count, old_us, new_us, load in calls:
        print(
            f"{bar} {name} {bar} {count} {bar} {old_us:.1f} {bar} {new_us:.1f} {bar} "
            f"{old_us / new_us:.1f} {bar} {load} {bar}"
        )


if __name__ == "__main__":
    main()
