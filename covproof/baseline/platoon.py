"""A platoon of the baseline: the value the planner carries from pass to pass."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Platoon:
    """A platoon between two leaders, as the planner carries it from pass to pass.

    Attributes
    ----------
    coverers
        Slots of the coverers, left to right.
    left_leader, right_leader
        Slots of the leaders; -1 for none (a side of one coverer keeps it).
    left, right
        The bound stacks, innermost last: ``(obstacle, split)`` with obstacle
        -1 for the strip boundary; ``split`` marks an obstacle the platoon
        split at (it merges past it) rather than one on its boundary.
    y
        Height of its last pass (local frame), m.
    direction
        +1: the next pass runs towards +x.
    t
        Its clock, s.
    fresh
        Just split (or merged, or joined): its leaders move first, then the
        coverers relocate in waves.
    tracer
        +1 (-1): its right (left) bound is an obstacle it split at with no
        extra leader of its own; its one coverer there is that leader too and
        retraces the obstacle's side after every crossing that ends at it.
    cups
        ``(obstacle, side)`` of the cups behind boundary obstacles it has
        passed and not swept yet (:mod:`covproof.baseline.cups`).
    """

    pid: int
    coverers: tuple[int, ...]
    left_leader: int
    right_leader: int
    left: tuple[tuple[int, bool], ...]
    right: tuple[tuple[int, bool], ...]
    y: float
    direction: int
    t: float
    fresh: bool = False
    tracer: int = 0
    cups: tuple[tuple[int, str], ...] = ()
