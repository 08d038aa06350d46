"""Valid obstacle layouts by construction: no rejection, no ``assume``.

Obstacles are placed one after the other in what is still free. Each one
names a *target* point (offsets from the middle of the allowed region) and a
radius; its centre is the target itself when the target has *clearance*
(distance to the allowed region's edge, less the gap to every obstacle
placed so far, and, under the ``split-window`` reading of "sparsely spread",
the window clearance of every cluster it may not join: :mod:`covproof.spacing`)
for the smallest radius, else the nearest cell of a grid of candidate centres
that has. The radius is cut to that clearance and to the diameter bound, and
a convex shape is drawn inside the disc (:mod:`covproof.generators.shapes`),
so the obstacle is inside the field, at least the gap from every other one
and inside PRM's layout-level preconditions.

Shrinking: each of ``max_obstacles`` slots has a presence flag that shrinks
to False, so the shrinker removes obstacles one by one; removing one only
frees room, so the others keep their centres and sizes; shapes
shrink towards a triangle, sizes towards ``min_radius``, placement towards
the plain "free" mode and the middle of the region.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from hypothesis import strategies as st
from shapely.geometry import Polygon

from covproof.generators.shapes import (
    KINDS,
    ShapeSpec,
    bounded_integers,
    centred_integers,
    make_shape,
    shape_specs,
)
from covproof.layout import Layout, make_layout
from covproof.params import Params
from covproof.spacing import (
    SPACING_READINGS,
    check_reading,
    max_cluster,
    paper_min_spacing,
    window_clearance,
    window_clusters,
)

#: Placement modes in shrink order.
MODES: tuple[str, ...] = ("free", "straddle", "cluster")

#: Resolution of the integers that pick cells and sizes.
_STEPS = 1000


@dataclass(frozen=True, slots=True)
class ObstacleSpec:
    """What one obstacle looks like and where it goes, as bounded integers.

    Attributes
    ----------
    shape
        The shape drawn inside the disc.
    size
        Radius ``min_radius + size / 1000 * (max_diameter / 2 - min_radius)``,
        cut to the clearance at the centre.
    mode
        ``free``: the target point; ``straddle``: the target moved onto the
        nearest interior strip boundary; ``cluster``: a point near the previous
        obstacle (in the direction ``px``, at most ``s_r`` beyond its disc), so
        a split subgroup meets both (where N nests that split; else the
        point has no room and the obstacle goes one split window away).
    px, py
        The target, as offsets ``/ 1000`` from the middle of the allowed
        region (``-500`` to ``500``: edge to edge).
    """

    shape: ShapeSpec
    size: int
    mode: str
    px: int
    py: int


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
        Smallest distance from an obstacle to the field's long edges, m (and
        between two obstacles when ``spacing`` is smaller).
    spacing
        Smallest distance between two obstacles, m; ``None``: the corridor
        clause of "sparsely spread", ``d`` (:func:`covproof.spacing.paper_min_spacing`).
    sparse
        The reading of "sparsely spread" (:data:`covproof.spacing.SPACING_READINGS`):
        ``split-window`` (default) also keeps every cluster of obstacles in one
        split window within what nested splits allow (for N = 8 to 11: one
        obstacle per window), as PRM checks; ``corridor`` only the gap.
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
    spacing: float | None = None
    sparse: str = SPACING_READINGS[0]
    end_margin: float | None = None
    cell: float = 0.5
    strips: tuple[int, int] = (1, 2)
    length: tuple[int, int] = (30, 50)
    kinds: tuple[str, ...] = KINDS

    def __post_init__(self) -> None:
        check_reading(self.sparse)


def paper_max_diameter(params: Params) -> float:
    """The paper's obstacle diameter bound ``(N/2 - 3) d`` (§2.2), at least 0."""
    return max((params.N / 2.0 - 3.0) * params.d, 0.0)


def outside_options(params: Params, options: LayoutOptions) -> LayoutOptions:
    """``options`` widened past the geometric preconditions (``covproof check --outside``).

    Obstacles up to the paper's strip width ``(N/2 - 1) d`` across (twice
    the bound for the reference setting), as close as ``min_gap`` and as
    many in one split window as fit (the ``corridor`` reading, with that gap).
    """
    from dataclasses import replace

    wide = max((params.N / 2.0 - 1.0) * params.d, paper_max_diameter(params))
    return replace(options, max_diameter=wide, spacing=options.min_gap, sparse="corridor")


def obstacle_gap(params: Params, options: LayoutOptions) -> float:
    """The smallest gap placed between two obstacles, m."""
    spacing = paper_min_spacing(params) if options.spacing is None else options.spacing
    return max(spacing, options.min_gap)


def obstacle_specs(kinds: tuple[str, ...] = KINDS) -> st.SearchStrategy[ObstacleSpec]:
    """Strategy for :class:`ObstacleSpec`; shrinks to a small triangle in the middle of the region."""
    # Shape first, then size, then placement: the shrinker minimises earlier
    # choices first, so fewer vertices win over a smaller radius.
    return st.builds(
        ObstacleSpec,
        shape=shape_specs(kinds),
        size=st.integers(0, _STEPS),
        mode=st.sampled_from(MODES),
        px=centred_integers(_STEPS // 2),
        py=centred_integers(_STEPS // 2),
    )


def fields(
    params: Params, strips: tuple[int, int] = (1, 2), length: tuple[int, int] = (30, 50)
) -> st.SearchStrategy[tuple[float, float, float, float]]:
    """Strategy for field rectangles of whole strips: ``(0, 0, k W, L)``.

    Shrinks towards one strip and the shortest length.
    """
    width = params.width
    return st.tuples(bounded_integers(*strips), bounded_integers(*length)).map(
        lambda kl: (0.0, 0.0, kl[0] * width, float(kl[1]))
    )


class _Room:
    """Clearance of candidate centres in the allowed region, given the obstacles placed.

    The clearance of a point is the largest radius of a disc there whose
    obstacle stays in the region, ``gap`` from every obstacle placed and,
    with a cluster cap (the split-window reading, :mod:`covproof.spacing`),
    out of the split window of every cluster it may not join: it may join
    one cluster only if that leaves at most ``cap`` obstacles in it.
    """

    def __init__(
        self,
        region: tuple[float, float, float, float],
        gap: float,
        cell: float,
        params: Params,
        cap: int | None,
    ) -> None:
        self.region = region
        self.gap = gap
        self.cell = cell
        self.params = params
        self.cap = cap
        self.placed: list[Polygon] = []
        self._clusters: list[tuple[int, ...]] = []
        self._grid: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._windows: list[np.ndarray] = []  # per placed obstacle, on the grid

    def clearance(self, x: float, y: float) -> float:
        ax0, ay0, ax1, ay1 = self.region
        c = min(x - ax0, ax1 - x, y - ay0, ay1 - y)
        if self.placed and c > 0.0:
            c = min(
                c, float(np.min(shapely.distance(shapely.points(x, y), self.placed))) - self.gap
            )
            if self.cap is not None:
                point = np.array([[x, y]])
                each = [window_clearance(self.params, ob.bounds, point) for ob in self.placed]
                c = min(c, float(self._window_limit(each)[0]))
        return c

    def grid(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(centres, points, clearance)`` of every cell, built when first needed."""
        if self._grid is None:
            ax0, ay0, ax1, ay1 = self.region
            xs = np.arange(ax0 + self.cell / 2.0, ax1, self.cell)
            ys = np.arange(ay0 + self.cell / 2.0, ay1, self.cell)
            gx, gy = np.meshgrid(xs, ys)
            centres = np.column_stack([gx.ravel(), gy.ravel()])
            clearance = np.minimum.reduce(
                [centres[:, 0] - ax0, ax1 - centres[:, 0], centres[:, 1] - ay0, ay1 - centres[:, 1]]
            )
            points = shapely.points(centres)
            for ob in self.placed:
                clearance = np.minimum(clearance, shapely.distance(points, ob) - self.gap)
            self._grid = (centres, points, clearance)
            if self.cap is not None:
                self._windows = [
                    window_clearance(self.params, ob.bounds, centres) for ob in self.placed
                ]
        centres, points, clearance = self._grid
        if self.cap is not None and self.placed:
            clearance = np.minimum(clearance, self._window_limit(self._windows))
        return centres, points, clearance

    def best_cell(self, x: float, y: float, want: float) -> tuple[float, float, float]:
        """The cell nearest to ``(x, y)`` with clearance ``want``, else the roomiest cell.

        Returns ``(cx, cy, clearance)``.
        """
        centres, _points, clearance = self.grid()
        roomy = np.flatnonzero(clearance >= want)
        if roomy.size == 0:
            roomy = np.flatnonzero(clearance >= clearance.max())
        k = roomy[np.argmin(np.hypot(centres[roomy, 0] - x, centres[roomy, 1] - y))]
        return float(centres[k, 0]), float(centres[k, 1]), float(clearance[k])

    def add(self, obstacle: Polygon) -> None:
        self.placed.append(obstacle)
        if self.cap is not None:
            self._clusters = window_clusters(self.params, self.placed)
        if self._grid is not None:
            centres, points, clearance = self._grid
            clearance = np.minimum(clearance, shapely.distance(points, obstacle) - self.gap)
            self._grid = (centres, points, clearance)
            if self.cap is not None:
                self._windows.append(window_clearance(self.params, obstacle.bounds, centres))

    def _window_limit(self, each: list[np.ndarray]) -> np.ndarray:
        """Largest radius per point that joins at most one cluster, and only one with room.

        ``each[k]``: :func:`covproof.spacing.window_clearance` of obstacle ``k``.
        """
        assert self.cap is not None
        per = np.array([np.min([each[k] for k in c], axis=0) for c in self._clusters])
        room = np.array([len(c) + 1 <= self.cap for c in self._clusters])
        if len(per) == 1:
            return np.where(room[0], np.inf, per[0])
        order = np.argsort(per, axis=0)
        cols = np.arange(per.shape[1])
        first, second = per[order[0], cols], per[order[1], cols]
        # Joining the nearest cluster (if it has room) lifts its limit: the next one binds.
        return np.where(room[order[0]], second, first)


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
    r_min, r_cap = options.min_radius, max_d / 2.0
    end = params.d + params.robot_diameter if options.end_margin is None else options.end_margin
    region = (x0 + options.min_gap, y0 + end, x1 - options.min_gap, y1 - end)
    if r_cap < r_min or region[2] - region[0] < 2 * r_min or region[3] - region[1] < 2 * r_min:
        return make_layout(field, [], name=name)
    boundaries = x0 + params.width * np.arange(1, int(np.ceil((x1 - x0) / params.width - 1e-9)))
    gap = obstacle_gap(params, options)
    room = _Room(region, gap, options.cell, params, max_cluster(params, options.sparse))
    for spec in specs:
        tx, ty = _target(spec, region, room.placed, boundaries, gap + r_min, params.s_r)
        want = r_min + (r_cap - r_min) * spec.size / _STEPS
        clear = room.clearance(tx, ty)
        if clear < r_min:
            # No room at the target: the nearest cell with room. Otherwise the
            # obstacle stays at its target (cut to the room there), so removing
            # another obstacle never moves it, only lets it grow.
            tx, ty, clear = room.best_cell(tx, ty, r_min)
            if clear < r_min:
                break  # the region is full
        room.add(make_shape(spec.shape, (tx, ty), min(want, clear)))
    return make_layout(field, room.placed, name=name)


def _target(
    spec: ObstacleSpec,
    region: tuple[float, float, float, float],
    placed: list[Polygon],
    boundaries: np.ndarray,
    offset: float,
    s_r: float,
) -> tuple[float, float]:
    """The point ``spec`` aims at, before looking for room."""
    ax0, ay0, ax1, ay1 = region
    # px, py in [-500, 500] shrink to 0: the middle of the region, free for a first obstacle.
    fx, fy = 0.5 + spec.px / _STEPS, 0.5 + spec.py / _STEPS
    x, y = ax0 + fx * (ax1 - ax0), ay0 + fy * (ay1 - ay0)
    if spec.mode == "straddle" and boundaries.size:
        x = float(boundaries[np.argmin(np.abs(boundaries - x))])
    elif spec.mode == "cluster" and placed:
        prev = placed[-1]
        c = prev.centroid
        reach = float(np.max(np.hypot(*(np.asarray(prev.exterior.coords) - (c.x, c.y)).T)))
        angle = 2.0 * np.pi * fx
        dist = reach + offset + fy * s_r
        x, y = c.x + dist * float(np.cos(angle)), c.y + dist * float(np.sin(angle))
    # Keep the target where a smallest obstacle could fit.
    return min(max(x, ax0 + offset), ax1 - offset), min(max(y, ay0 + offset), ay1 - offset)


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
        Upper bound on the number of obstacles (the shrinker removes them one by one).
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
    # One slot per possible obstacle, each with a presence flag that shrinks to
    # False: the shrinker drops an obstacle by changing one choice. (With
    # st.lists it would have to delete a whole element's span of ~10 choices,
    # which hypothesis' shrinker rarely manages.) The flags are drawn first so
    # the shrinker tries dropping obstacles before anything else.
    k = options.max_obstacles
    flags_st = st.tuples(*[st.booleans()] * k)
    specs_st = st.tuples(*[obstacle_specs(options.kinds)] * k)
    return st.tuples(flags_st, field_st, specs_st).map(
        lambda ffs: place_obstacles(
            params, ffs[1], [spec for on, spec in zip(ffs[0], ffs[2], strict=True) if on], options
        )
    )
