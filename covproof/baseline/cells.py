"""How the baseline's platoons split, merge and leave closed cells.

A mixin of :class:`~covproof.baseline.engine.BaselineEngine` (which holds
the state and calls these from ``advance``): the split at an obstacle
between the leaders (two extra leaders, or a lone coverer that is its side's
leader too), the joint relocation of both halves, the merge past the
obstacle, a cell that closes against a boundary and joins its sibling, and
the separation rule for passes next to a held-up extra leader.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import shapely

from covproof.baseline.geometry import EPS
from covproof.baseline.platoon import Platoon


class Cells:
    """Splits, merges and closed cells; mixed into the baseline engine."""

    def relocate_split(self, first: Platoon, second: Platoon, k: int, y: float) -> float:
        """Both halves of a split move to their places at once, in waves: return when all are there.

        The two extra leaders up their sides of obstacle ``k`` to a look-ahead
        above ``y``, every coverer to the start of its first lane at ``y``;
        planned together (the separation rule of :meth:`move_in_turn`, the
        boundary leaders standing), since the ways of the two halves cross
        under the obstacle.
        """
        slots: list[int] = []
        targets: list[np.ndarray] = []
        given: dict[int, np.ndarray] = {}
        for q in (first, second):
            slots += list(q.coverers)
            targets += list(self.lane_ends(q, y)[0])
            side = "right" if q.right[-1] == (k, True) else "left"
            made = q.right_leader if side == "right" else q.left_leader
            if made >= 0:  # up its side to where it leads the first pass, a look-ahead on
                way = self.clear(self.side_path(k, side, self.position([made])[0], y + self.lead))
                given[len(slots)] = way
                slots.append(made)
                targets.append(way[-1])
        standing = [
            s
            for q in (first, second)
            for s in (q.left_leader, q.right_leader)
            if s >= 0 and s not in slots
        ]
        here = self.position(slots)
        fixed = self.position(standing) if standing else None
        return self.move_in_turn(first.t, np.array(slots), here, np.array(targets), fixed, given)

    def leader_in_the_way(
        self, pl: Platoon, y: float, a: float, b: float
    ) -> tuple[str, int] | None:
        """``(side, obstacle)`` of an extra leader that cannot get a robot ahead of the pass at ``y``.

        Past its obstacle's top an extra leader waits beside it; where
        another obstacle close above holds it there, a pass at ``y`` would
        run within a robot of it: the platoon then ends its cell and waits
        for the merge instead (the separation rule for passes).
        """
        for side, slot in (("left", pl.left_leader), ("right", pl.right_leader)):
            k, split = getattr(pl, side)[-1]
            if slot < 0 or k < 0 or not split or pl.fresh:
                continue
            here = self.position([slot])[0]
            end = self.clear(self.side_path(k, side, here, y + self.lead))[-1]
            seg = shapely.LineString([(a, y), (b, y)])
            if shapely.distance(seg, shapely.Point(end)) < self.p.robot_diameter + 1e-6:
                return side, k
        return None

    def leave_cell(self, pl: Platoon, y: float, waiting: list[Platoon]) -> list[Platoon]:
        """A split platoon's cell closes (its obstacle reaches the far bound): it joins its sibling.

        Its robots drive round the obstacle's bottom to a row below it and
        become coverers of the platoon on the obstacle's other side, which
        takes over this platoon's outer bound (the obstacle is then on its
        boundary rather than a split).
        """
        side = next((sd for sd in ("left", "right") if getattr(pl, sd)[-1][1]), None)
        if side is None:
            self.close_cell(pl, f"its cell closes at height {y:.3f} m (obstacles meet across it)")
            return []
        k = getattr(pl, side)[-1][0]
        outer = pl.right if side == "left" else pl.left
        ob = self.obs[k]
        members = self.members(pl)
        x0 = float(ob.left.xs[0])
        gap = self.p.robot_diameter * 1.1
        row = np.column_stack(
            [
                x0 + (np.arange(len(members)) - (len(members) - 1) / 2) * gap,
                np.full(len(members), ob.bottom - self.lead),
            ]
        )
        here = self.position(members)
        order = np.argsort(here[:, 0], kind="stable")
        slots = np.array(members)[order]
        t1 = self.move_in_turn(pl.t, slots, here[order], row)
        self.emit(pl.t, "cell_closed", members, obstacle=k, height=float(y))
        self.joins[k] = (tuple(int(s) for s in slots), t1, side, outer)
        for w in list(waiting):
            if w is not pl and getattr(w, "right" if side == "left" else "left")[-1] == (k, True):
                waiting.remove(w)
                return [self.take_joiners(w)]
        return []

    def take_joiners(self, pl: Platoon) -> Platoon:
        """Add the robots of a closed sibling cell waiting to join this platoon."""
        for side in ("left", "right"):
            k, split = getattr(pl, side)[-1]
            if not split or k not in self.joins:
                continue
            slots, t1, their_side, outer = self.joins[k]
            if their_side == side:
                continue
            del self.joins[k]
            coverers = (*pl.coverers, *slots)
            x = self.position(coverers)[:, 0]
            coverers = tuple(coverers[i] for i in np.argsort(x, kind="stable"))
            self.put(max(pl.t, t1), np.array(self.members(pl)), self.position(self.members(pl)))
            # fresh: the joiners come up from below the obstacle through the
            # platoon's row, so they relocate to their lanes one at a time.
            pl = replace(
                pl,
                coverers=coverers,
                t=max(pl.t, t1),
                fresh=True,
                **{side: (*outer, (k, False))},
            )
        return pl

    def close_cell(self, pl: Platoon, why: str) -> None:
        """End the run: a platoon's cell closed, and the model has no retreat from a pocket.

        Rekleitis et al. would back out and cover the rest from another cell;
        this model does not (docs/baseline.md, "Limits"), so the ``stuck``
        event says ``model_limit`` and STK and SPD read it as undecided.
        """
        self.emit(pl.t, "stuck", self.members(pl), reason=why, model_limit=True)
        self.stuck = True

    def split(
        self, pl: Platoon, k: int, y: float, cut: tuple[float, float, float, float]
    ) -> tuple[Platoon, Platoon | None]:
        a, lo, hi, b = cut
        m = len(pl.coverers)
        if m < 2:
            # Not a failure of Rekleitis et al.: this model cannot split one coverer.
            self.close_cell(pl, f"one coverer cannot split at obstacle {k}")
            return pl, None
        x = self.position(pl.coverers)[:, 0]
        order = [pl.coverers[i] for i in np.argsort(x, kind="stable")]
        # The coverers are shared as the free widths on the two sides (at least one
        # each), the leftmost going left: lanes stay about equal on both sides.
        wl, wr = max(lo - a, 0.0), max(b - hi, 0.0)
        share = 0.5 if wl + wr <= EPS else wl / (wl + wr)
        m_left = int(np.clip(np.floor(m * share + 0.5), 1, m - 1))
        left, right = order[:m_left], order[m_left:]
        # The new leaders: on each side the coverer nearest where it joins the side
        # (where the sides are a robot apart); the moves there are planned together.
        ob, low = self.obs[k], self.split_h[k]
        new_l = self.nearest(left, float(ob.left.x_at(low))) if len(left) >= 2 else -1
        new_r = self.nearest(right, float(ob.right.x_at(low))) if len(right) >= 2 else -1
        left = [s for s in left if s != new_l]
        right = [s for s in right if s != new_r]
        # A side of one coverer: that coverer is its extra leader too (§3: "the
        # creation of two extra leader robots"), tracing the obstacle's side
        # between its crossings (Platoon.tracer) instead of leaving its foot bare.
        lone_l, lone_r = (left[0] if new_l < 0 else -1), (right[0] if new_r < 0 else -1)
        self.next_pid += 2
        lp = replace(
            pl,
            pid=self.next_pid - 1,
            coverers=tuple(left),
            right_leader=new_l,
            right=((k, True),),
            fresh=True,
            tracer=1 if lone_l >= 0 else min(pl.tracer, 0),
            cups=tuple(c for c in pl.cups if c[1] == "left"),
        )
        rp = replace(
            pl,
            pid=self.next_pid,
            coverers=tuple(right),
            left_leader=new_r,
            left=((k, True),),
            fresh=True,
            tracer=-1 if lone_r >= 0 else max(pl.tracer, 0),
            cups=tuple(c for c in pl.cups if c[1] == "right"),
        )
        made = [max(new_l, lone_l), max(new_r, lone_r)]
        group = sorted(int(self.slot_robot[s]) for s in self.members(pl))
        self.emit(pl.t, "split", made, obstacle=k, group=[group[0], group[-1]])
        for s, lone in ((made[0], lone_l >= 0), (made[1], lone_r >= 0)):
            if lone:
                self.emit(pl.t, "made_leader", [s], obstacle=k, also_coverer=True)
            else:
                self.emit(pl.t, "made_leader", [s], obstacle=k)
        return lp, rp

    def start_distance(self, pl: Platoon, k: int) -> float:
        """How far a just-split platoon's extra leader is from where its side of ``k`` starts."""
        ob = self.obs[k]
        if pl.right[-1] == (k, True) and pl.right_leader >= 0:
            slot, start = pl.right_leader, (ob.left.xs[0], ob.left.ys[0])
        elif pl.left[-1] == (k, True) and pl.left_leader >= 0:
            slot, start = pl.left_leader, (ob.right.xs[0], ob.right.ys[0])
        else:
            return np.inf
        return float(np.hypot(*(self.position([slot])[0] - np.array(start))))

    def nearest(self, slots: list[int], x: float) -> int:
        """The slot among ``slots`` whose robot is nearest to abscissa ``x``."""
        xs = self.position(slots)[:, 0]
        return slots[int(np.argmin(np.abs(xs - x)))]

    def wait_or_merge(
        self, pl: Platoon, side: str, k: int, waiting: list[Platoon]
    ) -> list[Platoon]:
        other_side = "left" if side == "right" else "right"
        pl = self.finish_side(pl, side, k)
        for w in waiting:
            if getattr(w, other_side)[-1] == (k, True):
                waiting.remove(w)
                lp, rp = (pl, w) if side == "right" else (w, pl)
                return [self.merge(lp, rp, k)]
        waiting.append(pl)
        return []

    def finish_side(self, pl: Platoon, side: str, k: int) -> Platoon:
        """A lone coverer-leader drives the rest of obstacle ``k``'s side, as an extra leader does.

        From its last pass up the side to where the sides come within a robot
        of each other, then beside the top vertex (:meth:`side_path`), before
        the platoon waits for the merge.
        """
        if pl.tracer != (1 if side == "right" else -1) or not pl.coverers:
            return pl
        slot = pl.coverers[-1] if pl.tracer > 0 else pl.coverers[0]
        here = self.position([slot])[0]
        ob = self.obs[k]
        chain = ob.left if side == "right" else ob.right
        start = np.array([float(chain.x_at(pl.y)), pl.y])
        up = self.side_path(k, side, start, self.obs[k].top + 2 * self.r)
        pts = self.clear(np.vstack([here, up]))
        # Its boundary leader first keeps its look-ahead over the side's end (in a
        # cell narrower than a robot the two would otherwise meet).
        t0 = self.move_leaders(pl, pl.t, float(pts[:, 1].max()))
        self.put(t0, np.array([slot]), here[None])
        lengths = np.hypot(*np.diff(pts, axis=0).T)
        times = t0 + np.concatenate(([0.0], np.cumsum(lengths))) / self.p.v_max
        self.put_path(times[1:], slot, pts[1:])
        leaders = [s for s in (pl.left_leader, pl.right_leader) if s >= 0]
        if leaders:  # they wait where they are
            self.put(float(times[-1]), np.array(leaders), self.position(leaders))
        return replace(pl, t=float(times[-1]), tracer=0)

    def merge(self, lp: Platoon, rp: Platoon, k: int) -> Platoon:
        """Join two platoons past obstacle ``k``; its two leaders become coverers again."""
        t = max(lp.t, rp.t)
        joined = [*lp.coverers, lp.right_leader, rp.left_leader, *rp.coverers]
        coverers = tuple(s for s in joined if s >= 0)
        everyone = [*self.members(lp), *self.members(rp)]
        self.put(t, np.array(everyone), self.position(everyone))  # the earlier platoon waited
        self.next_pid += 1
        # Lanes in the order the two platoons stand across the strip (the left
        # one's coverers, the two extra leaders, the right one's), not by x:
        # the extra leaders stand above the top, within a robot of the
        # coverers at the lane ends below it, and x alone would swap them.
        merged = Platoon(
            self.next_pid,
            coverers,
            lp.left_leader,
            rp.right_leader,
            lp.left,
            rp.right,
            # The merged platoon's first pass runs along the obstacle's top.
            max(lp.y, rp.y, self.obs[k].top - self.s),
            lp.direction,
            t,
            # The two extra leaders, now coverers, relocate to their lanes in
            # turn (straight together, their ways would cross above the top).
            fresh=True,
            cups=(*lp.cups, *rp.cups),
            # A lone coverer-leader that traced an outer bound goes on tracing it (its
            # coverer is still the outermost): reset, that obstacle's face was followed
            # only by the pass ends (a generated field: 4.9e-3 m² bare).
            tracer=-1 if lp.tracer < 0 else (1 if rp.tracer > 0 else 0),
        )
        self.emit(t, "rejoin", [s for s in (lp.right_leader, rp.left_leader) if s >= 0], obstacle=k)
        return merged

    def trace_side(self, pl: Platoon, y: float, t: float, first: bool = False) -> float:
        """A lone coverer that is also its side's extra leader retraces the obstacle's side; return when done.

        Its crossings end at the obstacle only every other pass, so the side
        between the previous pass height and ``y`` was not followed: after a
        pass that ends there it drives down the side to the previous height
        and back (``Platoon.tracer``). ``first``: before the first pass after
        the split, if that pass starts at the obstacle (the relocation did not
        follow the side either).
        """
        ends_there = pl.tracer == (-pl.direction if first else pl.direction)
        if pl.tracer == 0 or not ends_there or pl.y >= y - EPS:
            return t
        side = "right" if pl.tracer > 0 else "left"
        k, split = getattr(pl, side)[-1]
        if k < 0 or not split:
            return t
        ob = self.obs[k]
        chain = ob.left if side == "right" else ob.right
        lo, hi = max(pl.y, ob.bottom), min(y, ob.top)
        if hi - lo < EPS:
            return t
        slot = pl.coverers[-1] if pl.tracer > 0 else pl.coverers[0]
        here = self.position([slot])[0]
        self.put(t, np.array([slot]), here[None])
        pts = np.vstack([here, chain.path(hi, lo), chain.path(lo, hi)[1:], here])
        lengths = np.hypot(*np.diff(pts, axis=0).T)
        times = t + np.concatenate(([0.0], np.cumsum(lengths))) / self.p.v_max
        self.put_path(times[1:], slot, pts[1:])
        return float(times[-1])
