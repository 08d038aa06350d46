"""Bad inputs of every kind: exit status 2, one line naming the file, no output.

Each case runs ``covproof simulate`` with an output path, so the test also
proves that nothing was written. A few cases run the real entry point in a
subprocess to prove there is no traceback on stderr.

Run ``python tests/test_inputs.py`` to print the parameter table of
``docs/parameters.md`` regenerated from :data:`covproof.params.SPECS`.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from dataclasses import fields
from pathlib import Path
from typing import Any

import pytest
from clikit import assert_one_error_line, run_cli

from covproof.errors import InputError
from covproof.params import SPECS, Params, load_params

DOCS = Path(__file__).resolve().parent.parent / "docs"


# ---------------------------------------------------------------- helpers


def field_feature(coords: list[list[float]]) -> dict[str, Any]:
    return {
        "type": "Feature",
        "properties": {"role": "field"},
        "geometry": {"type": "Polygon", "coordinates": [coords]},
    }


def obstacle_feature(coords: list[list[float]]) -> dict[str, Any]:
    return {
        "type": "Feature",
        "properties": {"role": "obstacle"},
        "geometry": {"type": "Polygon", "coordinates": [coords]},
    }


FIELD = [[0.0, 0.0], [20.0, 0.0], [20.0, 30.0], [0.0, 30.0], [0.0, 0.0]]
SQUARE = [[5.0, 5.0], [7.0, 5.0], [7.0, 7.0], [5.0, 7.0], [5.0, 5.0]]


def collection(*features: dict[str, Any]) -> dict[str, Any]:
    return {"type": "FeatureCollection", "features": list(features)}


# ---------------------------------------------------------------- bad parameter files

BAD_PARAMS: dict[str, tuple[str, tuple[str, ...]]] = {
    "malformed-toml": ("N = [\n", ("not valid TOML",)),
    "unknown-key-did-you-mean": ("n = 10\n", ("unknown key 'n'", "did you mean 'N'")),
    "unknown-key-typo": ("s_tt = 1.7\n", ("unknown key 's_tt'", "did you mean 's_t'")),
    "unknown-key-far": ("speed = 1.0\n", ("unknown key 'speed'", "known keys")),
    "wrong-type-int": ('N = "ten"\n', ("N", "whole number")),
    "wrong-type-float": ('d = "3.3"\n', ("d", "must be a number")),
    "bool-is-not-a-number": ("v = true\n", ("v", "must be a number")),
    "nan": ("s_t = nan\n", ("s_t", "not a finite number")),
    "infinity": ("v_max = inf\n", ("v_max", "not a finite number")),
    "non-positive-float": ("d = -3.3\n", ("d", "must be positive")),
    "zero-float": ("s_r = 0.0\n", ("s_r", "must be positive")),
    "non-positive-int": ("N = 0\n", ("N", "must be positive")),
    "too-few-robots": ("N = 1\n", ("N", "at least 2")),
    "bad-choice": ('zigzag = "spiral"\n', ("zigzag", "'spiral' is not one of")),
    "bad-choice-type": ("communication = 3\n", ("communication", "is not one of")),
}


@pytest.mark.parametrize("case", sorted(BAD_PARAMS))
def test_bad_parameter_file_exits_2_without_output(
    case: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text, needles = BAD_PARAMS[case]
    params = tmp_path / f"{case}.toml"
    params.write_text(text, encoding="utf-8")
    out = tmp_path / "t.json"
    code, _, err = run_cli(["simulate", "--params", str(params), "--trace", str(out)], capsys)
    assert code == 2
    assert_one_error_line(err, str(params), *needles)
    assert not out.exists()


def test_missing_parameter_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    missing = tmp_path / "nope.toml"
    code, _, err = run_cli(["simulate", "--params", str(missing), "--scenario", "figure7"], capsys)
    assert code == 2
    assert_one_error_line(err, str(missing), "no such parameter file")


@pytest.mark.parametrize(
    "mapping",
    [
        {"d": 4.0},  # d > s_r (§2.1 asks d < s_r)
        {"s_t": 1.0},  # s_t < s_r / 2
        {"s_t": 3.5},  # s_t > s_r
        {"N": 4},  # subgroups of 2 cannot hold the formation
        {"d_o": 5.0, "gamma": 1.2},  # d_o > s_r, gamma > pi/4
    ],
)
def test_values_outside_the_papers_preconditions_load(
    mapping: dict[str, Any], tmp_path: Path
) -> None:
    # PRM reports these; refusing to load them would hide the very cases worth checking.
    path = tmp_path / "p.toml"
    path.write_text("".join(f"{k} = {v!r}\n" for k, v in mapping.items()), encoding="utf-8")
    params = load_params(path)
    for key, value in mapping.items():
        assert getattr(params, key) == value


def test_precondition_violation_still_simulates(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "p.toml"
    path.write_text("d = 4.0\ns_t = 1.0\n", encoding="utf-8")
    out = tmp_path / "t.json"
    code, stdout, err = run_cli(
        ["simulate", "--params", str(path), "--scenario", "figure7", "--trace", str(out)], capsys
    )
    assert "error" not in err
    assert code in (0, 1)
    assert out.exists()
    assert "end event" in stdout


# ---------------------------------------------------------------- bad layout files

BAD_LAYOUTS: dict[str, tuple[str, tuple[str, ...]]] = {
    "malformed-json": ('{"type": "FeatureCollection", "features": [', ("not valid JSON",)),
    "not-a-feature-collection": (
        json.dumps({"type": "Feature"}),
        ("not a GeoJSON FeatureCollection",),
    ),
    "features-missing": (json.dumps({"type": "FeatureCollection"}), ("features",)),
    "field-missing": (
        json.dumps(collection(obstacle_feature(SQUARE))),
        ("no feature with role 'field'",),
    ),
    "role-missing": (
        json.dumps(
            collection(
                {"type": "Feature", "properties": {}, "geometry": field_feature(FIELD)["geometry"]}
            )
        ),
        ("features[0]", "neither 'field' nor 'obstacle'"),
    ),
    "geometry-missing": (
        json.dumps(collection({"type": "Feature", "properties": {"role": "field"}})),
        ("features[0]", "geometry must be a GeoJSON Polygon"),
    ),
    "non-convex-obstacle": (
        json.dumps(
            collection(
                field_feature(FIELD),
                obstacle_feature([[5, 5], [9, 5], [9, 9], [7, 6], [5, 9], [5, 5]]),
            )
        ),
        ("obstacle 0", "not convex"),
    ),
    "bowtie-obstacle": (
        json.dumps(
            collection(
                field_feature(FIELD), obstacle_feature([[5, 5], [9, 9], [9, 5], [5, 7], [5, 5]])
            )
        ),
        ("obstacle 0", "not a valid polygon", "Self-intersection"),
    ),
    # A symmetric bowtie's signed areas cancel; it must still be refused.
    "symmetric-bowtie-obstacle": (
        json.dumps(
            collection(
                field_feature(FIELD), obstacle_feature([[5, 5], [8, 8], [8, 5], [5, 8], [5, 5]])
            )
        ),
        ("obstacle 0",),
    ),
    "overlapping-obstacles": (
        json.dumps(
            collection(
                field_feature(FIELD),
                obstacle_feature(SQUARE),
                obstacle_feature([[6, 6], [8, 6], [8, 8], [6, 8], [6, 6]]),
            )
        ),
        ("obstacles 0 and 1", "overlap"),
    ),
    "obstacle-outside-field": (
        json.dumps(
            collection(
                field_feature(FIELD),
                obstacle_feature([[19, 5], [22, 5], [22, 7], [19, 7], [19, 5]]),
            )
        ),
        ("obstacle 0", "not inside the field"),
    ),
    "non-finite-coordinate": (
        # JSON cannot spell NaN; an exponent this large parses to inf.
        '{"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {"role": "field"}, '
        '"geometry": {"type": "Polygon", "coordinates": [[[0, 0], [1e999, 0], [20, 30], [0, 30], [0, 0]]]}}]}',
        ("non-finite coordinate",),
    ),
    "nan-literal": (
        '{"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {"role": "field"}, '
        '"geometry": {"type": "Polygon", "coordinates": [[[0, 0], [NaN, 0], [20, 30], [0, 30], [0, 0]]]}}]}',
        ("not valid JSON", "NaN"),
    ),
    "non-rectangular-field": (
        json.dumps(collection(field_feature([[0, 0], [20, 0], [25, 30], [0, 30], [0, 0]]))),
        ("field", "not a rectangle", "any size and orientation"),
    ),
    "vertex-not-a-pair": (
        json.dumps(collection(field_feature([[0, 0], [20], [20, 30], [0, 30], [0, 0]]))),
        ("features[0]", "not a pair of numbers"),
    ),
}


@pytest.mark.parametrize("case", sorted(BAD_LAYOUTS))
def test_bad_layout_file_exits_2_without_output(
    case: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text, needles = BAD_LAYOUTS[case]
    layout = tmp_path / f"{case}.geojson"
    layout.write_text(text, encoding="utf-8")
    out = tmp_path / "t.json"
    svg = tmp_path / "t.svg"
    code, _, err = run_cli(
        ["simulate", str(layout), "--trace", str(out), "--svg", str(svg)], capsys
    )
    assert code == 2
    assert_one_error_line(err, str(layout), *needles)
    assert not out.exists()
    assert not svg.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == [layout.name]  # no temporary left either


def test_missing_layout_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    missing = tmp_path / "nope.geojson"
    code, _, err = run_cli(["simulate", str(missing)], capsys)
    assert code == 2
    assert_one_error_line(err, str(missing), "no such GeoJSON layout file")


def test_a_valid_hand_written_layout_is_accepted(tmp_path: Path) -> None:
    # The negative cases above are only meaningful if the same builders make a good file.
    from covproof.geo import LayoutWarning
    from covproof.layout import load_layout

    path = tmp_path / "ok.geojson"
    path.write_text(
        json.dumps(collection(field_feature(FIELD), obstacle_feature(SQUARE))), encoding="utf-8"
    )
    # metre coordinates with no CRS: read as local metres, and the user is told so
    with pytest.warns(LayoutWarning, match="look like metres"):
        layout = load_layout(path)
    assert layout.bounds == (0.0, 0.0, 20.0, 30.0)
    assert len(layout.obstacles) == 1
    assert math.isclose(layout.obstacles[0].area, 4.0)


# ---------------------------------------------------------------- bad output paths and options


def test_output_folder_missing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "no" / "such" / "t.json"
    code, stdout, err = run_cli(["simulate", "--scenario", "figure7", "--trace", str(out)], capsys)
    assert code == 2
    assert_one_error_line(err, str(out), "folder", "does not exist")
    assert stdout == ""  # refused before simulating
    assert not out.parent.exists()


def test_svg_folder_missing_writes_no_trace(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    trace = tmp_path / "t.json"
    svg = tmp_path / "missing" / "t.svg"
    code, _, err = run_cli(
        ["simulate", "--scenario", "figure7", "--trace", str(trace), "--svg", str(svg)], capsys
    )
    assert code == 2
    assert_one_error_line(err, str(svg), "does not exist")
    assert not trace.exists()


def test_output_is_a_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    folder = tmp_path / "out"
    folder.mkdir()
    code, _, err = run_cli(["simulate", "--scenario", "figure7", "--trace", str(folder)], capsys)
    assert code == 2
    assert_one_error_line(err, str(folder), "folder, not a file")
    assert list(folder.iterdir()) == []


def test_output_would_overwrite_the_layout(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    layout = tmp_path / "ok.geojson"
    text = json.dumps(collection(field_feature(FIELD)))
    layout.write_text(text, encoding="utf-8")
    code, _, err = run_cli(["simulate", str(layout), "--trace", str(layout)], capsys)
    assert code == 2
    assert_one_error_line(err, str(layout), "overwrite an input")
    assert layout.read_text(encoding="utf-8") == text


def test_trace_and_svg_the_same_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "x.out"
    code, _, err = run_cli(
        ["simulate", "--scenario", "figure7", "--trace", str(out), "--svg", str(out)], capsys
    )
    assert code == 2
    assert_one_error_line(err, "same file")
    assert not out.exists()


def test_existing_output_survives_a_bad_input(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "t.json"
    out.write_text("previous run\n", encoding="utf-8")
    params = tmp_path / "p.toml"
    params.write_text("d = nan\n", encoding="utf-8")
    code, _, _ = run_cli(["simulate", "--params", str(params), "--trace", str(out)], capsys)
    assert code == 2
    assert out.read_text(encoding="utf-8") == "previous run\n"


def test_unknown_scenario_lists_the_names(capsys: pytest.CaptureFixture[str]) -> None:
    from covproof.model.scenarios import SCENARIOS

    code, _, err = run_cli(["simulate", "--scenario", "figure99"], capsys)
    assert code == 2
    assert_one_error_line(err, "--scenario", "figure99", *SCENARIOS)


def test_layout_and_scenario_together(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    layout = tmp_path / "ok.geojson"
    layout.write_text(json.dumps(collection(field_feature(FIELD))), encoding="utf-8")
    code, _, err = run_cli(["simulate", str(layout), "--scenario", "figure7"], capsys)
    assert code == 2
    assert_one_error_line(err, "--scenario", "give one of them")


# ---------------------------------------------------------------- the real entry point


def run_entry_point(args: list[str], cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "covproof", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=120,
    )


@pytest.mark.parametrize(
    ("kind", "content", "needle"),
    [
        ("params", "s_t = nan\n", "not a finite number"),
        ("params", "n = 10\n", "did you mean 'N'"),
        ("layout", BAD_LAYOUTS["bowtie-obstacle"][0], "Self-intersection"),
        ("layout", BAD_LAYOUTS["non-finite-coordinate"][0], "non-finite coordinate"),
    ],
)
def test_entry_point_prints_one_line_and_no_traceback(
    kind: str, content: str, needle: str, tmp_path: Path
) -> None:
    name = "bad.toml" if kind == "params" else "bad.geojson"
    (tmp_path / name).write_text(content, encoding="utf-8")
    args = ["simulate", "--params", name] if kind == "params" else ["simulate", name]
    proc = run_entry_point([*args, "--trace", "t.json"], tmp_path)
    assert proc.returncode == 2
    assert_one_error_line(proc.stderr, name, needle)
    assert proc.stdout == ""
    assert not (tmp_path / "t.json").exists()


def test_entry_point_output_folder_missing(tmp_path: Path) -> None:
    proc = run_entry_point(["simulate", "--scenario", "figure7", "--svg", "gone/t.svg"], tmp_path)
    assert proc.returncode == 2
    assert_one_error_line(proc.stderr, "gone/t.svg", "does not exist")


# ---------------------------------------------------------------- docs/parameters.md


def format_default(value: Any) -> str:
    """How a default prints in the parameter table."""
    if value is None:
        return "(N/2 − 1) d"
    if isinstance(value, str):
        return f'`"{value}"`'
    if isinstance(value, float) and math.isclose(value, math.pi / 6):
        return "π/6 ≈ 0.5236"
    return f"`{value!r}`"


def parameter_rows() -> list[str]:
    """The table rows of docs/parameters.md, generated from SPECS and Params defaults."""
    defaults = {f.name: f.default for f in fields(Params)}
    rows = []
    for spec in SPECS:
        kind = "string" if spec.kind is str else ("integer" if spec.kind is int else "number")
        if spec.choices:
            allowed = " \\| ".join(f'`"{c}"`' for c in spec.choices)
        elif spec.key == "N":
            allowed = f"2 … {spec.maximum}"
        elif spec.positive:
            allowed = "> 0" + (" (or omit)" if spec.optional else "")
            if spec.maximum is not None:
                allowed = f"1 … {spec.maximum}"
        else:
            allowed = "any"
        doc = spec.doc.replace("|", "\\|")
        rows.append(
            f"| `{spec.key}` | {kind} | {format_default(defaults[spec.key])} | {allowed} | {doc} |"
        )
    return rows


def parameter_table() -> str:
    head = ["| key | type | default | allowed | meaning |", "|---|---|---|---|---|"]
    return "\n".join(head + parameter_rows())


def test_parameters_doc_lists_every_key_with_its_default() -> None:
    text = (DOCS / "parameters.md").read_text(encoding="utf-8")
    missing = [spec.key for spec in SPECS if f"| `{spec.key}` |" not in text]
    assert not missing, (
        f"docs/parameters.md lacks {missing}; regenerate with: python tests/test_inputs.py"
    )
    stale = [row for row in parameter_rows() if row not in text]
    assert not stale, (
        f"docs/parameters.md is stale; regenerate with: python tests/test_inputs.py\n{stale}"
    )


def test_every_params_field_has_a_spec() -> None:
    # The doc is generated from SPECS, so a field without a spec would be undocumented.
    assert [f.name for f in fields(Params)] == [spec.key for spec in SPECS]


def test_input_error_names_file_field_and_fix() -> None:
    err = InputError("p.toml", "d = -1 must be positive", field="d", fix="give a length in m")
    assert err.one_line() == "p.toml: d: d = -1 must be positive (give a length in m)"
    assert "\n" not in err.one_line()


if __name__ == "__main__":
    print(parameter_table())
