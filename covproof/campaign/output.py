"""The files a counterexample leaves behind, so anyone can replay it.

For a counterexample of property ``CODE`` found with seed ``S`` the stem is
``check-seedS-code`` and ``--out`` receives:

- ``STEM.geojson``: the shrunk layout (RFC 7946, opens in GIS tools);
- ``STEM.params.toml``: the parameter set;
- ``STEM.trace.json``: its trace (``covproof.trace/1``) when the default
  evaluator (the engine) was used;
- ``STEM.verdicts.json``: every property's verdict on it;
- ``STEM.svg``: the trace drawn with the verdicts, when :mod:`covproof.report.svg` is there;
- ``test_STEM.py``: a pytest regression that loads the two data files next to it.

The files appear together or not at all: they are written into a hidden
staging folder next to ``--out`` (same file system) and moved in only once
every one of them is complete (:func:`stage_files`); an error or Ctrl-C on
the way removes the staging folder. :func:`check_output_folder` refuses an
unusable ``--out`` before the search starts.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
import textwrap
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from covproof.campaign.spec import CampaignResult, Counterexample, uses_engine
from covproof.errors import InputError
from covproof.io import write_json_atomic, write_text_atomic
from covproof.layout import Layout
from covproof.params import Params, params_to_toml
from covproof.verdicts import CODES, Verdict, jsonable, verdicts_to_json

#: Name patterns of the files of one counterexample (``{stem}``, ``{test}``).
FILE_NAMES = (
    "{stem}.geojson",
    "{stem}.params.toml",
    "{stem}.trace.json",
    "{stem}.verdicts.json",
    "{stem}.svg",
    "{test}.py",
)


#: Suffix of the campaign summary written with them (``check-seedS.campaign.json``).
SUMMARY_SUFFIX = ".campaign.json"


@dataclass(frozen=True, slots=True)
class ReportFiles:
    """Paths written for one counterexample (``None``: not written, see ``notes``)."""

    layout: Path
    params: Path
    verdicts: Path
    test: Path
    trace: Path | None
    svg: Path | None
    notes: tuple[str, ...] = ()
    summary: Path | None = None

    def all(self) -> list[Path]:
        return [
            p
            for p in (
                self.layout,
                self.params,
                self.trace,
                self.verdicts,
                self.svg,
                self.test,
                self.summary,
            )
            if p is not None
        ]


def report_stem(seed: int, code: str) -> str:
    """``check-seed{seed}-{code}``, lower case, safe in file names."""
    return f"check-seed{seed}-{code.lower()}"


def counterexample_stem(cx: Counterexample, seed: int) -> str:
    """The stem of a counterexample's files: :func:`report_stem`, ``-outside`` when it is."""
    stem = report_stem(seed, cx.code)
    return f"{stem}-outside" if cx.outside else stem


def report_names(seed: int, code: str) -> list[str]:
    """The file names a counterexample of ``code`` found with ``seed`` may write.

    Both stems (inside, and ``-outside`` under ``--outside``) and the campaign summary.
    """
    names = []
    for stem in (report_stem(seed, code), f"{report_stem(seed, code)}-outside"):
        test = f"test_{stem.replace('-', '_')}"
        names += [name.format(stem=stem, test=test) for name in FILE_NAMES]
    return [*names, f"check-seed{seed}{SUMMARY_SUFFIX}"]


def check_output_folder(out_dir: str | Path, seed: int) -> None:
    """Refuse an ``--out`` folder the files could not be written to, before any work.

    The folder may not exist yet (it is created), but its nearest existing
    ancestor must be a writable folder; an existing ``--out`` must be a
    writable folder, and no file name a counterexample may write may be
    taken by a folder.

    Raises
    ------
    InputError
        Naming ``--out`` and the fix.
    """
    out = Path(out_dir)
    fix = "pass a writable folder with --out"
    if out.exists() and not out.is_dir():
        raise InputError(str(out), "--out names a file, not a folder", field="--out", fix=fix)
    existing = out
    while not existing.exists():
        if existing.parent == existing:
            break
        existing = existing.parent
    if not existing.is_dir():
        raise InputError(
            str(out), f"{existing} is a file, so --out cannot be created", field="--out", fix=fix
        )
    # Probe by creating a folder, as the write will: os.access says yes to root
    # on read-only file systems and on /proc.
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".covproof-probe.", dir=existing))
    except OSError as exc:
        raise InputError(
            str(out),
            f"the folder {existing} is not writable: {exc.strerror}",
            field="--out",
            fix=fix,
        ) from None
    if out.is_dir():
        for code in (*CODES, "ERR"):
            for name in report_names(seed, code):
                if (out / name).is_dir():
                    raise InputError(
                        str(out / name),
                        "a folder has the name of an output file",
                        field="--out",
                        fix="move it away or pass another folder with --out",
                    )


@contextlib.contextmanager
def stage_files(out_dir: str | Path) -> Iterator[Path]:
    """A staging folder whose files move into ``out_dir`` together, once the block succeeds.

    If ``out_dir`` does not exist the staging folder is renamed to it (one
    atomic step); otherwise each file is moved in by an atomic rename, after
    checking that none of them is blocked. On any error (or Ctrl-C) inside
    the block the staging folder is removed and ``out_dir`` is untouched.
    """
    out = Path(out_dir)
    parent = out.parent if str(out.parent) else Path(".")
    try:
        parent.mkdir(parents=True, exist_ok=True)
        stage = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".partial", dir=parent))
    except OSError as exc:
        raise InputError(
            str(out),
            f"cannot create the output folder: {exc.strerror}",
            field="--out",
            fix="pass a writable folder with --out",
        ) from None
    try:
        yield stage
        os.chmod(stage, 0o777 & ~_umask())  # mkdtemp makes it private
        if not out.exists():
            os.rename(stage, out)
            return
        names = sorted(p.name for p in stage.iterdir())
        for name in names:
            if (out / name).is_dir():
                raise InputError(
                    str(out / name),
                    "a folder has the name of an output file; nothing was written",
                    field="--out",
                    fix="move it away or pass another folder with --out",
                )
        for name in names:
            os.replace(stage / name, out / name)
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def replay(params: Params, layout: Layout, evaluator: Any) -> tuple[Any, tuple[Verdict, ...]]:
    """``(trace or None, verdicts)`` of one layout: the trace only with the default evaluator."""
    if uses_engine(evaluator):
        from covproof.model import simulate
        from covproof.properties import check_all

        trace = simulate(params, layout)
        return trace, tuple(check_all(trace))
    from covproof.campaign.compare import ComparisonEvaluator

    if isinstance(evaluator, ComparisonEvaluator):  # SPD: the paper's run is the trace to show
        from covproof.model import simulate

        trace = simulate(params, layout)  # once: the evaluator judges this trace
        return trace, tuple(evaluator.judge(trace))
    return None, tuple(evaluator(params, layout))


def write_counterexample(
    result: CampaignResult,
    out_dir: str | Path,
    summary: Callable[[ReportFiles, Path], Path] | None = None,
) -> ReportFiles:
    """Write every file of the campaign's counterexample into ``out_dir`` (created if missing).

    All files appear together or none does (:func:`stage_files`), including
    the campaign summary that ``summary(files, folder)`` writes into the
    staging folder when given (:func:`covproof.campaign.write_campaign_summary`).

    Raises
    ------
    InputError
        If ``out_dir`` cannot be created or a file name there is taken by a folder.
    ValueError
        If the campaign found nothing.
    """
    cx = result.counterexample
    if cx is None:
        raise ValueError("the campaign found no counterexample")
    with stage_files(out_dir) as stage:
        files = _write_files(result, cx, stage)
        if summary is not None:
            files = replace(files, summary=summary(files, stage))
    out = Path(out_dir)
    return replace(
        files,
        **{
            name: None if path is None else out / path.name
            for name, path in (
                ("layout", files.layout),
                ("params", files.params),
                ("verdicts", files.verdicts),
                ("test", files.test),
                ("trace", files.trace),
                ("svg", files.svg),
                ("summary", files.summary),
            )
        },
    )


def _write_files(result: CampaignResult, cx: Counterexample, out: Path) -> ReportFiles:
    campaign = result.campaign
    stem = counterexample_stem(cx, campaign.seed)
    notes: list[str] = []
    layout = Layout(cx.layout.field, cx.layout.obstacles, stem, cx.layout.frame)
    layout_path = out / f"{stem}.geojson"
    params_path = out / f"{stem}.params.toml"
    write_json_atomic(layout_path, jsonable(layout.to_map_geojson()))  # the input's CRS
    write_text_atomic(params_path, params_to_toml(campaign.params))
    trace_path = svg_path = None
    trace, verdicts = None, ()
    if cx.shrink_note.startswith("not shrunk"):
        # It killed or exhausted its worker: replaying it here would do the same to us.
        notes.append(f"no replay: {cx.shrink_note.removeprefix('not shrunk: ')}")
    else:
        try:
            trace, verdicts = replay(campaign.params, layout, campaign.evaluator)
        except Exception as exc:  # ERR counterexamples raise here by definition
            notes.append(f"replay raised {type(exc).__name__}: {exc}")
    if trace is not None:
        from covproof.trace import save_trace

        trace_path = out / f"{stem}.trace.json"
        save_trace(trace, trace_path)
        try:
            from covproof.report import render_trace_svg
        except ImportError:
            notes.append("no SVG: covproof.report.svg is not installed")
        else:
            svg_path = out / f"{stem}.svg"
            write_text_atomic(svg_path, render_trace_svg(trace, list(verdicts)))
    elif trace is None and not uses_engine(campaign.evaluator):
        notes.append("no trace or SVG: the campaign used a custom evaluator")
    verdicts_path = out / f"{stem}.verdicts.json"
    document = verdicts_to_json(verdicts)
    document["counterexample"] = counterexample_summary(cx, campaign.seed)
    write_json_atomic(verdicts_path, document)
    test_path = out / f"test_{stem.replace('-', '_')}.py"
    write_text_atomic(test_path, regression_test(cx, campaign.seed, stem))
    return ReportFiles(
        layout_path, params_path, verdicts_path, test_path, trace_path, svg_path, tuple(notes)
    )


def counterexample_summary(cx: Counterexample, seed: int) -> dict[str, Any]:
    """What the verdicts file says about the counterexample itself (JSON-ready)."""
    return {
        "code": cx.code,
        "seed": seed,
        "index": cx.index,
        "message": cx.message,
        "inside_preconditions": not cx.outside,
        "outside": list(cx.outside),
        "obstacles": len(cx.layout.obstacles),
        "shrink_note": cx.shrink_note,
        "shrink_history": shrink_history_json(cx),
    }


def shrink_history_json(cx: Counterexample) -> list[dict[str, Any]]:
    """The accepted shrink steps as JSON: obstacles, vertices, margin."""
    return [
        {"obstacles": s.obstacles, "vertices": s.vertices, "margin": s.margin}
        for s in cx.shrink_history
    ]


def _comment(text: str, width: int = 88) -> str:
    lines = textwrap.wrap(" ".join(text.split()), width - 2) or [""]
    return "\n".join(f"# {line}" for line in lines[:12])


def regression_test(cx: Counterexample, seed: int, stem: str) -> str:
    """A pytest file that replays the counterexample from the files next to it.

    It asserts that the property *holds* and is marked ``xfail(strict=True)``:
    today it fails as expected; once the property holds on this layout it
    XPASSes, which fails the run and tells you to drop the mark and keep the
    test as a guard.
    """
    name = f"test_{stem.replace('-', '_')}"
    where = (
        "Outside the paper's preconditions (found with --outside): breaks "
        + "; ".join(cx.outside)
        + ". "
        if cx.outside
        else "Inside the paper's layout- and run-level preconditions. "
    )
    if cx.code == "ERR":
        body = "    simulate(load_params(PARAMS), load_layout(LAYOUT))  # raised when found\n"
        reason = "covproof check: the engine raised on this layout"
        imports = ""
    else:
        body = (
            "    trace = simulate(load_params(PARAMS), load_layout(LAYOUT))\n"
            f"    verdict = PROPERTY_CHECKERS[{cx.code!r}](trace)\n"
            '    assert verdict.verdict == "holds", verdict.message\n'
        )
        reason = f"covproof check: {cx.code} violated on this layout"
        if cx.outside:
            reason += f" (outside the preconditions: {'; '.join(cx.outside)})"
        imports = "from covproof.properties import PROPERTY_CHECKERS\n"
    return (
        f'"""Regression written by `covproof check --seed {seed}`: {cx.code} on a shrunk layout.\n\n'
        "Copy this file with the .geojson and .params.toml next to it into your test\n"
        "suite. The test asserts that the property holds and is marked\n"
        "xfail(strict=True): it fails as expected today, and XPASSes (failing the run)\n"
        "once the property holds here; then drop the mark and keep it as a guard.\n"
        '"""\n\n'
        "from pathlib import Path\n\n"
        "import pytest\n\n"
        "from covproof import load_layout, load_params\n"
        "from covproof.model.engine import simulate\n"
        f"{imports}\n"
        "HERE = Path(__file__).resolve().parent\n"
        f'PARAMS = HERE / "{stem}.params.toml"\n'
        f'LAYOUT = HERE / "{stem}.geojson"\n\n'
        f"# Example {cx.index} of seed {seed}, shrunk to {len(cx.layout.obstacles)} obstacle(s) "
        f"({cx.shrink_note or 'not shrunk'}).\n"
        f"{_comment(where + 'Found: ' + cx.message)}\n\n\n"
        f"@pytest.mark.xfail(strict=True, reason={reason!r})\n"
        f"def {name}() -> None:\n"
        f"{body}"
    )
