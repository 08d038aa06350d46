"""The package's folders are its architecture: imports run one way, through each stage's API.

Stages, lowest first (a module may import its own stage and any lower one)::

    formats (errors, io, params, layout, spacing, trace, verdicts)
    <- model
    <- coverage, generators
    <- properties, bounds
    <- campaign, report
    <- testing
    <- cli

Another stage is imported through its package (``covproof.model``), never
through one of its modules (``covproof.model.engine``); the file formats are
top-level modules, each its own API. Every ``import`` statement counts,
including those inside functions: a lazy import still ties the stages.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
#: Source folders and the package names they are installed as (pyproject's package-dir).
SOURCES = {
    "covproof": ROOT / "covproof",
    "covproof.properties": ROOT / "properties",
    "covproof.generators": ROOT / "generators",
}
FORMATS = {"errors", "io", "params", "layout", "geo", "spacing", "trace", "verdicts", "limits"}
RANK = {
    "formats": 0,
    "model": 1,
    "baseline": 1,
    "coverage": 2,
    "generators": 2,
    "properties": 3,
    "bounds": 3,
    "campaign": 4,
    "report": 4,
    "testing": 5,
    "cli": 6,
    "__main__": 7,
}
MAX_LINES = 600


def modules() -> dict[str, Path]:
    """Every module of the installed package, by dotted name."""
    found: dict[str, Path] = {}
    for package, folder in SOURCES.items():
        for path in sorted(folder.rglob("*.py")):
            parts = list(path.relative_to(folder).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            name = ".".join([package, *parts])
            if package == "covproof" and parts[:1] in (["properties"], ["generators"]):
                continue
            found[name] = path
    return found


def stage_of(module: str) -> str:
    """The stage a dotted module name belongs to."""
    parts = module.split(".")
    if len(parts) == 1 or parts[1] in FORMATS:
        return "formats"
    return parts[1]


def imports_of(path: Path, module: str) -> list[tuple[str, int]]:
    """``(imported module, line)`` for every import statement of a file."""
    tree = ast.parse(path.read_text(), str(path))
    is_package = path.name == "__init__.py"
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, node.lineno) for a in node.names if a.name.startswith("covproof")]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = module.split(".")[: len(module.split(".")) - node.level + is_package]
                base = ".".join([*anchor, base] if base else anchor)
            if not base.startswith("covproof"):
                continue
            if base == "covproof":
                # ``from covproof import X``: X is a format module or a name of the top package.
                out += [
                    (f"covproof.{a.name}" if a.name in FORMATS else "covproof", node.lineno)
                    for a in node.names
                ]
            else:
                out.append((base, node.lineno))
    return out


MODULES = modules()


def test_the_tree_has_the_stages_and_a_small_top():
    top = [m for m in MODULES if m.count(".") == 1 and MODULES[m].name != "__init__.py"]
    assert len(top) <= 12, top
    for stage in ("model", "coverage", "bounds", "campaign", "report", "cli"):
        assert f"covproof.{stage}" in MODULES


def test_every_stage_init_says_what_goes_in_and_out():
    for stage in ("model", "baseline", "coverage", "bounds", "campaign", "report"):
        doc = ast.get_docstring(ast.parse(MODULES[f"covproof.{stage}"].read_text())) or ""
        assert "In:" in doc and "Out:" in doc and "Open " in doc, stage


@pytest.mark.parametrize("module", sorted(MODULES))
def test_imports_run_downwards_through_each_stage_api(module):
    own = stage_of(module)
    bad = []
    for target, line in imports_of(MODULES[module], module):
        other = stage_of(target)
        if other == own:
            continue
        if RANK[other] > RANK[own]:
            bad.append(f"line {line}: {own} imports {target}, a higher stage ({other})")
        elif RANK[other] == RANK[own] and other not in SAME_RANK_ALLOWED.get(own, ()):
            bad.append(f"line {line}: {own} imports {target}, a stage of the same rank")
        elif other != "formats" and target != f"covproof.{other}":
            bad.append(f"line {line}: imports {target}, not the stage API covproof.{other}")
    assert not bad, "\n".join(bad)


#: Same-rank stages one may use, one way only (so no cycle between them).
SAME_RANK_ALLOWED = {
    "campaign": ("report",),
    "properties": (),
    "bounds": (),
    "baseline": ("model",),
}


def test_no_import_cycle_between_modules():
    graph = {m: set() for m in MODULES}
    for module, path in MODULES.items():
        for target, _ in imports_of(path, module):
            # A submodule importing its own package's __init__ is how Python works, not a cycle.
            if module.startswith(target + "."):
                continue
            if target in graph and target != module:
                graph[module].add(target)
    # Intra-stage imports go to modules; an __init__ only gathers them, so drop
    # the edges into a package from its own submodules (handled above) and look
    # for cycles among the rest.
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                return [*stack[stack.index(nxt) :], nxt]
            if nxt not in state and (cycle := visit(nxt)):
                return cycle
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (cycle := visit(node)):
            pytest.fail("import cycle: " + " -> ".join(cycle))


@pytest.mark.parametrize("module", sorted(MODULES))
def test_modules_stay_readable_in_size(module):
    lines = len(MODULES[module].read_text().splitlines())
    assert lines <= MAX_LINES, f"{module}: {lines} lines (keep modules under ~{MAX_LINES})"
