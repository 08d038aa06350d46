"""``covproof compare``, the SPD evaluator and ``check --property SPD``."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from covproof.campaign import ComparisonEvaluator
from covproof.cli import main
from covproof.io import write_json_atomic
from covproof.layout import make_layout
from covproof.model import regular_polygon
from covproof.params import Params

REF = Params()


def short_field(tmp_path: Path) -> Path:
    layout = make_layout(
        (0.0, 0.0, REF.width, 14.0), [regular_polygon(6.0, 7.0, 1.5, 8)], name="short"
    )
    path = tmp_path / "short.geojson"
    write_json_atomic(path, layout.to_geojson())
    return path


def run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as exit_info:
        main(args)
    out, err = capsys.readouterr()
    return int(exit_info.value.code or 0), out, err


def test_compare_prints_both_rows_their_guarantees_and_the_speedup(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    layout = short_field(tmp_path)
    html, svg = tmp_path / "c.html", tmp_path / "c.svg"
    code, out, _ = run(["compare", str(layout), "--html", str(html), "--svg", str(svg)], capsys)
    assert code == 0
    assert "paper" in out and "rekleitis2004" in out
    assert "COV ok" in out and "PHY" in out and "x6 in free space" in out
    assert "SPD (paper): holds" in out
    page = html.read_text()
    assert page.count("<svg") >= 3 and "rekleitis2004" in page and "<script" not in page
    assert svg.read_text().startswith("<?xml")


def test_compare_json_measures_each_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    variant = tmp_path / "nb.toml"
    variant.write_text('communication = "neighbour"\n')
    code, out, _ = run(
        ["compare", str(short_field(tmp_path)), "--variant", str(variant), "--json"], capsys
    )
    data = json.loads(out)
    assert data["schema"] == "covproof.compare/1"
    labels = [r["label"] for r in data["runs"]]
    assert labels == ["paper", "nb", "rekleitis2004"]
    paper, _, base = data["runs"]
    assert base["verdicts"]["PHY"] == "holds" and "PHY" not in paper["verdicts"]
    assert paper["t_sweep"] < base["t_sweep"]
    assert paper["speedup"] == pytest.approx(base["t_sweep"] / paper["t_sweep"])
    assert paper["t_sensed"] <= paper["t_sweep"] + 1e-6
    assert 0 < paper["distance_mean"] <= paper["distance_max"] <= paper["energy_mean"] * 2
    assert data["free_space"]["claimed_speedup"] == 6.0
    assert code == 0


def test_compare_bad_layout_is_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, out, err = run(["compare", str(tmp_path / "missing.geojson")], capsys)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and "missing.geojson" in err


def test_compare_refuses_bad_outputs_before_any_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    field = short_field(tmp_path)
    before = field.read_bytes()
    code, out, err = run(["compare", str(field), "--html", str(field)], capsys)
    assert code == 2 and out == "" and "--html would overwrite an input file" in err
    assert field.read_bytes() == before
    code, out, err = run(["compare", str(field), "--svg", str(tmp_path / "no" / "x.svg")], capsys)
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert "--svg" in err and "does not exist" in err


def test_the_comparison_evaluator_returns_spd_with_the_paper_verdicts():
    layout = make_layout((0.0, 0.0, REF.width, 12.0), [], name="free")
    verdicts = {v.code: v for v in ComparisonEvaluator(("COV", "SPD"))(REF, layout)}
    # PRM always comes too, as with evaluate_layout: it decides inside/outside.
    assert set(verdicts) == {"COV", "PRM", "SPD"}
    assert verdicts["SPD"].verdict == "holds" and verdicts["SPD"].margin > 0


def test_a_replay_under_the_comparison_evaluator_simulates_the_paper_run_once(monkeypatch):
    import covproof.model as model
    from covproof.campaign.output import replay

    calls = []
    real = model.simulate
    monkeypatch.setattr(model, "simulate", lambda p, lay: calls.append(1) or real(p, lay))
    layout = make_layout((0.0, 0.0, REF.width, 12.0), [], name="free")
    evaluator = ComparisonEvaluator(("COV", "SPD"))
    trace, verdicts = replay(REF, layout, evaluator)
    assert len(calls) == 1 and trace is not None
    assert [v.verdict for v in verdicts] == [v.verdict for v in evaluator(REF, layout)]


def test_compare_shows_the_coverage_curve_cov_computed():
    from covproof.campaign import compare_field

    layout = make_layout((0.0, 0.0, REF.width, 12.0), [], name="free")
    cmp = compare_field(REF, layout)
    for run_ in cmp.runs:
        cov = next(v for v in run_.verdicts if v.code == "COV")
        assert run_.coverage_curve == cov.details["coverage_over_time"]
        assert len(run_.coverage_curve) > 10 and run_.coverage_curve[-1][1] == 1.0


def test_check_property_rejects_an_unknown_code(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(["check", "--property", "XYZ", "--no-bounds"], capsys)
    assert code == 2 and "--property" in err and "XYZ" in err


def test_check_property_spd_searches_generated_layouts(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["check", "--property", "SPD", "--examples", "2", "--jobs", "1", "--no-bounds"]
    code, out, _ = run(
        [*args, "--max-obstacles", "1", "--shrink-budget", "0", "--out", str(tmp_path)], capsys
    )
    assert code in (0, 1)
    row = next(
        line
        for line in out.splitlines()
        if line.strip().startswith(("SPD", "│ SPD", "┃ SPD")) or " SPD " in line
    )
    cells = [c.strip() for c in row.replace("┃", "│").split("│") if c.strip()]
    assert cells[0] == "SPD" and cells[1] == "2", row  # tried on both examples
