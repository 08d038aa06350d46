"""Heavy optional libraries load only for the commands that use them (issue 12).

numba loads only when the engine first builds a World, not on import.

Each command runs in a fresh interpreter (``clikit.loaded_modules``), which
then reports which of the heavy modules ended up in ``sys.modules``.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from clikit import loaded_modules

#: Never needed to simulate a layout or check a trace. (numba itself imports
#: scipy and probes scipy.linalg for BLAS when its compiler starts, so only
#: the heavy scipy modules that cvxpy pulls in count here.)
NOT_FOR_RUNS = (
    "cvxpy",
    "scipy.stats",
    "scipy.sparse",
    "scipy.optimize",
    "sympy",
    "hypothesis",
    "dask",
    "pyproj",
    "jinja2",
)


@pytest.fixture(scope="module")
def trace_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("lazy") / "figure4.json"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "covproof",
            "simulate",
            "--scenario",
            "figure4",
            "--trace",
            str(path),
        ],
        check=True,
        capture_output=True,
    )
    return path


def test_import_covproof_loads_no_optional_library() -> None:
    code = f"import sys, covproof; print([m for m in {NOT_FOR_RUNS + ('rich', 'click')!r} if m in sys.modules])"
    done = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    assert done.stdout.strip() == "[]"


@pytest.mark.parametrize("module", ["covproof", "covproof.model", "covproof.cli.simulate"])
def test_importing_the_model_does_not_load_numba(module: str) -> None:
    # numba (0.6 s to import, more to start its compiler) loads with the first World.
    heavy = ("numba", "llvmlite", "scipy")
    code = f"import sys, {module}; print([m for m in {heavy!r} if m in sys.modules])"
    done = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    assert done.stdout.strip() == "[]"


def test_simulate_loads_none_of_them(tmp_path: Path) -> None:
    out = tmp_path / "t.json"
    args = ["simulate", "--scenario", "figure4", "--trace", str(out)]
    assert loaded_modules(args, NOT_FOR_RUNS) == set()
    assert out.exists()
    # the picture needs the SVG writer, not the page templates
    svg = tmp_path / "t.svg"
    assert loaded_modules([*args[:3], "--svg", str(svg)], NOT_FOR_RUNS) == set()
    assert svg.exists()


@pytest.mark.parametrize("extra", [[], ["--json"]])
def test_verify_loads_none_of_them(trace_file: Path, extra: list[str]) -> None:
    assert loaded_modules(["verify", *extra, str(trace_file)], NOT_FOR_RUNS) == set()


def test_a_report_loads_sympy_and_jinja2_but_no_solver(trace_file: Path, tmp_path: Path) -> None:
    args = ["report", str(trace_file), "-o", str(tmp_path / "r.html")]
    assert loaded_modules(args, NOT_FOR_RUNS) == {"sympy", "jinja2"}
