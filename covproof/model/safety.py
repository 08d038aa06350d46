"""Motion safety: no robot touches an obstacle or another robot (COL by construction)."""

from __future__ import annotations

import numpy as np

from covproof.model.world import World
from covproof.params import Params


def make_safe(pos: np.ndarray, moves: np.ndarray, world: World, p: Params) -> np.ndarray:
    """Bend or cancel moves that would touch an obstacle or another robot.

    COL holds by construction: a robot about to close in on another loses
    the approaching component of its move (it slides past; motion square
    to the line between two robots only increases their distance), and a
    move that would touch an obstacle is cancelled.
    """
    moves = moves.copy()
    lengths = np.hypot(moves[:, 0], moves[:, 1])
    cap = p.v_max * p.dt * (1 - 1e-12)
    over = lengths > cap
    moves[over] *= (cap / lengths[over])[:, None]
    gap = p.robot_diameter * (1 + 1e-6) + 1e-6
    clear = p.robot_radius * (1 + 1e-6) + 1e-6
    wanted = np.hypot(moves[:, 0], moves[:, 1])
    # Only pairs that start closer than the gap plus both robots' longest moves
    # can meet within this period; usually there are none. Moves only shrink
    # below, so these candidate pairs stay the only ones to watch.
    # (A pair exactly at the reach cannot come within the gap: keeping it is harmless.)
    ci, cj = world.pairs_within(pos, gap + 2 * cap)
    if len(ci) == 0:
        hit, _ = world.blocked_segments(pos, pos + moves, buffer=clear)
        moves[hit] = 0.0
        return moves
    # Only moves changed since the last obstacle check need checking again.
    recheck = np.ones(len(pos), dtype=bool)
    aside = Aside(pos, world)
    for _ in range(8):
        stop_at_obstacles(pos, moves, world, clear, recheck)
        bad = closest_approach(pos, moves, ci, cj) < gap
        if not bad.any():
            return moves
        for i, j in zip(ci[bad].tolist(), cj[bad].tolist(), strict=True):
            n = pos[j] - pos[i]
            n /= max(float(np.hypot(*n)), 1e-12)
            moves[i] -= max(0.0, float(moves[i] @ n)) * n
            moves[j] += max(0.0, float(-(moves[j] @ n))) * n
            for r, sign in ((i, 1.0), (j, -1.0)):
                give_way(moves, aside, r, sign * n, wanted[r])
            recheck[[i, j]] = True
    # Still in conflict after bending: the robots involved wait a period.
    stop_at_obstacles(pos, moves, world, clear, recheck)
    for _ in range(p.N):
        bad = closest_approach(pos, moves, ci, cj) < gap
        if not bad.any():
            break
        moves[np.concatenate([ci[bad], cj[bad]])] = 0.0
    return moves


def closest_approach(
    pos: np.ndarray, moves: np.ndarray, i: np.ndarray, j: np.ndarray
) -> np.ndarray:
    """Smallest distance of each pair (i[k], j[k]) of robots during one linear step."""
    rel0 = pos[i] - pos[j]
    drel = moves[i] - moves[j]
    denom = (drel**2).sum(-1)
    tau = np.clip(-(rel0 * drel).sum(-1) / np.where(denom > 0, denom, 1.0), 0.0, 1.0)
    closest = rel0 + tau[:, None] * drel
    return np.hypot(closest[:, 0], closest[:, 1])


def stop_at_obstacles(
    pos: np.ndarray, moves: np.ndarray, world: World, clear: float, recheck: np.ndarray
) -> None:
    """Cancel the moves (of robots flagged in ``recheck``) that would touch an obstacle.

    Clears ``recheck``: the caller flags the robots whose moves it changes next.
    """
    idx = np.nonzero(recheck)[0]
    hit, _ = world.blocked_segments(pos[idx], pos[idx] + moves[idx], buffer=clear)
    moves[idx[hit]] = 0.0
    recheck[:] = False


class Aside:
    """Which way each robot steps aside: away from its nearest obstacle (found once)."""

    def __init__(self, pos: np.ndarray, world: World):
        self.pos = pos
        self.world = world
        self.near: dict[int, np.ndarray | None] = {}

    def away(self, r: int, side: np.ndarray) -> np.ndarray:
        """``side`` or its opposite, whichever does not face r's nearest obstacle."""
        if r not in self.near:
            _, idx = self.world.nearest(self.pos[[r]])
            found = self.world.nearest_points(self.pos[[r]], idx)[0] if idx[0] >= 0 else None
            self.near[r] = found
        near = self.near[r]
        if near is not None and float((self.pos[r] - near) @ side) < 0.0:
            return -side
        return side


def give_way(moves: np.ndarray, aside: Aside, r: int, towards: np.ndarray, wanted: float) -> None:
    """A robot stopped head-on by another steps aside, away from the nearest obstacle.

    Robots meeting on an obstacle's edge from opposite sides would otherwise
    block each other for ever. The step is square to the line between them,
    so it never brings them closer.
    """
    if wanted <= 0.0 or float(np.hypot(*moves[r])) > 0.2 * wanted:
        return
    moves[r] = aside.away(r, np.array([-towards[1], towards[0]])) * 0.5 * wanted
