"""``covproof compare [LAYOUT.geojson]``: the paper's algorithm against the complete-coverage baseline.

Runs the paper's algorithm, each ``--variant`` (a parameter file, e.g.
examples/neighbour-only.toml) and the baseline of Rekleitis et al. (2004) on
one field (the embedded default without a layout) and prints one table:
time until every point is sensed, time until the sweep ends, distance per
robot, the energy proxy, each algorithm's guarantees, and the speed-up next
to the paper's claim (v_max against v_max/6 in free space). ``--json``
prints the same as ``covproof.compare/1``; ``--html`` and ``--svg`` write
the runs side by side with their coverage curves.

Exit status: 0 when the paper's algorithm (every paper run) finishes first
with every point sensed (SPD holds), 1 when SPD is violated or undecided on
this field, 2 for bad input.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import click
from rich.console import Console
from rich.table import Table

from covproof.cli.options import check_output_path
from covproof.io import write_text_atomic
from covproof.layout import load_layout
from covproof.params import load_params

#: Short marks of the verdicts in the guarantees column.
MARKS = {"holds": "ok", "violated": "VIOLATED", "undecided": "undecided"}


def _num(value: float | None, unit: str = "", fmt: str = ".1f") -> str:
    if value is None or not math.isfinite(value):
        return "never"
    return f"{value:{fmt}}{unit}"


def guarantees(run) -> str:
    """``COV ok, STK ok, ...`` over the properties that apply to the run's algorithm."""
    return ", ".join(f"{v.code} {MARKS.get(v.verdict, v.verdict)}" for v in run.verdicts)


def table_rows(cmp) -> tuple[list[str], list[list[str]], list[str]]:
    """Header, rows and notes of the comparison table."""
    header = [
        "run",
        "all sensed (s)",
        "sweep ends (s)",
        "distance mean / max (m)",
        "energy (wheel-m)",
        "guarantees",
        "speed-up (measured)",
        "paper's claim",
    ]
    rows = []
    for r in cmp.runs:
        up = cmp.speedup(r) if r.algorithm == "paper" else None
        rows.append(
            [
                f"{r.label} ({r.algorithm})" if r.label != r.algorithm else r.label,
                _num(r.t_sensed),
                _num(r.t_sweep),
                f"{r.distance_mean:.1f} / {r.distance_max:.1f}",
                f"{r.energy:.1f}",
                guarantees(r),
                "-" if r.algorithm != "paper" else (f"x{up:.2f}" if up else "n/a"),
                "-" if r.algorithm != "paper" else f"x{cmp.claimed:g} in free space (v_max/6)",
            ]
        )
    p = cmp.runs[0].trace.params
    notes = [
        f"Free space: the paper's leaders progress at v = {cmp.free_speed_paper:g} m/s, the baseline at "
        f"{cmp.free_speed_baseline:.4g} m/s = v_max/{p.v_max / cmp.free_speed_baseline:.3g} "
        f"(closed form, '{p.baseline_passes}' passes): x{cmp.free_speedup:.2f}; the paper claims v_max against "
        f"v_max/6 (x6 with leaders at v_max; here v/v_max = {p.v / p.v_max:g}).",
        "All sensed: latest first-sensing time over a grid of free space (an estimate). Energy: distance "
        "plus D/2 x total turn angle, per robot (docs/baseline.md).",
    ]
    base = {v.code: v.verdict for v in cmp.baseline.verdicts}
    if "violated" in (base.get("COL"), base.get("PHY")):
        notes.append(
            "Baseline COL/PHY findings can be the baseline model's own limits (free space narrower "
            "than a robot between an obstacle and the field edge, lanes narrower than a robot), not "
            "Rekleitis et al.'s "
            "(docs/baseline.md, 'Limits of the baseline model')."
        )
    notes += [f"SPD ({cmp.runs[k].label}): {v.verdict}: {v.message}" for k, v in enumerate(cmp.spd)]
    return header, rows, notes


@click.command(name="compare")
@click.argument(
    "layout_path", metavar="[LAYOUT.geojson]", required=False, type=click.Path(dir_okay=False)
)
@click.option(
    "--params",
    "params_path",
    type=click.Path(dir_okay=False),
    default=None,
    help="TOML parameter file (docs/parameters.md); default: the paper's reference setting.",
)
@click.option(
    "--variant",
    "variants",
    multiple=True,
    type=click.Path(dir_okay=False),
    metavar="P.toml",
    help="Also run the paper's algorithm with this parameter file (repeatable), e.g. "
    "examples/neighbour-only.toml; its keys override --params.",
)
@click.option(
    "--json", "as_json", is_flag=True, help="Print the comparison as JSON (covproof.compare/1)."
)
@click.option(
    "--html",
    "html_path",
    type=click.Path(dir_okay=False),
    default=None,
    help="Write the HTML page.",
)
@click.option(
    "--svg",
    "svg_path",
    type=click.Path(dir_okay=False),
    default=None,
    help="Write the side-by-side SVG.",
)
def command(
    layout_path: str | None,
    params_path: str | None,
    variants: tuple[str, ...],
    as_json: bool,
    html_path: str | None,
    svg_path: str | None,
) -> None:
    """Run the paper's algorithm and the complete-coverage baseline on one field and compare them.

    Without LAYOUT.geojson, the embedded default field. Exit status: 0 the
    paper's algorithm finished first with every point sensed (SPD holds), 1
    it did not (or SPD is undecided), 2 bad input.
    """
    from covproof.campaign import compare_field
    from covproof.model import default_layout
    from covproof.params import params_from_mapping

    params = load_params(params_path)
    layout = load_layout(layout_path) if layout_path else default_layout(params)
    # Outputs are checked before any work, and may not overwrite an input.
    inputs = tuple(Path(p) for p in (layout_path, params_path, *variants) if p)
    for path, option in ((html_path, "--html"), (svg_path, "--svg")):
        if path:
            check_output_path(Path(path), option, inputs)
    named = []
    for path in variants:
        load_params(path)  # validates the file on its own
        import tomllib

        keys = tomllib.loads(Path(path).read_text(encoding="utf-8"))
        named.append(
            (Path(path).stem, params_from_mapping({**params.to_dict(), **keys}, source=path))
        )
    cmp = compare_field(params, layout, tuple(named))
    header, rows, notes = table_rows(cmp)
    title = f"covproof compare: {layout.name or layout_path or 'layout'}"
    if as_json:
        click.echo(json.dumps(cmp.to_json(), allow_nan=False, indent=2))
    else:
        console = Console()
        if not console.is_terminal:
            console = Console(width=200)
        table = Table(title=title, show_lines=True)
        for h in header:
            table.add_column(h, overflow="fold")
        for row in rows:
            table.add_row(*row)
        console.print(table)
        for line in notes:
            console.print(line, highlight=False, markup=False)
    runs = [(r.label, r.trace, r.verdicts) for r in cmp.runs]
    curves = [(r.label, r.coverage_curve) for r in cmp.runs]
    if html_path or svg_path:
        from covproof.report import render_comparison_html, render_comparison_svg

        if html_path:
            write_text_atomic(
                html_path, render_comparison_html(title, header, rows, notes, runs, curves)
            )
        if svg_path:
            write_text_atomic(svg_path, render_comparison_svg(runs, curves, title))
    sys.exit(0 if all(v.verdict == "holds" for v in cmp.spd) else 1)
