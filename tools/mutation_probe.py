"""In-process mutation probe: one function's mutmut mutants against test functions (issue 17).

``tools/mutation.py`` runs mutmut proper (a pytest run per mutant, minutes to
hours per module on the shared machine). This probe answers a narrower
question in seconds to minutes: which mutants of *one function* survive a
given set of test functions. It uses mutmut's own mutation generator, so a
mutant's number is the number ``tools/mutation.py show`` gives it, swaps
each mutant in for the function (in its module and in every module that
imported it by name), and calls the tests' functions directly with their
``parametrize`` cases (tests that need fixtures are skipped; a mutant running
past ``--limit`` seconds counts as a timeout).

Limits: a mutant's globals are a copy of the module's, so a test that
monkeypatches a module constant does not reach it (apply such mutants by
hand); objects created at import time (dataclass methods, defaults) are not
swapped. Survivors are candidates for the classification in
docs/testing.md, not a mutmut score.

Usage (from the repository root)::

    .venv/bin/python tools/mutation_probe.py probe covproof.coverage.simplify _first_level \\
        --tests test_simplify_bound
    .venv/bin/python tools/mutation_probe.py show covproof.coverage.simplify _first_level 25,32
"""

from __future__ import annotations

import argparse
import ast
import difflib
import importlib
import inspect
import itertools
import signal
import sys
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def mutants_of(modname: str, funcname: str) -> Iterator[tuple[int, str, str]]:
    """``(number, mutated source, original source)`` of every mutant of a top-level function."""
    import libcst as cst
    from mutmut.mutation.file_mutation import (
        create_mutations,
        deep_replace,
        group_by_top_level_node,
    )

    path = importlib.import_module(modname).__file__
    code = Path(path).read_text("utf-8")
    _, mutations, _, _ = create_mutations(path, code)
    for fn, muts in group_by_top_level_node(mutations).items():
        # Module-level statements (constants) have no name; a class is probed whole.
        name = getattr(getattr(fn, "name", None), "value", None)
        if name != funcname:
            continue
        orig = cst.Module(body=[fn]).code
        for i, mu in enumerate(muts):
            new = deep_replace(fn, mu.original_node, mu.mutated_node)
            yield i + 1, cst.Module(body=[new]).code, orig


def test_calls(testmods: list[str]) -> list[Callable[[], None]]:
    """Every test function of the modules, once per ``parametrize`` case, as a call."""
    sys.path.insert(0, str(ROOT / "tests"))
    out: list[Callable[[], None]] = []
    for name in testmods:
        mod = importlib.import_module(name)
        for fname, f in vars(mod).items():
            if not fname.startswith("test_") or not callable(f):
                continue
            grids = []
            for m in getattr(f, "pytestmark", []):
                if m.name != "parametrize":
                    continue
                names = m.args[0]
                names = [n.strip() for n in names.split(",")] if isinstance(names, str) else names
                rows = [v if len(names) > 1 else (v,) for v in m.args[1]]
                grids.append([dict(zip(names, getattr(v, "values", v), strict=True)) for v in rows])
            params = set(inspect.signature(f).parameters)
            for combo in itertools.product(*grids):
                kw = {k: v for part in combo for k, v in part.items()}
                if params <= set(kw):  # else it needs a fixture
                    out.append(lambda f=f, kw=kw: f(**kw))
    return out


class _Timeout(Exception):
    pass


try:
    from _pytest.outcomes import Failed as _PytestFailed
except ImportError:  # pragma: no cover - pytest is a test dependency

    class _PytestFailed(Exception):  # type: ignore[no-redef]
        pass


def _raise_timeout(*_: object) -> None:
    raise _Timeout


def probe(modname: str, funcname: str, check: Callable[[], None], limit: int) -> dict[int, str]:
    """Status of each mutant: killed (an assertion failed), survived, timeout or error:<type>."""
    mod = importlib.import_module(modname)
    orig = getattr(mod, funcname)
    signal.signal(signal.SIGALRM, _raise_timeout)
    status: dict[int, str] = {}
    for i, src, _ in mutants_of(modname, funcname):
        ns = dict(mod.__dict__)
        holders = [
            (m, k)
            for m in list(sys.modules.values())
            for k, v in list(getattr(m, "__dict__", {}).items())
            if v is orig
        ]
        try:
            exec(compile(src, f"<{funcname} mutant {i}>", "exec"), ns)
            for m, k in holders:
                setattr(m, k, ns[funcname])
            signal.alarm(limit)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                check()
            status[i] = "survived"
        except (AssertionError, _PytestFailed):  # pytest.raises / pytest.fail count too
            status[i] = "killed"
        except _Timeout:
            status[i] = "timeout"
        except Exception as e:  # a crash fails the test as surely as an assertion
            status[i] = f"error:{type(e).__name__}"
        finally:
            signal.alarm(0)
            for m, k in holders:
                setattr(m, k, orig)
    return status


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("command", choices=("probe", "show"))
    parser.add_argument("module")
    parser.add_argument("functions", help="comma-separated top-level function names, or ALL")
    parser.add_argument("numbers", nargs="?", help="show: comma-separated mutant numbers")
    parser.add_argument("--tests", default="", help="comma-separated test modules (probe)")
    parser.add_argument("--limit", type=int, default=30, help="seconds per mutant (probe)")
    args = parser.parse_args(argv)
    funcs = args.functions.split(",")
    if funcs == ["ALL"]:
        path = importlib.import_module(args.module).__file__
        tree = ast.parse(Path(path).read_text("utf-8"))
        funcs = [n.name for n in tree.body if isinstance(n, ast.FunctionDef)]
    if args.command == "show":
        want = {int(x) for x in (args.numbers or "").split(",") if x}
        for fn in funcs:
            for i, src, orig in mutants_of(args.module, fn):
                if want and i not in want:
                    continue
                diff = difflib.unified_diff(orig.splitlines(), src.splitlines(), lineterm="", n=0)
                lines = [d.strip() for d in diff if d[:1] in "+-" and d[:3] not in ("+++", "---")]
                print(f"{fn} {i}: " + " | ".join(lines))
        return 0
    calls = test_calls([t for t in args.tests.split(",") if t])

    def check() -> None:
        for call in calls:
            call()

    check()  # the unmutated code must pass
    for fn in funcs:
        status = probe(args.module, fn, check, args.limit)
        counts = {s: sum(v == s for v in status.values()) for s in sorted(set(status.values()))}
        survived = [i for i, v in status.items() if v == "survived"]
        print(f"{fn}: {len(status)} mutants {counts}; survived {survived}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
