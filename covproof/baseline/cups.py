"""What the straight forward passes miss: cups behind boundary obstacles, and vertex feet.

A mixin of :class:`~covproof.baseline.engine.BaselineEngine`. A platoon
takes an obstacle that lies over its strip boundary as that side's bound and
sweeps along its near side. Where the obstacle's *far* side comes back
inside the strip below its top, the space between that side and the
boundary (the *cup*) is bounded below by the obstacle: the pass line never
reaches it from below, and it opens only at the top. In the boustrophedon
decomposition that Rekleitis et al. build on, that space is a cell of its
own; here the boundary leader covers it backwards once the platoon has
passed the obstacle's top: it drives down the boundary into the cup, sweeps
it pass by pass (boundary to obstacle and back, one spacing down each time,
the same spacing as the coverers'), and returns to its place, while its
platoon waits. It sets off only on a pass where its whole way keeps a robot
diameter from every other robot standing (the separation rule), so it
crosses the coverers' row where there is room.

*Vertex feet.* Below the bottom vertex of an obstacle inside the platoon's
interval the pass before the split runs just inside the bottom cap, and the
extra leaders take up the sides only where they are a robot apart; above
the top the merged pass runs just inside the top cap, and the extra leaders
leave the sides where they come within a robot. The outline in between was
followed by nobody, and under a blunt vertex (shallow sides) the straight
pass stayed a few millimetres short of the footprint's reach. The coverer
whose lane holds the vertex now leaves that pass there and drives the
outline round the vertex, from where the sides are a robot apart on one side
to the same on the other, then back onto its pass. docs/baseline.md, "Cups
and vertex feet".
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from covproof.baseline.geometry import EPS, drop_collinear
from covproof.baseline.platoon import Platoon


class Cups:
    """Cup cells behind boundary obstacles; mixed into the baseline engine."""

    def cup_bottom(self, k: int, side: str) -> float | None:
        """Lowest height of obstacle ``k``'s cup on boundary ``side``; ``None`` if it has none.

        The cup is where the obstacle's far side (the one towards the
        boundary) is inside the strip, from the last height below the top
        where it crosses the boundary up to the top. No cup when the top
        vertex itself is on or beyond the boundary.
        """
        ob = self.obs[k]
        chain = ob.right if side == "right" else ob.left
        inside = self.width - chain.xs if side == "right" else chain.xs
        # Less than a footprint radius inside: the boundary leader's own footprint covers it.
        if inside[-1] <= self.r:
            return None
        out = np.nonzero(inside <= 0.0)[0]
        if len(out) == 0:
            return float(chain.ys[0])
        i = int(out[-1])
        f0, f1 = inside[i], inside[i + 1]
        return float(chain.ys[i] + (chain.ys[i + 1] - chain.ys[i]) * (-f0) / (f1 - f0))

    def cup_path(self, k: int, side: str, here: np.ndarray) -> np.ndarray:
        """The sweeper's way from ``here`` through obstacle ``k``'s cup on ``side`` and back.

        Into the cup's mouth just inside the obstacle's top cap (by ``cap``,
        as the merged pass of a split), down the obstacle's side to the
        cup's bottom tip (so the footprint follows the whole face), then up
        in passes from the side to the boundary and back, at most one
        spacing apart, and up the boundary to ``here``.
        """
        ob = self.obs[k]
        chain = ob.right if side == "right" else ob.left
        x_b = self.width if side == "right" else 0.0
        low = self.cup_bottom(k, side)
        high = ob.top - self.cap
        n = max(int(np.ceil((high - low) / self.s - EPS)), 1)
        heights = low + np.arange(n + 1) * (high - low) / n
        pts = [here[None], np.array([[x_b, here[1]]]), chain.path(high, low)]
        on_chain, prev = True, low
        for y in heights[1:]:
            if on_chain:
                pts += [chain.path(prev, y)[1:], np.array([[x_b, y]])]
            else:
                pts += [np.array([[x_b, y]]), np.array([[float(chain.x_at(y)), y]])]
            on_chain, prev = not on_chain, y
        pts += [np.array([[x_b, high]]), np.array([[x_b, here[1]]]), here[None]]
        return drop_collinear(self.clear(np.vstack(pts)))

    def note_cup(self, pl: Platoon, k: int, side: str) -> Platoon:
        """Remember obstacle ``k``'s cup on ``side`` (if any) as still to sweep, once its top is passed."""
        if self.cup_bottom(k, side) is None:
            return pl
        return replace(pl, cups=(*pl.cups, (k, side)))

    def sweep_cups(self, pl: Platoon, force: bool = False) -> Platoon:
        """Sweep every pending cup whose way is clear now (all, if ``force``: the strip ends here).

        The sweeper is the platoon's leader on the cup's side (its outermost
        coverer if it has none). Everyone else waits where they stand until
        it is back.
        """
        left = []
        for k, side in pl.cups:
            slot = pl.right_leader if side == "right" else pl.left_leader
            if slot < 0 and pl.coverers:
                slot = pl.coverers[-1] if side == "right" else pl.coverers[0]
            here = self.position([slot])[0]
            if slot < 0 or (here[1] < self.obs[k].top - EPS and not force):
                left.append((k, side))
                continue
            way = self.cup_path(k, side, here)
            others = [s for s in range(self.p.N) if s != slot]
            if (
                not force
                and self.way_clearance(way, self.position(others)) < self.p.robot_diameter + 1e-6
            ):
                left.append((k, side))
                continue
            members = self.members(pl)
            self.put(pl.t, np.array(members), self.position(members))
            lengths = np.hypot(*np.diff(way, axis=0).T)
            times = pl.t + np.concatenate(([0.0], np.cumsum(lengths))) / self.p.v_max
            self.put_path(times[1:], slot, way[1:])
            t = float(times[-1])
            rest = [s for s in members if s != slot]
            self.put(t, np.array(rest), self.position(rest))
            self.emit(pl.t, "cup_swept", [slot], obstacle=k, side=side, until=round(t, 6))
            pl = replace(pl, t=t)
        return replace(pl, cups=tuple(left))

    def lane_ways(
        self, pl: Platoon, y: float, start: np.ndarray, end: np.ndarray
    ) -> dict[int, np.ndarray]:
        """Ways (polylines ``start[i] .. end[i]``) of the lanes whose pass goes round a vertex's foot, by lane.

        The pass just inside an inner obstacle's bottom cap (before the split)
        or top cap (the merged pass): the lane that holds the vertex follows
        the outline round it between the heights where the sides are a robot
        apart (``split_h`` / ``merge_h``).
        """
        ways: dict[int, np.ndarray] = {}
        lo, hi = np.minimum(start[:, 0], end[:, 0]), np.maximum(start[:, 0], end[:, 0])
        for ob in self.obs:
            if self.entry[ob.index] != "inside":
                continue
            k = ob.index
            if abs(y - (ob.bottom + self.cap)) < 1e-9 and self.split_h[k] > y + EPS:
                reach, vertex, xv = self.split_h[k], ob.bottom, float(ob.left.xs[0])
            elif abs(y - (ob.top - self.cap)) < 1e-9 and self.merge_h[k] < y - EPS:
                reach, vertex, xv = self.merge_h[k], ob.top, float(ob.left.xs[-1])
            else:
                continue
            lane = np.nonzero((lo <= xv) & (xv <= hi))[0]
            if len(lane) == 0:
                continue
            i = int(lane[0])
            x_l, x_r = float(ob.left.x_at(reach)), float(ob.right.x_at(reach))
            rim = np.vstack([ob.left.path(reach, vertex), ob.right.path(vertex, reach)[1:]])
            round_it = np.vstack([[x_l, y], rim, [x_r, y]])
            if start[i, 0] > end[i, 0]:
                round_it = round_it[::-1]
            ways[i] = drop_collinear(np.vstack([start[i], round_it, end[i]]))
        return ways
