"""Convex obstacle shapes inside a disc, drawn from small integers.

Every shape is built inside the disc of a given centre and radius, so its
diameter is at most twice the radius and it stays wherever the disc stays.
Shapes are described by a :class:`ShapeSpec` of bounded integers: hypothesis
shrinks integers towards their lower bound, so a shrunk shape has fewer
vertices, no jitter, no rotation and the first (simplest) kind.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from hypothesis import strategies as st
from shapely.geometry import MultiPoint, Polygon

#: Shape kinds in shrink order: the shrinker prefers the first.
KINDS: tuple[str, ...] = ("regular", "rectangle", "wedge", "sliver", "hull")

#: Thinnest sliver or rectangle side, m: thinner shapes are below any sensor's
#: resolution and only test floating point.
MIN_THICKNESS = 0.02


@dataclass(frozen=True, slots=True)
class ShapeSpec:
    """A convex shape, relative to a disc, as bounded integers.

    Every kind reads the same fields, so every kind costs the shrinker the
    same number of choices and the shrink target is simply all-zero: a
    regular triangle with one vertex at angle 0.

    Attributes
    ----------
    kind
        One of :data:`KINDS`.
    sides
        ``regular`` and ``hull``: vertex count (3-10).
    rotation
        Orientation, degrees (0-359).
    jitter
        0: none; else the seed of per-vertex values in 0-40 (``regular``:
        inward pull, percent of the radius; ``hull``: angular gap weights
        less one). One choice instead of one per vertex keeps shapes cheap
        to draw and shrink.
    aspect
        Thinness, 0-100: ``rectangle`` from a square (0) to width/length 0.05
        (100); ``wedge`` apex angle from 30 to 3 degrees; ``sliver`` height
        from 12 to 1 percent of the radius.
    """

    kind: str
    sides: int = 3
    rotation: int = 0
    jitter: int = 0
    aspect: int = 0


def make_shape(spec: ShapeSpec, center: tuple[float, float], radius: float) -> Polygon:
    """The convex polygon of ``spec`` inside the disc (``center``, ``radius``).

    Parameters
    ----------
    spec
        What to draw.
    center, radius
        The disc the shape must fit in; ``radius > 0``.

    Returns
    -------
    Polygon
        Convex, counter-clockwise, every vertex within ``radius`` of ``center``.
    """
    cx, cy = center
    theta0 = math.radians(spec.rotation)
    thin = min(max(spec.aspect, 0), 100) / 100.0
    n = min(max(spec.sides, 3), 10)
    # Per-vertex values in 0-40 from the jitter seed by a multiplicative hash:
    # deterministic, and no random module inside a strategy.
    k = np.arange(1, n + 1, dtype=np.uint64)
    mixed = (np.uint64(spec.jitter) * np.uint64(2654435761) + k * np.uint64(40503)) % np.uint64(
        65521
    )
    jitter = (mixed % np.uint64(41)).astype(float) if spec.jitter else np.zeros(n)
    if spec.kind == "regular":
        radii = radius * (1.0 - jitter / 100.0)
        angles = theta0 + 2.0 * math.pi * np.arange(n) / n
    elif spec.kind == "rectangle":
        # Corners of a rectangle inscribed in the circle, half-diagonal = radius.
        ratio = max(1.0 - 0.95 * thin, MIN_THICKNESS / radius)
        phi = math.atan(ratio)
        angles = theta0 + np.array([phi, math.pi - phi, math.pi + phi, 2.0 * math.pi - phi])
        radii = np.full(4, radius)
    elif spec.kind == "wedge":
        # Apex on the circle; the base's ends sit symmetric about the opposite
        # point, so the apex angle is half the arc between them (inscribed angle).
        delta = math.radians(30.0 - 27.0 * thin)
        angles = theta0 + np.array([0.0, math.pi - delta, math.pi + delta])
        radii = np.full(3, radius)
    elif spec.kind == "sliver":
        # A near-degenerate triangle: a diameter and a point just off it.
        h = min(max(radius * (0.12 - 0.11 * thin), MIN_THICKNESS), radius)
        angles = theta0 + np.array([0.0, math.pi / 2.0, math.pi])
        radii = np.array([radius, h, radius])
    elif spec.kind == "hull":
        gaps = 2.0 * math.pi * (1.0 + jitter) / (1.0 + jitter).sum()
        angles = theta0 + np.concatenate([[0.0], np.cumsum(gaps[:-1])])
        radii = np.full(n, radius)
    else:
        raise ValueError(f"unknown shape kind {spec.kind!r}; use one of {KINDS}")
    xs = cx + radii * np.cos(angles)
    ys = cy + radii * np.sin(angles)
    hull = MultiPoint(np.column_stack([xs, ys])).convex_hull
    if not isinstance(hull, Polygon) or hull.area <= 0.0:
        # Cannot happen for the bounded integers above; fall back to a triangle.
        return make_shape(ShapeSpec("regular"), center, radius)
    return hull


def bounded_integers(lo: int, hi: int) -> st.SearchStrategy[int]:
    """Integers in ``[lo, hi]`` drawn from ``[0, hi - lo]``; shrink towards ``lo``.

    Why not ``st.integers(lo, hi)``: the campaign feeds bytes through
    ``fuzz_one_input``, and hypothesis' byte-string provider (6.155) draws
    ``bits(hi - lo)`` without adding ``lo`` and rejects what falls outside, so
    ``st.integers(3, 10)`` never yields 8, 9 or 10 there. From 0 it is uniform.
    """
    return st.integers(0, hi - lo).map(lambda k: lo + k)


def centred_integers(half: int) -> st.SearchStrategy[int]:
    """Integers in ``[-half, half]`` that shrink towards 0 (0, 1, -1, 2, -2, ...).

    Drawn from ``[0, 2 half]`` for the reason given in :func:`bounded_integers`.
    """
    return st.integers(0, 2 * half).map(lambda k: (k + 1) // 2 if k % 2 else -(k // 2))


def shape_specs(kinds: tuple[str, ...] = KINDS) -> st.SearchStrategy[ShapeSpec]:
    """Strategy for :class:`ShapeSpec`; shrinks to a regular triangle, unrotated.

    Parameters
    ----------
    kinds
        The kinds to draw, in shrink order (the first is the simplest).
    """
    unknown = set(kinds) - set(KINDS)
    if unknown or not kinds:
        raise ValueError(f"kinds must be a non-empty subset of {KINDS}, got {kinds}")
    return st.builds(
        ShapeSpec,
        kind=st.sampled_from(kinds),
        sides=bounded_integers(3, 10),
        rotation=st.integers(0, 359),
        jitter=st.integers(0, 1000),
        aspect=st.integers(0, 100),
    )


def convex_obstacles(
    center: tuple[float, float] = (0.0, 0.0),
    max_radius: float = 1.0,
    min_radius: float = 0.25,
    kinds: tuple[str, ...] = KINDS,
) -> st.SearchStrategy[Polygon]:
    """Strategy for convex polygons inside the disc (``center``, ``max_radius``).

    Sizes shrink towards ``min_radius``; shapes towards a triangle with no
    rotation (see :func:`shape_specs`).

    Parameters
    ----------
    center
        Centre of the disc.
    max_radius, min_radius
        The circumradius is drawn in ``[min_radius, max_radius]``.
    kinds
        Shape kinds to draw, simplest first.
    """
    if not 0.0 < min_radius <= max_radius:
        raise ValueError(f"need 0 < min_radius <= max_radius, got {min_radius}, {max_radius}")
    sizes = st.integers(0, 1000).map(lambda k: min_radius + (max_radius - min_radius) * k / 1000.0)
    return st.tuples(shape_specs(kinds), sizes).map(lambda sr: make_shape(sr[0], center, sr[1]))
