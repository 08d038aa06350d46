"""Mutation testing of the checkers (issue 17): mutmut 3, one module group at a time.

Why a staging tree: ``properties/`` is installed as ``covproof.properties``
(``package-dir`` in pyproject). mutmut names a mutant after its file path
(``properties.cov.x_check_cov__mutmut_1``) and its trampoline compares that
with the function's ``__module__`` (``covproof.properties.cov``), so run in
the repository every mutant of ``properties/`` would silently "survive".
This script lays out ``mutation-work/<group>/`` with ``covproof/`` holding
``properties/`` and ``generators/`` at their import paths, a copy of
``tests/`` and a ``pyproject.toml`` whose ``[tool.mutmut]`` mutates only the
group's files with only the group's tests, then runs mutmut there.

Usage (from the repository root, with ``pip install -e '.[mutation]'``)::

    nice -n 19 .venv/bin/python tools/mutation.py run cov      # ~ see docs/testing.md
    .venv/bin/python tools/mutation.py results cov             # survivors
    .venv/bin/python tools/mutation.py show cov MUTANT         # a mutant's diff
    .venv/bin/python tools/mutation.py score cov               # killed / survived / ...
    nice -n 19 .venv/bin/python tools/mutation.py run cov --ref main   # the baseline

A re-run continues where the last stopped (mutmut keeps its results in
``mutation-work/<group>/mutants/``); ``--fresh`` starts over.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
WORK = ROOT / "mutation-work"

#: Module groups: files to mutate (at their import path) and the tests that judge them.
GROUPS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "cov": (
        (
            "covproof/properties/cov.py",
            "covproof/coverage/certify.py",
            "covproof/coverage/simplify.py",
        ),
        (
            "tests/test_coverage.py",
            "tests/test_prop_cov.py",
            "tests/test_coverage_chunks.py",
            "tests/test_cov_allowances.py",
            "tests/test_prop_cov_report.py",
        ),
    ),
    # The COV core one file at a time (a re-run with mutant names re-runs them
    # all, so a group is what lets a long run continue where it stopped).
    "certify": (
        ("covproof/coverage/certify.py",),
        (
            "tests/test_cov_allowances.py",
            "tests/test_coverage.py",
            "tests/test_prop_cov.py",
            "tests/test_coverage_chunks.py",
            "tests/test_prop_cov_report.py",
        ),
    ),
    "simplify": (
        ("covproof/coverage/simplify.py",),
        (
            "tests/test_simplify_bound.py",
            "tests/test_coverage.py",
            "tests/test_cov_allowances.py",
        ),
    ),
    "chain": (
        ("covproof/properties/chain.py",),
        (
            "tests/test_prop_ovl.py",
            "tests/test_prop_con.py",
            "tests/test_prop_boundaries.py",
            "tests/test_prop_contract.py",
        ),
    ),
    "sight": (
        ("covproof/properties/sight.py",),
        (
            "tests/test_sight_pieces.py",
            "tests/test_prop_los.py",
            "tests/test_prop_con.py",
            "tests/test_prop_boundaries.py",
        ),
    ),
    "collision": (
        ("covproof/properties/collision.py",),
        ("tests/test_prop_col_brute.py", "tests/test_prop_col.py", "tests/test_prop_boundaries.py"),
    ),
    "progress": (
        ("covproof/properties/progress.py",),
        ("tests/test_prop_stk.py", "tests/test_prop_boundaries.py"),
    ),
    "restore": (
        ("covproof/properties/restore.py",),
        ("tests/test_prop_frm.py", "tests/test_prop_boundaries.py"),
    ),
    "preconditions": (
        ("covproof/properties/preconditions.py",),
        ("tests/test_prop_prm.py", "tests/test_prop_boundaries.py"),
    ),
    "common": (
        ("covproof/properties/common.py",),
        (
            "tests/test_prop_common.py",
            "tests/test_prop_boundaries.py",
            "tests/test_prop_stk.py",
            "tests/test_prop_frm.py",
            "tests/test_prop_los.py",
            "tests/test_prop_con.py",
            "tests/test_prop_col.py",
            "tests/test_prop_contract.py",
        ),
    ),
}


#: Tests left out of every group: they guard memory and speed, not verdicts,
#: and cost more than all others together per surviving mutant.
DESELECT = ("tests/test_coverage_chunks.py::test_a_robot_chattering_for_long_is_certified",)

#: More tests left out of one group, for time: ``certify`` has about 600
#: mutants whose survivors would each cost the 12 s of these three (two GEOS-trap
#: regressions and a 30-example hypothesis sample; the 25-example dense
#: comparison stays). docs/testing.md says what was run with them.
GROUP_DESELECT: dict[str, tuple[str, ...]] = {
    "simplify": (
        "tests/test_coverage.py::test_dense_zigzag_gives_no_false_holds",
        "tests/test_coverage.py::test_geos_trap_does_not_fool_the_certification",
    ),
    "certify": (
        "tests/test_coverage.py::test_dense_zigzag_gives_no_false_holds",
        "tests/test_coverage.py::test_geos_trap_does_not_fool_the_certification",
        "tests/test_prop_cov.py::test_both_verdicts_occur_in_a_fixed_sample",
    ),
}


#: Staged ``tests/conftest.py``: mutmut hands pytest a mutant's tests in set
#: order and stops at the first failure, so a killed mutant costs the tests
#: run before the killing one. Running the fastest first (durations from
#: mutmut's stats run) makes most kills take well under a second.
FASTEST_FIRST = """

# Added by tools/mutation.py when staging: run the fastest tests first.
def pytest_collection_modifyitems(items):
    import json
    from pathlib import Path

    stats = Path("mutmut-stats.json")
    if not stats.exists():
        return
    took = json.loads(stats.read_text("utf-8")).get("duration_by_test", {})
    items.sort(key=lambda item: took.get(item.nodeid, 0.0))
"""


def source_tree(ref: str | None) -> Path:
    """The repository at ``ref`` (extracted with ``git archive``), or the working tree."""
    if ref is None:
        return ROOT
    out = WORK / f".src-{ref}"
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir(parents=True)
    archive = subprocess.run(
        ["git", "archive", ref], cwd=ROOT, check=True, capture_output=True
    ).stdout
    subprocess.run(["tar", "-x", "-C", str(out)], input=archive, check=True)
    return out


def stage_dir(group: str, ref: str | None) -> Path:
    return WORK / (group if ref is None else f"{group}@{ref}")


def stage(group: str, fresh: bool, ref: str | None = None) -> Path:
    """Lay out ``mutation-work/<group>[@ref]`` (sources at their import paths, tests, config)."""
    files, tests = GROUPS[group]
    src = source_tree(ref)
    where = stage_dir(group, ref)
    if fresh and where.exists():
        shutil.rmtree(where)
    where.mkdir(parents=True, exist_ok=True)
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", ".hypothesis")
    for name in ("covproof", "tests"):
        shutil.rmtree(where / name, ignore_errors=True)
    shutil.copytree(src / "covproof", where / "covproof", ignore=ignore)
    shutil.copytree(src / "properties", where / "covproof" / "properties", ignore=ignore)
    shutil.copytree(src / "generators", where / "covproof" / "generators", ignore=ignore)
    shutil.copytree(src / "tests", where / "tests", ignore=ignore)
    # Appended, not written over: the project's conftest compiles the engine
    # once per session (else the first simulating test compiles it inside a
    # mutant's run, and CLI tests read the compile notice).
    conftest = where / "tests" / "conftest.py"
    conftest.write_text(conftest.read_text("utf-8") + FASTEST_FIRST, "utf-8")
    selected = sorted({str(p.relative_to(where)) for t in tests for p in where.glob(t)})
    left_out = DESELECT + GROUP_DESELECT.get(group, ())
    selected += [f"--deselect={d}" for d in left_out if d.split("::")[0] in selected]
    base = (src / "pyproject.toml").read_text("utf-8")
    base = drop_section(base, "[tool.mutmut]")  # the repository's own section is replaced
    config = {
        "source_paths": ["covproof"],
        "only_mutate": list(files),
        "pytest_add_cli_args_test_selection": selected,
        "pytest_add_cli_args": ["-p", "no:cacheprovider", "-q"],
        "use_git_change_detection": False,
        "timeout_multiplier": 10.0,
        "timeout_constant": 5.0,
    }
    lines = ["[tool.mutmut]"] + [f"{k} = {json.dumps(v)}" for k, v in config.items()]
    text = base.rstrip() + "\n\n" + "\n".join(lines) + "\n"
    (where / "pyproject.toml").write_text(text, "utf-8")
    return where


def drop_section(toml: str, header: str) -> str:
    """``toml`` without the table ``header`` (up to the next table header)."""
    out, skipping = [], False
    for line in toml.splitlines(keepends=True):
        if line.startswith("["):
            skipping = line.strip() == header
        if not skipping:
            out.append(line)
    return "".join(out)


def mutmut(where: Path, *args: str) -> int:
    """Run the mutmut of this interpreter in ``where``."""
    exe = Path(sys.executable).with_name("mutmut")
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    return subprocess.call([str(exe), *args], cwd=where, env=env)


def score(where: Path) -> dict[str, int]:
    """Counts per mutmut status, from ``mutmut export-cicd-stats``."""
    mutmut(where, "export-cicd-stats")
    stats = json.loads((where / "mutants" / "mutmut-cicd-stats.json").read_text("utf-8"))
    return {k: v for k, v in stats.items() if isinstance(v, int)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("command", choices=("run", "results", "show", "score", "stage"))
    parser.add_argument("group", choices=sorted(GROUPS))
    parser.add_argument("mutants", nargs="*", help="mutant names (run, show)")
    parser.add_argument("--fresh", action="store_true", help="discard earlier results")
    parser.add_argument("--ref", help="mutate this git ref (e.g. main) instead of the working tree")
    args = parser.parse_intermixed_args(argv)
    where = stage_dir(args.group, args.ref)
    if args.command in ("run", "stage"):
        where = stage(args.group, args.fresh, args.ref)
        if args.command == "stage":
            return 0
        return mutmut(where, "run", "--max-children", "1", *args.mutants)
    if args.command == "results":
        return mutmut(where, "results")
    if args.command == "show":
        return max((mutmut(where, "show", m) for m in args.mutants), default=0)
    print(json.dumps(score(where)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
