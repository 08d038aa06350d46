"""``covproof check``: search obstacle layouts for a broken guarantee.

First the parameter set's bounds and the PRM preconditions, then K generated
layouts, each simulated and checked with every property, on local worker
processes or a Dask cluster. A violation stops the search; the first one in
example order is shrunk and written to ``--out`` with a pytest regression.

Exit status: 0 nothing found, 1 a counterexample (or a batch that killed its
worker twice), 2 bad input.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import json
import math
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import click
from rich.console import Console
from rich.markup import escape
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.table import Table

from covproof.campaign import (
    DEFAULT_EXAMPLES,
    DEFAULT_SHRINK_BUDGET,
    SEARCH_CODES,
    WORKER_MEMORY_MB,
    Campaign,
    CampaignResult,
    check_output_folder,
    check_preconditions,
    make_executor,
    run_campaign,
)
from covproof.cli.options import max_work_option
from covproof.errors import InputError
from covproof.layout import Layout, load_layout
from covproof.limits import check_work
from covproof.params import Params, load_params
from covproof.verdicts import CODES

#: Columns of the output when stdout is not a terminal.
PIPE_WIDTH = 120


def load_evaluator(spec: str) -> Callable[..., Any]:
    """Import ``MODULE:FUNCTION`` for ``--evaluator``."""
    module_name, _, attr = spec.partition(":")
    fix = "give MODULE:FUNCTION of an importable function(params, layout) -> verdicts"
    if not module_name or not attr:
        raise InputError("--evaluator", f"{spec!r} is not MODULE:FUNCTION", fix=fix)
    try:
        module = importlib.import_module(module_name)
    except Exception as exc:  # ImportError, or whatever the module raises on import
        raise InputError(
            "--evaluator",
            f"cannot import {module_name!r}: {type(exc).__name__}: {' '.join(str(exc).split())}",
            fix=fix,
        ) from None
    func = getattr(module, attr, None)
    if not callable(func):
        raise InputError("--evaluator", f"{module_name!r} has no function {attr!r}", fix=fix)
    try:
        inspect.signature(func).bind(Params(), None)
    except TypeError as exc:
        raise InputError(
            "--evaluator",
            f"{spec} cannot be called as FUNCTION(params, layout): {exc}",
            fix=fix,
        ) from None
    except ValueError:  # no signature to inspect (some builtins): trust it
        pass
    return func


def check_campaign_work(params: Params, options: Any, max_work: float, source: str) -> None:
    """Refuse parameters whose largest generated field may need more than ``max_work``."""
    if options.field is not None:
        x0, y0, x1, y1 = options.field
        width, length = x1 - x0, y1 - y0
    else:
        width, length = options.strips[1] * params.width, float(options.length[1])
    check_work(params, width, length, max_work, source)


def print_header(params: Params, campaign: Campaign, where: str, console: Console) -> None:
    """One paragraph: what is searched, how hard, where."""
    from covproof.generators import obstacle_gap, paper_max_diameter
    from covproof.spacing import max_cluster, split_window

    opts = campaign.spec().options
    bound = opts.max_diameter if opts.max_diameter is not None else paper_max_diameter(params)
    cap = max_cluster(params, opts.sparse)
    window = (
        ""
        if cap is None
        else f", at most {cap} per split window ({params.width:g} m across, "
        f"{split_window(params):.3g} m along the strips)"
    )
    console.print(
        f"[bold]covproof check[/bold]: N = {params.N}, d = {params.d:g} m, s_t = {params.s_t:g} m, "
        f"s_r = {params.s_r:g} m, strip width {params.width:g} m, obstacle diameter <= {bound:g} m, "
        f"obstacles >= {obstacle_gap(params, opts):g} m apart{window}"
    )
    if opts.field is None:
        shape = f"{opts.strips[0]}-{opts.strips[1]} strips"
    else:
        x0, y0, x1, y1 = opts.field
        shape = f"field {x1 - x0:g} m x {y1 - y0:g} m"
    console.print(
        f"{campaign.examples} layouts (seed {campaign.seed}, up to {opts.max_obstacles} obstacles, "
        f"{shape}) on {where}"
    )
    searched = ", ".join(campaign.codes)
    scope = (
        "violations outside the paper's preconditions count too (--outside)"
        if campaign.include_outside
        else "a violation counts only on a run inside the paper's layout- and run-level preconditions"
    )
    console.print(f"Searching for {searched}; {scope}")


def print_bounds_table(params: Params, console: Console) -> None:
    """The bounds table of ``covproof.bounds`` if that module is installed."""
    try:
        from covproof.bounds import bounds_table, print_bounds
    except ImportError:
        console.print("[dim](bounds table skipped: covproof.bounds is not available)[/dim]")
        return
    # The closed forms only: the cvxpy cross-check is `covproof bounds --optimum`.
    print_bounds(bounds_table(params, solve=False), console)


def _plural(n: int, word: str) -> str:
    return f"{n} {word}{'' if n == 1 else 's'}"


def summary_table(result: CampaignResult, prm: object | None) -> Table:
    """Per property: examples tried, violations inside and outside the preconditions, margins."""
    table = Table(title=f"{_plural(result.tried, 'example')}, seed {result.campaign.seed}")
    for name, justify in (
        ("property", "left"),
        ("tried", "right"),
        ("violations", "right"),
        ("outside", "right"),
        ("undecided", "right"),
        ("smallest margin", "right"),
        ("against", "left"),
    ):
        table.add_column(name, justify=justify)  # type: ignore[arg-type]
    for s in result.stats:
        margin = "-" if s.min_margin is None else f"{s.min_margin:.4g} {s.unit}".rstrip()
        style = "red" if s.violations else ("yellow" if s.undecided or s.outside else "")
        table.add_row(
            s.code,
            str(s.tried),
            str(s.violations),
            str(s.outside) if s.code != "PRM" else "-",
            str(s.undecided),
            margin,
            s.against,
            style=style,
        )
    if result.outside:
        reasons = "; ".join(f"{name}: {n}" for name, n in result.outside_reasons.items())
        table.add_row(
            "outside the paper's preconditions",
            str(result.tried),
            "-",
            str(result.outside),
            "-",
            "-",
            reasons,
            style="yellow",
        )
    if prm is not None:
        verdict = getattr(prm, "verdict", "?")
        margin = getattr(prm, "margin", None)
        shown = "-" if margin is None or not math.isfinite(margin) else f"{margin:.4g}"
        table.add_row(
            "PRM (parameters alone)",
            "-",
            "1" if verdict == "violated" else "0",
            "-",
            "1" if verdict == "undecided" else "0",
            shown,
            "the parameter set's own preconditions",
            style="red" if verdict == "violated" else "",
        )
    return table


def print_result(result: CampaignResult, prm: object | None, console: Console) -> None:
    console.print(summary_table(result, prm))
    rate = result.examples_per_second
    console.print(
        f"{_plural(result.tried, 'example')} in {result.search_seconds:.1f} s ({rate:.2f}/s) on {result.executor}"
        + (f"; shrinking {result.shrink_seconds:.1f} s" if result.found else "")
    )
    quiet = [
        s.code for s in result.stats if s.code not in result.campaign.codes and s.code != "ERR"
    ]
    if quiet:
        console.print(
            f"[dim]{', '.join(quiet)}: reported, not searched for (a violation there does not stop the search)[/dim]"
        )
    if result.outside:
        tail = (
            "they count as counterexamples (--outside)"
            if result.campaign.include_outside
            else "their violations are counted apart and do not stop the search (--outside to count them)"
        )
        console.print(
            f"[yellow]{_plural(result.outside, 'example')} ended outside the paper's preconditions[/yellow] "
            f"({'; '.join(f'{k}: {v}' for k, v in result.outside_reasons.items())}); {tail}"
        )
    for line in result.worker_deaths:
        console.print(f"[yellow]worker died[/yellow]: {escape(line)} (batch retried)")
    if result.invalid:
        console.print(f"[yellow]{result.invalid} inputs made no layout[/yellow]")


def load_field(path: Path, console: Console) -> Layout:
    """The field of ``--field``: a layout file whose obstacles are left out (check draws its own)."""
    layout = load_layout(path)
    if layout.obstacles:
        console.print(
            f"[dim]--field {path}: its {len(layout.obstacles)} obstacle(s) are not used; "
            "check draws its own (simulate the file to test them)[/dim]"
        )
    return layout


def place_in_field(result: CampaignResult, field: Layout | None) -> CampaignResult:
    """The result with its counterexample in the frame of ``--field``, so its files overlay the map."""
    cx = result.counterexample
    if field is None or field.frame is None or cx is None:
        return result
    cx = dataclasses.replace(
        cx,
        original=dataclasses.replace(cx.original, frame=field.frame),
        layout=dataclasses.replace(cx.layout, frame=field.frame),
    )
    return dataclasses.replace(result, counterexample=cx)


def story_lines(verdicts_path: Path, code: str) -> list[str]:
    """What the robots named by the counterexample's witness were doing (from its verdicts file)."""
    try:
        document = json.loads(verdicts_path.read_text())
    except (OSError, ValueError):
        return []
    from covproof.properties import story_lines

    verdict = next((v for v in document.get("verdicts", ()) if v.get("code") == code), None)
    return story_lines((verdict or {}).get("witness"))


def parse_codes(text: str | None) -> tuple[str, ...]:
    """``--property COV,OVL`` -> ``("COV", "OVL")`` in report order; ``None``: every searched code."""
    if text is None:
        return SEARCH_CODES
    wanted = [c.strip().upper() for c in text.split(",") if c.strip()]
    known = CODES
    bad = [c for c in wanted if c not in known]
    if bad or not wanted:
        raise InputError(
            "--property",
            f"{text!r}: unknown property code {', '.join(bad) or '(none given)'}",
            fix=f"give one or more of {','.join(known)}, comma-separated",
        )
    return tuple(c for c in known if c in wanted)


def write_campaign_page(
    doc: dict[str, Any],
    out: Path | None,
    html_path: Path,
    bounds: bool,
    console: Console,
) -> None:
    """With ``--html``, the campaign report from the summary ``doc``.

    ``out`` is the counterexample's folder, ``None`` when nothing was found
    (then nothing is written there; the page is made from the summary in
    memory).
    """
    from covproof.cli.report import write_campaign_report

    write_campaign_report(doc, out, html_path, bounds)
    console.print(f"wrote {escape(str(html_path))}")


@click.command("check")
@click.argument("params_file", required=False, type=click.Path(dir_okay=False, path_type=Path))
@click.option(
    "--examples",
    "-k",
    type=click.IntRange(min=0),
    default=DEFAULT_EXAMPLES,
    show_default=True,
    help="Generated layouts to evaluate.",
)
@click.option(
    "--seed",
    "-s",
    type=int,
    default=0,
    show_default=True,
    help="Same seed, same examples, same counterexample.",
)
@click.option(
    "--jobs",
    "-j",
    type=click.IntRange(min=1),
    default=None,
    help="Local worker processes [default: one per core].",
)
@click.option(
    "--address",
    default=None,
    metavar="tcp://HOST:PORT",
    help="Run on the Dask scheduler at this address instead.",
)
@click.option(
    "--out",
    type=click.Path(file_okay=False, path_type=Path),
    default=Path("reports"),
    show_default=True,
    help="Folder for the counterexample's files.",
)
@click.option(
    "--max-obstacles",
    type=click.IntRange(min=0, max=100),
    default=4,
    show_default=True,
    help="Obstacles per generated layout, at most.",
)
@click.option(
    "--shrink-budget",
    type=click.IntRange(min=0),
    default=DEFAULT_SHRINK_BUDGET,
    show_default=True,
    help="Evaluations the shrinker may spend (0: no shrinking).",
)
@click.option(
    "--worker-memory",
    type=click.IntRange(min=256),
    default=WORKER_MEMORY_MB,
    show_default=True,
    metavar="MB",
    help="Address-space cap of each local worker; a layout that needs more is an ERR counterexample.",
)
@click.option(
    "--bounds/--no-bounds",
    default=True,
    show_default=True,
    help="Print the paper's bounds for the parameter set first (closed forms; the cvxpy optimum is `covproof bounds --optimum`).",
)
@click.option(
    "--field",
    "field_file",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    metavar="FIELD.geojson",
    help="Search obstacles in this field (any CRS, docs/gis.md); the counterexample is written in its CRS.",
)
@max_work_option("parameters whose largest generated layout")
@click.option(
    "--html",
    "html_path",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    metavar="OUT.html",
    help="Also write the campaign report: one self-contained page (docs/check.md).",
)
@click.option(
    "--evaluator",
    default=None,
    metavar="MODULE:FUNCTION",
    help="Evaluate layouts with FUNCTION(params, layout) -> verdicts instead of simulate + check_all.",
)
@click.option(
    "--property",
    "properties",
    default=None,
    metavar="CODE[,CODE...]",
    help="Search for these properties only (default: all but PRM and SPD); the others are "
    "still checked and reported but do not stop the search. SPD also simulates the "
    "complete-coverage baseline on every layout.",
)
@click.option(
    "--json",
    "as_json",
    is_flag=True,
    default=False,
    help="Print the summary as JSON (schema covproof.campaign/1) on stdout; everything else goes to stderr.",
)
@click.option(
    "--outside",
    is_flag=True,
    default=False,
    help="Also count violations on runs outside the paper's layout- and run-level preconditions "
    "(refused splits, obstacles too large or too close) as counterexamples, and generate such layouts.",
)
def command(
    params_file: Path | None,
    examples: int,
    seed: int,
    jobs: int | None,
    address: str | None,
    out: Path,
    max_obstacles: int,
    shrink_budget: int,
    worker_memory: int,
    bounds: bool,
    field_file: Path | None,
    max_work: float,
    evaluator: str | None,
    properties: str | None,
    as_json: bool,
    outside: bool,
    html_path: Path | None,
) -> None:
    """Search obstacle layouts for a counterexample to the paper's guarantees.

    PARAMS_FILE is a TOML parameter file (docs/parameters.md); without it, the
    paper's reference setting. Exit status: 0 nothing found, 1 a counterexample
    was found (its files are in --out), 2 bad input.
    """
    from covproof.generators import LayoutOptions

    params = load_params(params_file)
    codes = parse_codes(properties)
    most_jobs = max(64, 4 * (os.cpu_count() or 1))
    if jobs is not None and jobs > most_jobs:
        raise InputError(
            "--jobs",
            f"{jobs} worker processes is more than {most_jobs} (4 per core, at least 64)",
            fix="use about one per core; a Dask cluster (--address) for more",
        )
    if html_path is not None:
        from covproof.cli.options import check_output_path

        check_output_path(html_path, "--html", inputs=(params_file,) if params_file else ())
    if address is not None and not address.startswith(("tcp://", "tls://", "inproc://", "ucx://")):
        raise InputError(
            "--address",
            f"{address!r} is not a scheduler address",
            fix="use the form tcp://HOST:PORT",
        )
    console = Console(stderr=as_json)
    if not console.is_terminal:
        console = Console(width=PIPE_WIDTH, stderr=as_json)  # piped: keep table rows on one line
    err = Console(stderr=True)
    field = load_field(field_file, console) if field_file is not None else None
    options = LayoutOptions(
        max_obstacles=max_obstacles, field=None if field is None else field.bounds
    )
    check_campaign_work(params, options, max_work, str(params_file or "<default>"))
    check_output_folder(out, seed)  # before the search, not after it
    from covproof.campaign import ComparisonEvaluator, evaluate_layout, uses_baseline

    if evaluator:
        chosen_evaluator = load_evaluator(evaluator)
    elif uses_baseline(codes):
        chosen_evaluator = ComparisonEvaluator(CODES)  # the paper's verdicts plus SPD
    else:
        chosen_evaluator = evaluate_layout
    campaign = Campaign(
        params=params,
        examples=examples,
        seed=seed,
        jobs=jobs,
        address=address,
        options=options,
        shrink_budget=shrink_budget,
        codes=codes,
        include_outside=outside,
        evaluator=chosen_evaluator,
    )
    executor = make_executor(
        jobs, address, worker_memory
    )  # an unreachable address fails here, before any work
    try:
        print_header(params, campaign, executor.describe(), console)
        if bounds:
            print_bounds_table(params, console)
        prm = check_preconditions(params)
        if prm is not None:
            colour = {"holds": "green", "violated": "red"}.get(prm.verdict, "yellow")
            console.print(
                f"PRM preconditions: [{colour}]{prm.verdict}[/{colour}] {escape(prm.message)}"
            )
        columns = (
            TextColumn("searching"),
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            TimeRemainingColumn(),
        )
        with Progress(*columns, console=err, transient=True) as progress:
            task = progress.add_task("search", total=examples)
            result = run_campaign(
                campaign,
                executor=executor,
                on_progress=lambda done, _total: progress.update(task, completed=done),
                on_note=lambda line: progress.console.print(f"[dim]{escape(line)}[/dim]"),
                close_executor=True,
            )
    finally:
        executor.close()
    print_result(result, prm, console)
    result = place_in_field(result, field)
    cx = result.counterexample
    files = None
    if cx is not None:
        from covproof.campaign import write_campaign_summary, write_counterexample

        files = write_counterexample(
            result,
            out,
            summary=lambda f, stage: write_campaign_summary(result, stage, f, prm, folder=out),
        )
    if html_path is not None or as_json:
        # The same document as the check-seedS.campaign.json written beside a
        # counterexample: one schema for a campaign's summary, built once.
        from covproof.campaign import campaign_summary

        doc = campaign_summary(result, files, prm, folder=out)
        if html_path is not None:
            write_campaign_page(doc, out if files is not None else None, html_path, bounds, console)
        if as_json:
            click.echo(json.dumps(doc, indent=2, allow_nan=False))
    if cx is None:
        inside = result.tried - result.outside
        where = (
            f" ({inside} of them inside the paper's preconditions)"
            if result.outside and not campaign.include_outside
            else ""
        )
        console.print(
            f"[green]No counterexample[/green] in {result.tried} layouts{where}. That is evidence, "
            "not proof: raise --examples or try other seeds to search harder."
        )
        sys.exit(0)
    assert files is not None
    console.print(
        f"[red bold]Counterexample[/red bold]: {cx.code} on example {cx.index}, shrunk from "
        f"{len(cx.original.obstacles)} to {len(cx.layout.obstacles)} obstacle(s) in "
        f"{cx.shrink_evaluations} evaluations ({cx.shrink_note})."
    )
    console.print(f"  {escape(cx.message)}")
    if cx.outside:
        console.print(
            f"  [yellow]outside the paper's preconditions[/yellow]: breaks {escape('; '.join(cx.outside))} "
            "(counted because of --outside: not a refutation of the paper)"
        )
    elif cx.code != "ERR":
        console.print("  inside the paper's layout- and run-level preconditions")
    for line in story_lines(files.verdicts, cx.code):
        console.print(f"  {escape(line)}")
    for path in files.all():
        console.print(f"  wrote {escape(str(path))}")
    for line in files.notes:
        console.print(f"  [dim]{escape(line)}[/dim]")
    console.print(f"Replay: pytest {escape(str(files.test))}")
    sys.exit(1)  # a bare Exit would be swallowed by click's non-standalone mode
