"""Valid obstacle layouts by construction: no rejection, no ``assume``.

Obstacles are placed one after the other in what is still free. A grid of
candidate centres covers the field; each cell knows its *clearance* (distance
to the allowed region's edge and, less the gap, to every obstacle placed so
far). A new obstacle picks a cell whose clearance is at least the smallest
radius, takes a radius within that clearance and the diameter bound, and
draws a convex shape inside that disc (:mod:`covproof.generators.shapes`), so
it is inside the field and at least ``min_gap`` from every other obstacle.

Shrinking: obstacles are a ``st.lists`` (the shrinker deletes them), sizes
shrink towards ``min_radius``, shapes towards a triangle, placement towards
the plain "free" mode and the first free cell.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from covproof.generators.shapes import KINDS, ShapeSpec, make_shape, shape_specs
from hypothesis import strategies as st
from shapely.geometry import Polygon

from covproof.layout import Layout, make_layout
from covproof.params import Params

#: Placement modes in shrink order.
MODES: tuple[str, ...] = ("free", "straddle", "cluster")

#: Resolution of the integers that pick cells and sizes.
_STEPS = 1000


@dataclass(frozen=True, slots=True)
class ObstacleSpec:
    """Where and how big one obstacle is, relative to what is still free.

    Attributes
    ----------
    mode
        ``free``: any free cell; ``straddle``: a free cell on an interior
        strip boundary; ``cluster``: a free cell near the previous obstacle
        (within ``s_r`` of it, so a split subgroup meets both).
    pick
        Which candidate cell, as a fraction ``pick / 1000`` of the list.
    size
        Radius between ``min_radius`` and the cell's clearance, ``size / 1000``.
    shape
        The shape drawn inside the disc.
    """

    mode: str
    pick: int
    size: int
    shape: ShapeSpec


@dataclass(frozen=True, slots=True)
class LayoutOptions:
    """Everything the layout strategy needs besides the parameters (picklable).

    Attributes
    ----------
    field
        ``(x0, y0, x1, y1)``, or ``None`` to draw a field of ``strips`` strips
        of width ``params.width`` and a length in ``length`` (whole metres).
    max_obstacles
        Upper bound on the number of obstacles.
    max_diameter
        Obstacle diameter bound, m; ``None``: the paper's ``(N/2 - 3) d``.
    min_radius
        Smallest obstacle circumradius, m.
    min_gap
        Smallest distance between two obstacles, and from an obstacle to the
        field's long edges, m.
    end_margin
        Band kept free at both ends of the field, m (the formation starts and
        ends strips there); ``None``: ``d + robot_diameter``.
    cell
        Pitch of the grid of candidate centres, m.
    strips, length
        Ranges for a drawn field.
    kinds
        Shape kinds, simplest first.
    """

    field: tuple[float, float, float, float] | None = None
    max_obstacles: int = 4
    max_diameter: float | None = None
    min_radius: float = 0.25
    min_gap: float = 0.1
    end_margin: float | None = None
    cell: float = 0.5
    strips: tuple[int, int] = (1, 2)
    length: tuple[int, int] = (30, 50)
    kinds: tuple[str, ...] = KINDS


def paper_max_diameter(params: Params) -> float:
    """The paper's obstacle diameter bound ``(N/2 - 3) d`` (§2.2), at least 0."""
    return max((params.N / 2.0 - 3.0) * params.d, 0.0)


def obstacle_specs(kinds: tuple[str, ...] = KINDS) -> st.SearchStrategy[ObstacleSpec]:
    """Strategy for :class:`ObstacleSpec`; shrinks to a small triangle in the first free cell."""
    return st.builds(
        ObstacleSpec,
        mode=st.sampled_from(MODES),
        pick=st.integers(0, _STEPS - 1),
        size=st.integers(0, _STEPS),
        shape=shape_specs(kinds),
    )


def fields(
    params: Params, strips: tuple[int, int] = (1, 2), length: tuple[int, int] = (30, 50)
) -> st.SearchStrategy[tuple[float, float, float, float]]:
    """Strategy for field rectangles of whole strips: ``(0, 0, k W, L)``.

    Shrinks towards one strip and the shortest length.
    """
    width = params.width
    return st.tuples(st.integers(*strips), st.integers(*length)).map(
        lambda kl: (0.0, 0.0, kl[0] * width, float(kl[1]))
    )


def place_obstacles(
    params: Params,
    field: tuple[float, float, float, float],
    specs: list[ObstacleSpec] | tuple[ObstacleSpec, ...],
    options: LayoutOptions = LayoutOptions(),
    name: str = "generated",
) -> Layout:
    """Place ``specs`` one after the other in what is still free.

    A spec with no room left (no free cell of clearance ``min_radius``) is
    skipped, so the result is always a valid layout.

    Parameters
    ----------
    params
        The strip width ``params.width`` locates strip boundaries; ``d`` and
        ``s_r`` size the default margins and the cluster band.
    field
        ``(x0, y0, x1, y1)``.
    specs
        What to place, in order.
    options
        Bounds and margins (:class:`LayoutOptions`).
    """
    x0, y0, x1, y1 = field
    max_d = paper_max_diameter(params) if options.max_diameter is None else options.max_diameter
    r_cap = max_d / 2.0
    end = params.d + params.robot_diameter if options.end_margin is None else options.end_margin
    gap = options.min_gap
    ax0, ax1, ay0, ay1 = x0 + gap, x1 - gap, y0 + end, y1 - end
    if (
        r_cap < options.min_radius
        or ax1 - ax0 < 2 * options.min_radius
        or ay1 - ay0 < 2 * options.min_radius
    ):
        return make_layout(field, [], name=name)
    xs = np.arange(ax0 + options.cell / 2.0, ax1, options.cell)
    ys = np.arange(ay0 + options.cell / 2.0, ay1, options.cell)
    gx, gy = np.meshgrid(xs, ys)
    centres = np.column_stack([gx.ravel(), gy.ravel()])
    clearance = np.minimum.reduce(
        [centres[:, 0] - ax0, ax1 - centres[:, 0], centres[:, 1] - ay0, ay1 - centres[:, 1]]
    )
    points = shapely.points(centres)
    boundaries = x0 + params.width * np.arange(1, int(np.ceil((x1 - x0) / params.width - 1e-9)))
    placed: list[Polygon] = []
    for spec in specs:
        free = clearance >= options.min_radius
        if not free.any():
            break
        candidates = _candidates(
            spec.mode, free, centres, points, placed, boundaries, options.cell, gap, params.s_r
        )
        k = int(candidates[spec.pick * len(candidates) // _STEPS])
        r_max = min(float(clearance[k]), r_cap)
        radius = options.min_radius + (r_max - options.min_radius) * spec.size / _STEPS
        obstacle = make_shape(spec.shape, (float(centres[k, 0]), float(centres[k, 1])), radius)
        placed.append(obstacle)
        # Every centre's room shrinks to its distance to the new obstacle, less the gap.
        clearance = np.minimum(clearance, shapely.distance(points, obstacle) - gap)
    return make_layout(field, placed, name=name)


def _candidates(
    mode: str,
    free: np.ndarray,
    centres: np.ndarray,
    points: np.ndarray,
    placed: list[Polygon],
    boundaries: np.ndarray,
    cell: float,
    gap: float,
    s_r: float,
) -> np.ndarray:
    """Indices of free cells for ``mode``; all free cells when the mode has none."""
    mask = free
    if mode == "straddle" and boundaries.size:
        near = np.min(np.abs(centres[:, 0, None] - boundaries[None, :]), axis=1) <= cell / 2.0
        mask = free & near
    elif mode == "cluster" and placed:
        dist = shapely.distance(points, placed[-1])
        mask = free & (dist <= s_r + gap)
    if not mask.any():
        mask = free
    return np.flatnonzero(mask)


def layouts(
    params: Params,
    field: tuple[float, float, float, float] | None = None,
    max_obstacles: int = 4,
    max_diameter: float | None = None,
    **options: object,
) -> st.SearchStrategy[Layout]:
    """Strategy for valid layouts: disjoint convex obstacles inside a field.

    Parameters
    ----------
    params
        Parameter set: strip width, default diameter bound and margins.
    field
        ``(x0, y0, x1, y1)``; ``None`` draws whole strips (see :func:`fields`).
    max_obstacles
        Upper bound on the number of obstacles (the shrinker removes them).
    max_diameter
        Obstacle diameter bound, m; ``None``: the paper's ``(N/2 - 3) d``.
    **options
        Any other :class:`LayoutOptions` field (``min_radius``, ``min_gap``,
        ``end_margin``, ``cell``, ``strips``, ``length``, ``kinds``).

    Examples
    --------
    >>> from hypothesis import given
    >>> @given(layouts(Params(), max_obstacles=2))
    ... def test_something(layout): ...
    """
    opts = LayoutOptions(
        field=field, max_obstacles=max_obstacles, max_diameter=max_diameter, **options
    )  # type: ignore[arg-type]
    return layouts_from_options(params, opts)


def layouts_from_options(params: Params, options: LayoutOptions) -> st.SearchStrategy[Layout]:
    """:func:`layouts` with the options as one picklable value (campaign workers use this)."""
    field_st = (
        st.just(options.field)
        if options.field is not None
        else fields(params, options.strips, options.length)
    )
    specs_st = st.lists(obstacle_specs(options.kinds), max_size=options.max_obstacles)
    return st.tuples(field_st, specs_st).map(
        lambda fs: place_obstacles(params, fs[0], fs[1], options)
    )
