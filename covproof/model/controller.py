"""The per-robot control laws of §2, in a strip's local frame.

Each function decides for robots from what they sense and know: their own
position, the neighbour they sense, the obstacles within s_r, and their
:class:`~covproof.model.groups.Knowledge`. The engine owns the state; these
functions only compute displacements for one control period.

Frame: x across the strip from its local-left edge, y forward (the paper's
frame of equation (3)). Travel direction on an obstacle contour: +1 is
counter-clockwise (obstacle on the robot's left), -1 clockwise (on its right).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from covproof.model.formation import Formation, stretched_link
from covproof.model.groups import BOTH, LEFT, RIGHT, Structure
from covproof.model.world import World
from covproof.params import Params

CW, CCW = -1, 1
#: Contour slopes below this (y-component of the unit tangent) count as
#: "the y-coordinate decreases" for dead-end detection (§2.5).
BACKWARD_SLOPE = -0.05
#: How far (m) along its contour a wall-follower looks to tell the arc round a
#: vertex, which dips back by centimetres, from an edge that leads backwards.
CORNER_LOOK = 1.0


@dataclass(frozen=True, slots=True)
class Targets:
    """Desired positions of the followers of one knowledge view.

    ``desired[s]`` is slot s's position by (3) (or the average of both
    neighbours' targets in formation mode); ``followed[s]`` is the neighbour
    slot it must sense (-1 for none: leaders); ``side[s]`` the wall-following
    direction the paper gives it.
    """

    desired: np.ndarray
    followed: np.ndarray
    other: np.ndarray  # the second neighbour in formation mode, else -1
    side: np.ndarray


def sign_of_slot(slots: np.ndarray) -> np.ndarray:
    """+1 for slots ahead of their neighbours in the zigzag (odd slots), else -1."""
    return np.where(np.asarray(slots) % 2 == 1, 1.0, -1.0)


def follower_targets(
    params: Params,
    form: Formation,
    structure: Structure,
    pos: np.ndarray,
    predicted: np.ndarray,
    group_vel: np.ndarray,
    angles: np.ndarray,
    slots: np.ndarray,
) -> Targets:
    """Desired positions by equation (3) for ``slots`` under ``structure``.

    ``predicted`` is each neighbour's position one control period ahead (its
    sensed position plus its sensed velocity times dt), so a chain of
    followers does not lag a step per link. ``angles[k]`` is the link angle
    slot ``slots[k]`` knows for its subgroup (stretched by §2.4); in formation
    mode, the angle its links still have after a rejoin.
    """
    slots = np.asarray(slots, dtype=np.int64)
    m = len(slots)
    desired = np.array(pos[slots], dtype=float)
    followed = np.full(m, -1, dtype=np.int64)
    other = np.full(m, -1, dtype=np.int64)
    side = np.zeros(m, dtype=np.int64)
    signs = sign_of_slot(slots)
    roles = structure.roles
    kind = roles.code[slots]
    k = np.nonzero(kind == BOTH)[0]
    if len(k):
        s = slots[k]
        ends_a, ends_b = roles.a[s], roles.b[s]
        # Both neighbours' current positions, carried forward with the
        # leaders' velocity: feeding forward the neighbours' own velocities
        # would make the two-sided averaging oscillate.
        drift = 0.5 * (group_vel[ends_a] + group_vel[ends_b]) * params.dt
        lateral = np.full(len(k), form.lateral)
        forward = np.full(len(k), form.forward)
        if np.any(angles[k] != form.angle):
            # Just after a rejoin: a half's stretched links relax to the
            # preferred ones (docs/interpretation.md §23).
            links = np.array([stretched_link(params, form, a) for a in angles[k].tolist()])
            lateral, forward = links[:, 0], links[:, 1]
        rise = signs[k] * forward
        from_left = pos[s - 1] + drift + np.column_stack([lateral, rise])
        from_right = pos[s + 1] + drift + np.column_stack([-lateral, rise])
        desired[k] = 0.5 * (from_left + from_right)
        followed[k], other[k] = s - 1, s + 1
        side[k] = np.where(s - ends_a < roles.half[s], CW, CCW)
    for anchor, step, turn in ((LEFT, -1, CW), (RIGHT, 1, CCW)):
        k = np.nonzero(kind == anchor)[0]
        if not len(k):
            continue
        # Stretched links (section 2.4): one (lateral, forward) per distinct angle.
        links = {a: stretched_link(params, form, a) for a in set(angles[k].tolist())}
        ch = np.array([links[a] for a in angles[k].tolist()])
        s = slots[k]
        desired[k] = predicted[s + step] + np.column_stack([-step * ch[:, 0], signs[k] * ch[:, 1]])
        followed[k], side[k] = s + step, turn
    return Targets(desired, followed, other, side)


def needed_angle(params: Params, form: Formation, extent: float, links: int) -> float:
    """The link angle at which ``links`` links span ``extent`` laterally (§2.4)."""
    if links <= 0:
        return form.angle
    lo, hi = form.angle, math.pi / 2
    if links * stretched_link(params, form, lo)[0] >= extent:
        return lo
    if links * stretched_link(params, form, hi)[0] <= extent:
        return hi
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        if links * stretched_link(params, form, mid)[0] < extent:
            lo = mid
        else:
            hi = mid
    return hi


def step_towards(pos: np.ndarray, target: np.ndarray, max_step: float) -> np.ndarray:
    """Displacements that reach ``target`` or move ``max_step`` straight at it."""
    delta = np.asarray(target, dtype=float) - pos
    dist = np.hypot(delta[..., 0], delta[..., 1])
    scale = np.where(dist > max_step, max_step / np.maximum(dist, 1e-300), 1.0)
    return delta * scale[..., None]


def contour_step(
    world: World, obstacle: int, p: np.ndarray, direction: int, length: float
) -> np.ndarray:
    """Displacement of a wall-follower: towards the contour point ``length`` ahead.

    A robot on the contour slides along it; one off it closes in diagonally.
    The move is a chord of a convex contour, so it never cuts the obstacle.
    """
    contour = world.contour(obstacle)
    s = contour.locate(p)
    target = contour.point_at(s + direction * length)
    return step_towards(p, target, length)


def is_carried_back(
    world: World, obstacle: int, p: np.ndarray, direction: int, move: np.ndarray
) -> bool:
    """Does the contour step ``move`` carry a wall-follower backwards along the strip?

    Not merely round the arc of a vertex, which dips back by centimetres
    before the next edge leads on: where the contour is ``CORNER_LOOK`` ahead
    decides. Else a follower turning the front corner of an obstacle (its
    place by (3) lies behind the obstacle) heads for that unreachable place
    and back every period, and the chain it follows leaves it behind
    (Figure 6 dead end, docs/findings.md F1).
    """
    if move[1] >= 0.0:
        return False
    return bool(point_ahead(world, obstacle, p, direction)[1] < p[1])


def round_the_corner(
    world: World,
    obstacle: int,
    p: np.ndarray,
    direction: int,
    move: np.ndarray,
    anchor: np.ndarray,
) -> np.ndarray:
    """The contour step ``move`` that the range limit refused, if going round brings it nearer.

    Turning a vertex, a wall-follower's distance to the neighbour it follows
    (at ``anchor``) grows for a step or two and then falls: waiting there
    keeps it no nearer (the neighbour moves on), so the step is taken when
    the contour ``CORNER_LOOK`` ahead is nearer that neighbour than it is now.
    """
    if math.dist(point_ahead(world, obstacle, p, direction), anchor) < math.dist(p, anchor):
        return move
    return np.zeros(2)


def point_ahead(world: World, obstacle: int, p: np.ndarray, direction: int) -> np.ndarray:
    """The point ``CORNER_LOOK`` ahead of ``p`` along the obstacle's contour, travelling ``direction``."""
    contour = world.contour(obstacle)
    return contour.point_at(contour.locate(p) + direction * CORNER_LOOK)


def limit_step(
    p: np.ndarray,
    move: np.ndarray,
    y_cap: float,
    anchor: np.ndarray | None,
    reach: float,
    rear: tuple[float, float, int] | None = None,
) -> np.ndarray:
    """Shorten a wall-follower's move so it stays behind ``y_cap`` and within ``reach``.

    A wall-following robot must not run ahead of its desired position nor
    lose the neighbour it follows (§2.4: it keeps that neighbour in range).
    Moves that already start outside a limit may not make it worse.

    ``rear = (cx, cy, direction)`` is for a middle robot following the edge
    until it meets its partner (§2.4): behind the obstacle's centre (y > cy)
    it waits rather than move backwards or past the centre line x = cx onto
    the partner's side, where it would meet the partner head-on.
    """
    for frac in (1.0, 0.5, 0.25, 0.1):
        q = p + frac * move
        ahead_ok = q[1] <= max(p[1], y_cap)
        if rear is not None and p[1] > rear[1]:
            cx, _, direction = rear
            back = q[1] < p[1] - 1e-9
            past = (q[0] > max(p[0], cx)) if direction == CW else (q[0] < min(p[0], cx))
            ahead_ok = ahead_ok and not back and not past
        if anchor is None:
            near_ok = True
        else:
            now = math.dist(p, anchor)
            near_ok = math.dist(q, anchor) <= max(now, reach)
        if ahead_ok and near_ok:
            return frac * move
    return np.zeros(2)


def clamp(x: float, lo: float, hi: float) -> float:
    """``x`` limited to [lo, hi] (a scalar np.clip, without numpy's call overhead)."""
    return min(max(x, lo), hi)


def leader_speed(params: Params, split: bool, lead: float, current: bool) -> float:
    """Leader speed along its boundary (§2.2, §3).

    Joined groups drive at v. Split: ``preset`` drives at v0; ``regulated``
    slows down linearly from v once the leader is more than half of
    ``lag_bound`` ahead (in y) of its subgroup's middle robot, down to v0 at
    ``lag_bound``. With ``leader_wait = "middle"`` it goes on slowing, to a
    stop at 1.5 ``lag_bound``, so the lead stays within a bound at all time
    (§3), but only on ``current`` news of its middle robot (relayed this
    period): stale news is ignored, or a leader cut off from its subgroup
    would wait for a position it can no longer hear of. With ``"never"`` it
    keeps v0.
    """
    slow = min(params.v0, params.v)
    if not split:
        return params.v
    if params.v0_mode == "preset":
        return slow
    bound = params.lag_bound
    frac = clamp((bound - lead) / (0.5 * bound), 0.0, 1.0)
    if params.leader_wait == "middle" and current and lead > bound:
        return slow * clamp((1.5 * bound - lead) / (0.5 * bound), 0.0, 1.0)
    return slow + (params.v - slow) * frac
