"""covproof.spacing and PRM's spacing items: "sparsely spread" read as one split window."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Polygon, box

from covproof.layout import Layout
from covproof.params import Params
from covproof.properties import check_prm, layout_outside
from covproof.properties.preconditions import NESTING, SPACING
from covproof.spacing import (
    box_gaps,
    is_in_one_window,
    max_cluster,
    split_levels,
    split_window,
    window_clearance,
    window_clusters,
)

P = Params()


def square(x: float, y: float, half: float = 0.5) -> Polygon:
    return box(x - half, y - half, x + half, y + half)


def layout_of(*obstacles: Polygon, field=(0.0, 0.0, 26.4, 60.0)) -> Layout:
    return Layout(box(*field), tuple(obstacles))


def test_the_split_window_sums_the_rejoin_geometry() -> None:
    # wall offset 0.15 + 0.15, two zigzag rows 2 * 3.3 cos(pi/4), lag bound 2, d_o 2.5
    assert split_window(P) == pytest.approx(0.3 + 2 * 3.3 / math.sqrt(2) + 2.0 + 2.5)
    assert split_window(P) == pytest.approx(9.4669, abs=1e-4)
    assert split_window(P.with_(lag_bound=3.0)) == pytest.approx(split_window(P) + 1.0)


@pytest.mark.parametrize(
    ("n", "levels"), [(5, 0), (6, 1), (8, 1), (10, 1), (11, 1), (12, 2), (14, 2), (23, 2), (24, 3)]
)
def test_split_levels_keep_every_half_at_three_robots(n: int, levels: int) -> None:
    assert split_levels(n) == levels


def test_max_cluster_per_reading() -> None:
    assert max_cluster(P) == 1
    assert max_cluster(P.with_(N=12)) == 2
    assert max_cluster(P, "corridor") is None
    with pytest.raises(ValueError, match="unknown spacing reading 'loose'"):
        max_cluster(P, "loose")


def test_window_is_strip_width_across_and_split_window_along() -> None:
    w, L = P.width, split_window(P)
    a = (0.0, 0.0, 1.0, 1.0)
    assert is_in_one_window(P, a, (1.0 + w - 0.01, 0.0, w + 3.0, 1.0))  # beside, just within
    assert not is_in_one_window(P, a, (1.0 + w, 0.0, w + 3.0, 1.0))  # a strip width across
    assert is_in_one_window(P, a, (0.0, 1.0 + L - 0.01, 1.0, L + 3.0))
    assert not is_in_one_window(P, a, (0.0, 1.0 + L, 1.0, L + 3.0))  # the gap equals the bound
    # Diagonal: close across and along at once.
    assert is_in_one_window(P, a, (5.0, 6.0, 6.0, 7.0))
    assert box_gaps(a, (5.0, 6.0, 6.0, 7.0)) == (4.0, 5.0)


@settings(max_examples=200, deadline=None, database=None, derandomize=True)
@given(
    st.floats(-30, 30),
    st.floats(-30, 30),
    st.floats(0.01, 1.0),
    st.floats(0, 2 * math.pi),
)
def test_a_disc_within_its_window_clearance_stays_out_of_the_window(
    x: float, y: float, share: float, angle: float
) -> None:
    """The generator's clearance and PRM's predicate are one reading: a disc of
    radius up to the clearance holds no obstacle in the window."""
    ob = (0.0, 0.0, 3.0, 2.0)
    clear = float(window_clearance(P, ob, np.array([[x, y]]))[0])
    if clear <= 0.0:
        return
    r = share * clear
    # The worst obstacle inside the disc reaches its edge towards the box.
    tip = (x + r * math.cos(angle), y + r * math.sin(angle))
    inner = (min(x, tip[0]), min(y, tip[1]), max(x, tip[0]), max(y, tip[1]))
    full = (x - r, y - r, x + r, y + r)
    assert not is_in_one_window(P, ob, full, tol=1e-9 * max(1.0, abs(x), abs(y)))
    assert not is_in_one_window(P, ob, inner, tol=1e-9 * max(1.0, abs(x), abs(y)))


def test_clusters_link_obstacles_through_the_window() -> None:
    L = split_window(P)
    a, b, c = square(5, 10), square(5, 10 + L - 1.0), square(5, 10 + 2 * L - 2.0)
    far = square(5, 10 + 4 * L)
    assert window_clusters(P, [a, b, c, far]) == [(0, 1, 2), (3,)]
    assert window_clusters(P, []) == []


def test_prm_refuses_two_obstacles_in_one_window_for_ten_robots() -> None:
    # 5 m apart along the strip: a half of 5 still split around the first meets the second.
    lay = layout_of(square(6, 20), square(6, 26))
    assert layout_outside(P, lay) == (NESTING,)
    v = check_prm(_trace(P, lay))
    assert v.verdict == "violated"
    item = next(it for it in v.details["items"] if it["key"] == NESTING)
    assert item["value"] == 2.0 and item["bound"] == 1.0 and item["margin"] == -1.0
    assert "closest: 0 and 1, 0 m across, 5 m along" in item["note"]
    assert "N = 10 nests 1 split(s)" in item["note"]


def test_prm_allows_one_obstacle_per_window() -> None:
    L = split_window(P)
    lay = layout_of(square(6, 10), square(6, 11 + L), square(6 + P.width + 1.0, 12))
    assert layout_outside(P, lay) == ()
    v = check_prm(_trace(P, lay))
    item = next(it for it in v.details["items"] if it["key"] == NESTING)
    assert item["status"] == "holds" and item["margin"] is None  # a count: no margin in m


def test_prm_allows_a_nested_split_for_twelve_robots_but_not_two() -> None:
    q = P.with_(N=12)
    two = layout_of(square(6, 20), square(6, 26))
    assert layout_outside(q, two) == ()
    three = layout_of(square(6, 20), square(6, 24.5), square(6, 29))  # pairwise < 9.47 m
    assert layout_outside(q, three) == (NESTING,)


def test_a_chain_of_obstacles_each_a_window_from_the_next_nests_only_two_deep() -> None:
    # 20, 26, 32: the first and the third are 11 m apart along the strip, more
    # than the window, so the split around the first has ended before the third
    # is met (review of the union-find reading, which refused this for N = 12).
    chain = layout_of(square(6, 20), square(6, 26), square(6, 32))
    assert layout_outside(P.with_(N=12), chain) == ()
    assert layout_outside(P, chain) == (NESTING,)  # ten robots still cannot nest one


def test_obstacles_in_different_strips_are_never_split_around_together() -> None:
    # Field 26.4 m wide: strips [0, 13.2] and [13.2, 26.4]. Each obstacle lies
    # wholly in its own strip, 12 m apart across (less than a strip width).
    apart = layout_of(box(2, 10, 4, 12), box(16, 10, 18, 12))
    assert layout_outside(P, apart) == ()
    # An obstacle straddling the strips' boundary is met in both.
    straddling = layout_of(box(2, 10, 4, 12), box(12, 14, 14.5, 16))
    assert layout_outside(P, straddling) == (NESTING,)


def test_the_corridor_reading_keeps_only_the_gap() -> None:
    lay = layout_of(square(6, 20), square(6, 26))
    assert layout_outside(P, lay, reading="corridor") == ()
    close = layout_of(square(6, 20), square(6, 22))  # 1 m apart: a narrow corridor
    assert layout_outside(P, close, reading="corridor") == (SPACING,)
    assert layout_outside(P, close) == (SPACING, NESTING)


def _trace(params: Params, layout: Layout):
    from tracekit import make_trace, straight

    n = params.N
    pos = np.stack([straight((1.0 + i, 1.0), (1.0 + i, 2.0), 2) for i in range(n)], axis=1)
    return make_trace(pos, params=params, layout=layout)


#: Layouts found by `covproof check` (seeds 0-3, reference setting) after the
#: split-window reading, and three runs that still refused a split
#: (docs/findings.md, "Generated layouts inside the preconditions").
F2_FOUND = (
    "check-seed0-frm-n10",
    "check-seed1-ovl-n10",
    "check-seed2-cov-n10",
    "check-seed3-ovl-n10",
    "refused-after-projection-n10",
    "refused-late-rejoin-n10",
    "refused-stuck-half-n10",
)


@pytest.mark.parametrize("name", F2_FOUND)
def test_stored_check_layouts_are_inside_the_layout_preconditions(name: str) -> None:
    """Their findings are about the model or the algorithm, not about the layout:
    PRM's layout items hold (diameter, convex, disjoint, both spacing clauses)."""
    from pathlib import Path

    from covproof.layout import load_layout
    from covproof.params import load_params

    data = Path(__file__).resolve().parent / "data" / "f2"
    params = load_params(data / f"{name}.params.toml")
    layout = load_layout(data / f"{name}.geojson")
    assert params.N == 10 and layout.obstacles
    assert layout_outside(params, layout) == ()


@pytest.mark.parametrize(
    ("name", "n"),
    [
        ("nested-frm-n13", 13),
        ("open-nested-held-at-back-n12", 12),
        ("open-held-at-sliver-n14", 14),
        ("open-made-leader-pinned-n14", 14),
    ],
)
def test_stored_nested_split_layouts_are_inside_the_layout_preconditions(name: str, n: int) -> None:
    """The deep sample's layouts of docs/findings.md "Nested splits in the
    split-window distribution" are inside PRM's layout items, nesting included."""
    from pathlib import Path

    from covproof.layout import load_layout

    layout = load_layout(Path(__file__).resolve().parent / "data" / "f2" / f"{name}.geojson")
    assert layout.obstacles
    assert layout_outside(Params(N=n), layout) == ()


def test_overlapping_boxes_have_zero_gaps() -> None:
    # Round four (box_gaps 21, 28): a floor of 1 m (or none) on the gap along.
    assert box_gaps((0.0, 0.0, 2.0, 2.0), (1.0, 1.0, 3.0, 3.0)) == (0.0, 0.0)
    assert box_gaps((0.0, 0.0, 1.0, 1.0), (3.0, 1.5, 4.0, 2.0)) == (2.0, 0.5)


def test_the_largest_cluster_comes_first_whatever_its_indices() -> None:
    # Round four (window_clusters 25, 27): sorted by index alone, a lone
    # obstacle 0 came first and PRM saw a cluster of 1.
    L = split_window(P)
    far, a, b = square(6, 10 + 4 * L), square(6, 20), square(6, 26)
    assert window_clusters(P, [far, a, b]) == [(1, 2), (0,)]
    assert layout_outside(P, layout_of(far, a, b)) == (NESTING,)


def test_the_window_clearance_of_a_point_beside_the_box() -> None:
    # Round four (window_clearance 3 read y for x): 30 m beside a 3 m box,
    # level with it, the disc may reach 30 - 3 - width.
    out = window_clearance(P, (0.0, 0.0, 3.0, 2.0), np.array([[30.0, 1.0], [1.0, 30.0]]))
    assert out == pytest.approx([27.0 - P.width, 28.0 - split_window(P)])


def test_strip_membership_reads_the_obstacles_extent_across_the_strips() -> None:
    # A in strip 0 lies high along the strip (y 20-22 > the strip boundary's
    # x = 13.2): only its x extent says which strips it reaches into.
    apart = layout_of(box(2, 20, 4, 22), box(16, 22, 18, 24))
    assert layout_outside(P, apart) == ()


def test_the_fullest_strip_decides_wherever_it_lies() -> None:
    # One obstacle in strip 0, two in one window in strip 1 (N = 10: one too
    # many): PRM must report the pair, not the strip that comes first.
    lay = layout_of(box(2, 10, 4, 12), box(16, 30, 18, 32), box(16, 36, 18, 38))
    assert layout_outside(P, lay) == (NESTING,)
    v = check_prm(_trace(P, lay))
    item = next(it for it in v.details["items"] if it["key"] == NESTING)
    assert item["value"] == 2.0 and "obstacles 1, 2 in one window" in item["note"]


def test_a_pair_in_a_merged_last_strip_wider_than_the_strip_width_is_reported() -> None:
    # plan_strips merges a last sliver narrower than a robot into the strip
    # before it (here 13.4 m wide): two obstacles at its two edges, 13.21 m
    # apart across (more than the strip width), are met by the one group
    # sweeping it. PRM crashed here looking for the pair among the window
    # pairs, which also ask for less than a strip width across.
    lay = layout_of(box(13.25, 20, 13.35, 21), box(26.56, 20, 26.59, 21), field=(0, 0, 26.6, 60))
    assert layout_outside(P, lay) == (NESTING,)
    item = next(it for it in check_prm(_trace(P, lay)).details["items"] if it["key"] == NESTING)
    assert "closest: 0 and 1" in item["note"]
