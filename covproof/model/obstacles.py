"""The obstacles of one strip as plain arrays, for the compiled kernels.

Pure data (numpy only): counter-clockwise vertex rings without the closing
vertex and without repeated vertices, padded to one length by repeating the
last vertex, with each ring's vertex count and bounding box.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon


@dataclass(frozen=True, slots=True)
class ObstacleTable:
    """Obstacles as arrays.

    Attributes
    ----------
    verts
        ``(n, max_vertices, 2)`` float64: ring ``o`` is ``verts[o, :counts[o]]``,
        counter-clockwise.
    counts
        ``(n,)`` int64 vertex counts.
    boxes
        ``(n, 4)`` float64 bounding boxes ``(minx, miny, maxx, maxy)``.
    rings, ring_counts
        The exteriors as stored (closed, the stored orientation and first
        vertex, repeated vertices removed), padded: GEOS's buffer depends on
        that order, and the jump kernels reproduce it.
    """

    verts: np.ndarray
    counts: np.ndarray
    boxes: np.ndarray
    rings: np.ndarray
    ring_counts: np.ndarray

    @classmethod
    def from_polygons(cls, polygons: list[Polygon]) -> ObstacleTable:
        verts, counts = padded([ccw_ring(poly) for poly in polygons])
        boxes = (
            np.array([poly.bounds for poly in polygons], dtype=float).reshape(-1, 4)
            if polygons
            else np.empty((0, 4))
        )
        rings, ring_counts = padded([stored_ring(poly) for poly in polygons])
        return cls(verts, counts, boxes, rings, ring_counts)

    @property
    def n(self) -> int:
        return len(self.counts)


def padded(rings: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Rings of different lengths as one ``(n, width, 2)`` array, each padded with its last vertex, and their lengths."""
    width = max((len(r) for r in rings), default=1)
    out = np.zeros((len(rings), width, 2))
    for o, ring in enumerate(rings):
        out[o, : len(ring)] = ring
        out[o, len(ring) :] = ring[-1]
    return out, np.array([len(r) for r in rings], dtype=np.int64)


def ccw_ring(poly: Polygon) -> np.ndarray:
    """The exterior of ``poly``, counter-clockwise, open, without repeated vertices."""
    ring = np.asarray(shapely.geometry.polygon.orient(poly, 1.0).exterior.coords, dtype=float)[:-1]
    keep = np.ones(len(ring), dtype=bool)
    keep[1:] = np.any(ring[1:] != ring[:-1], axis=1)
    ring = ring[keep]
    if len(ring) > 1 and np.array_equal(ring[0], ring[-1]):
        ring = ring[:-1]
    return np.ascontiguousarray(ring)


def stored_ring(poly: Polygon) -> np.ndarray:
    """The exterior of ``poly`` as stored, closed, without repeated vertices."""
    ring = np.asarray(poly.exterior.coords, dtype=float)
    keep = np.ones(len(ring), dtype=bool)
    keep[1:] = np.any(ring[1:] != ring[:-1], axis=1)
    return np.ascontiguousarray(ring[keep])
