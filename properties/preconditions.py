"""PRM: the paper's preconditions on the parameters and the layout, itemised.

Each item has a status: ``holds``, ``boundary`` (the value equals the bound
within rounding, e.g. the reference setting's d = s_r, which §3 uses although
§2.1 asks d < s_r) or ``violated``. PRM is violated if any item is; otherwise
it holds with the smallest item margin (0 for a boundary item). Margins are
in each item's unit (m, robots or rad).

Each item also has a ``scope``: ``params`` (the parameter set alone: the
user's question, checked once before a campaign), ``layout`` (the obstacles:
sizes, shape, spacing) or ``run`` (what happened in the run: refused splits,
subgroup sizes), and a stable ``key`` naming the precondition without the
numbers. A violation of any property is a counterexample to the paper only on
a run whose ``layout`` and ``run`` items all hold (:func:`outside_preconditions`);
docs/interpretation.md ("Sparsely spread") gives the reading of the spacing item.
"""

from __future__ import annotations

import math
from itertools import combinations
from typing import Any

import numpy as np
import shapely

from covproof.layout import Layout
from covproof.model import plan_strips
from covproof.params import Params
from covproof.properties.common import event_group, event_number, make_verdict
from covproof.spacing import (
    SPACING_READINGS,
    box_gaps,
    max_cluster,
    nesting_sets,
    paper_min_spacing,
    split_window,
)
from covproof.trace import Trace
from covproof.verdicts import Verdict

#: Relative tolerance for "equal to the bound".
PRM_RTOL = 1e-9
#: Largest relative excess of the convex hull's area that still counts as convex.
CONVEX_RTOL = 1e-9

#: Stable names of the layout- and run-level preconditions (the keys of
#: ``CampaignResult.outside_reasons``).
DIAMETER = "obstacle diameter <= (N/2 - 3) d"
SPACING = "obstacles sparsely spread (gap >= d)"
NESTING = "obstacles sparsely spread (no more per split window than nested splits allow)"
CONVEX = "obstacles convex"
DISJOINT = "obstacles disjoint"
SUBGROUP = "every subgroup formed has >= 3 robots"
REFUSED = "no split refused for a too-small subgroup"
#: Which precondition belongs to the layout and which to the run.
LAYOUT_KEYS: tuple[str, ...] = (DIAMETER, SPACING, NESTING, CONVEX, DISJOINT)
#: The reading of "sparsely spread" PRM checks (``covproof.spacing``).
SPACING_READING = SPACING_READINGS[0]
RUN_KEYS: tuple[str, ...] = (SUBGROUP, REFUSED)


def obstacle_diameter(polygon: shapely.Polygon) -> float:
    """Largest vertex-to-vertex distance of a polygon (its diameter)."""
    v = np.asarray(polygon.exterior.coords)[:-1]
    if len(v) < 2:
        return 0.0
    return float(np.hypot(*(v[:, None, :] - v[None, :, :]).transpose(2, 0, 1)).max())


def _item(
    name: str,
    value: float,
    bound: float,
    strict: bool,
    section: str,
    unit: str = "m",
    upper: bool = True,
    note: str = "",
    key: str = "",
    scope: str = "params",
) -> dict[str, Any]:
    """One precondition ``value < bound`` (``upper``) or ``value > bound``; strict or not."""
    margin = (bound - value) if upper else (value - bound)
    tol = PRM_RTOL * max(1.0, abs(value), abs(bound))
    if abs(margin) <= tol:
        # At the bound: allowed by a closed bound, the boundary case of a strict one.
        status, margin = ("boundary" if strict else "holds"), 0.0
    elif margin < 0.0:
        status = "violated"
    else:
        status = "holds"
    op = ("<" if strict else "<=") if upper else (">" if strict else ">=")
    return {
        "name": name,
        "relation": op,
        "value": float(value),
        "bound": float(bound),
        "margin": float(margin),
        "unit": unit,
        "status": status,
        "section": section,
        "note": note,
        "key": key or name,
        "scope": scope,
    }


def precondition_items(trace: Trace) -> list[dict[str, Any]]:
    """Every precondition of §2.1-2.4 as an item (see the module docstring)."""
    p = trace.params
    items = [
        _item(
            "s_t > s_r / 2",
            p.s_t,
            p.s_r / 2.0,
            True,
            "§2.1 (1)",
            upper=False,
            note="neighbouring target discs overlap",
        ),
        _item("s_t < s_r", p.s_t, p.s_r, True, "§2.1 (1)"),
        _item("d < s_r", p.d, p.s_r, True, "§2.1", note="§3 uses d = s_r"),
        _item(
            "d < 2 s_t",
            p.d,
            2.0 * p.s_t,
            True,
            "§2.1, Figure 1",
            note="target discs of formation neighbours overlap",
        ),
        _item("d_o < s_r", p.d_o, p.s_r, True, "§2.2"),
        _item("gamma > 0", p.gamma, 0.0, True, "§2.2", unit="rad", upper=False),
        _item("gamma < pi/4", p.gamma, math.pi / 4.0, True, "§2.2", unit="rad"),
        _item(
            "subgroup size N/2 >= 3",
            float(p.N // 2),
            3.0,
            False,
            "§2.3",
            unit="robots",
            upper=False,
        ),
    ]
    sizes = _split_sizes(trace)
    if sizes:
        items.append(
            _item(
                SUBGROUP,
                float(min(sizes)),
                3.0,
                False,
                "§2.3",
                unit="robots",
                upper=False,
                scope="run",
            )
        )
    refused = trace.events_of("split_refused")
    if refused:
        e = refused[0]
        size = event_number(e, "size", 0)
        items.append(
            {
                "name": REFUSED,
                "relation": ">=",
                "value": size,
                "bound": 3.0,
                "margin": -float(len(refused)),
                "unit": "splits",
                "status": "violated",
                "section": "§2.3",
                "note": f"{len(refused)} split(s) refused, first at t = {e.t:.3f} s (subgroup of {int(size)})",
                "key": REFUSED,
                "scope": "run",
            }
        )
    paper_width = (p.N / 2.0 - 1.0) * p.d
    widest = max([s.width for s in trace.strips] + [p.width])
    items.append(_item("strip width <= (N/2 - 1) d", widest, paper_width, False, "§2.2, §2.4"))
    items += layout_items(p, trace.layout)
    return items


def layout_items(
    params: Params, layout: Layout, reading: str = SPACING_READING
) -> list[dict[str, Any]]:
    """The layout-level preconditions (obstacle sizes, shape, spacing): no run needed.

    ``reading`` is the reading of "sparsely spread" (``covproof.spacing``):
    ``split-window`` adds the split-window item to the corridor one.
    """
    max_diam = (params.N / 2.0 - 3.0) * params.d
    diameters = [obstacle_diameter(ob) for ob in layout.obstacles]
    if diameters:
        j = int(np.argmax(diameters))
        name = f"{DIAMETER} (largest: obstacle {j})"
        value = diameters[j]
    else:
        name, value = f"{DIAMETER} (no obstacles)", 0.0
    items = [_item(name, value, max_diam, False, "§2.2", key=DIAMETER, scope="layout")]
    items.append(_convexity_item(layout))
    items.append(_disjoint_item(layout))
    items.append(_spacing_item(params, layout))
    cap = max_cluster(params, reading)
    if cap is not None:
        items.append(_window_item(params, layout, cap))
    return items


def outside_preconditions(items: list[dict[str, Any]]) -> tuple[str, ...]:
    """Keys of the violated layout- and run-level items, in a fixed order (empty: inside)."""
    bad = {it.get("key") for it in items if it.get("status") == "violated"}
    return tuple(k for k in (*LAYOUT_KEYS, *RUN_KEYS) if k in bad)


def layout_outside(
    params: Params, layout: Layout, reading: str = SPACING_READING
) -> tuple[str, ...]:
    """:func:`outside_preconditions` of the layout alone (before or without a run)."""
    return outside_preconditions(layout_items(params, layout, reading))


def verdict_outside(verdict: Verdict) -> tuple[str, ...]:
    """:func:`outside_preconditions` of a PRM verdict's ``details["items"]``."""
    return outside_preconditions(list((verdict.details or {}).get("items", ())))


def _split_sizes(trace: Trace) -> list[int]:
    sizes = []
    for e in trace.events_of("split"):
        group = event_group(e)
        if group is None or len(e.robots) < 2:
            continue
        lo, hi = group
        j = min(e.robots[0], e.robots[1])
        sizes += [j - lo + 1, hi - j]
    return sizes


def _convexity_item(layout: Layout) -> dict[str, Any]:
    worst, which = 0.0, -1
    for j, ob in enumerate(layout.obstacles):
        excess = (ob.convex_hull.area - ob.area) / max(ob.convex_hull.area, 1e-300)
        if excess > worst:
            worst, which = excess, j
    ok = worst <= CONVEX_RTOL
    note = "" if ok else f"obstacle {which} is not convex"
    # Convexity is yes or no: no margin enters PRM's.
    return {
        "name": "obstacles convex (hull-area excess, relative)",
        "relation": "<=",
        "value": worst,
        "bound": CONVEX_RTOL,
        "margin": math.inf,
        "unit": "",
        "status": "holds" if ok else "violated",
        "section": "§1, §2.2",
        "note": note,
        "key": CONVEX,
        "scope": "layout",
    }


def _disjoint_item(layout: Layout) -> dict[str, Any]:
    obs = layout.obstacles
    if len(obs) < 2:
        return {
            "name": "obstacles disjoint",
            "relation": ">",
            "value": math.inf,
            "bound": 0.0,
            "margin": math.inf,
            "unit": "m",
            "status": "holds",
            "section": "§2.2",
            "note": "fewer than two obstacles",
            "key": DISJOINT,
            "scope": "layout",
        }
    gaps = [
        (float(shapely.distance(a, b)), i, j) for (i, a), (j, b) in combinations(enumerate(obs), 2)
    ]
    gap, i, j = min(gaps)
    item = _item(
        f"obstacles disjoint (closest: {i} and {j})",
        gap,
        0.0,
        True,
        "§2.2",
        upper=False,
        key=DISJOINT,
        scope="layout",
    )
    if item["status"] == "boundary":
        item["status"] = "violated"  # touching obstacles are not disjoint
    return item


def _spacing_item(params: Params, layout: Layout) -> dict[str, Any]:
    """§1 "convex obstacles sparsely spread": no two obstacles closer than d (a corridor)."""
    bound = paper_min_spacing(params)
    obs = layout.obstacles
    if len(obs) < 2:
        item = _item(
            f"{SPACING} (fewer than two obstacles)",
            math.inf,
            bound,
            False,
            "§1",
            upper=False,
            key=SPACING,
            scope="layout",
        )
        item["value"], item["margin"] = math.inf, math.inf
        return item
    gaps = [
        (float(shapely.distance(a, b)), i, j) for (i, a), (j, b) in combinations(enumerate(obs), 2)
    ]
    gap, i, j = min(gaps)
    return _item(
        f"{SPACING} (closest: {i} and {j})",
        gap,
        bound,
        False,
        "§1",
        upper=False,
        note="a narrower passage is the maze-like structure the paper excludes",
        key=SPACING,
        scope="layout",
    )


def _window_item(params: Params, layout: Layout, cap: int) -> dict[str, Any]:
    """§1 "sparsely spread" and §2.3: no more obstacles in one split window than splits can nest.

    The item's value is the size of the largest set of obstacles reaching into
    one strip and pairwise "in one split window" (``covproof.spacing.nesting_sets``),
    its bound the nesting levels the group size allows; the note names the
    closest pair of that set.
    """
    obs = layout.obstacles
    strips = [(st.x_min, st.x_max) for st in plan_strips(params, layout)]
    sets = nesting_sets(params, obs, strips)
    largest = sets[0] if sets else ()
    window = split_window(params)
    note = (
        f"split window: closer than the strip width {params.width:.3g} m across and "
        f"{window:.3g} m along the strips; N = {params.N} nests {cap} split(s)"
    )
    if len(largest) > 1:
        # every pair of the set is in one window along its strip (nesting_sets)
        gaps = [(box_gaps(obs[i].bounds, obs[j].bounds), i, j) for i, j in combinations(largest, 2)]
        (across, along), i, j = min(gaps, key=lambda g: g[0][1])
        note += (
            f"; obstacles {', '.join(map(str, largest))} in one window "
            f"(closest: {i} and {j}, {across:.3g} m across, {along:.3g} m along)"
        )
    item = _item(
        f"{NESTING} (most in one strip's window: {len(largest)})",
        float(len(largest)),
        float(cap),
        False,
        "§1, §2.3",
        unit="obstacles",
        note=note,
        key=NESTING,
        scope="layout",
    )
    if item["status"] == "holds":
        item["margin"] = math.inf  # a count, not a distance: it does not enter PRM's margin
    return item


def check_prm(trace: Trace) -> Verdict:
    """PRM: the paper's preconditions hold for the parameters and the layout.

    ``details["items"]`` lists each with status holds / boundary / violated.
    """
    items = precondition_items(trace)
    bad = [it for it in items if it["status"] == "violated"]
    boundary = [it for it in items if it["status"] == "boundary"]
    finite = [it["margin"] for it in items if math.isfinite(it["margin"])]
    margin = min(finite) if finite else None
    details = {
        "items": [
            {
                k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                for k, v in it.items()
            }
            for it in items
        ]
    }
    p = trace.params
    if bad:
        it = bad[0]
        witness = {
            "item": it["name"],
            "value": it["value"],
            "bound": it["bound"],
            "section": it["section"],
        }
        more = f" (and {len(bad) - 1} more)" if len(bad) > 1 else ""
        msg = f"precondition {it['name']} fails: {it['value']:.6g} against {it['bound']:.6g} ({it['section']}){more}"
        if it.get("note"):
            msg += f"; {it['note']}"
        return make_verdict("PRM", "violated", margin, witness, msg, details)
    msg = f"all {len(items)} preconditions hold"
    if boundary:
        notes = []
        for it in boundary:
            if it["name"] == "d < s_r":
                notes.append(f"d = s_r = {p.s_r:g}: boundary case of d < s_r (§2.1); §3 uses it")
            else:
                notes.append(
                    f"{it['name']} at its bound {it['bound']:.6g} ({it['section']}): boundary case"
                )
        msg = f"all {len(items)} preconditions hold or sit on their bound; " + "; ".join(notes)
    else:
        msg += f" (smallest margin {margin:.4g})" if margin is not None else ""
    return make_verdict("PRM", "holds", margin, None, msg, details)
