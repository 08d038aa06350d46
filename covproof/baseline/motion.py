"""How the baseline's robots move: timed waypoints, straight steps, detours, leaders on their bounds.

A mixin of :class:`~covproof.baseline.engine.BaselineEngine` (which holds
the state: ``paths``, ``strip``, ``obs``, ``slot_robot``). Every robot's path
is a list of ``(t, x, y)`` waypoints in world coordinates; the trace samples
are the union of all waypoint times, so the record is exact.
"""

from __future__ import annotations

import numpy as np
import shapely

from covproof.baseline.geometry import detour, drop_collinear, is_blocked
from covproof.baseline.platoon import Platoon
from covproof.model import to_local, to_world
from covproof.trace import Strip

#: Times closer than this count as equal (s).
EPS = 1e-9
#: Decimals (s) of the trace's sample times.
TIME_DECIMALS = 6
#: Height over which a boundary leader turns out onto an obstacle over its boundary (m).
RAMP = 0.05


class Motion:
    """Waypoints and moves; mixed into the baseline engine."""

    def put(self, t: float, slots: np.ndarray, local: np.ndarray) -> None:
        """Record that the robots in ``slots`` are at ``local`` (strip frame) at time ``t``."""
        world = to_world(
            np.asarray(local, float).reshape(-1, 2), self.strip, self.y_min, self.y_max
        )
        self.log.add(t, self.slot_robot[np.atleast_1d(slots)], world)

    def put_path(self, times: np.ndarray, slot: int, local: np.ndarray) -> None:
        """Record that the robot in ``slot`` passes the points ``local`` at ``times`` (one array call)."""
        world = to_world(
            np.asarray(local, float).reshape(-1, 2), self.strip, self.y_min, self.y_max
        )
        self.log.add_path(times, int(self.slot_robot[slot]), world)

    def position(self, slots) -> np.ndarray:
        """Current local positions of ``slots`` (their last waypoints)."""
        world = self.log.last_xy[self.slot_robot[np.asarray(slots, dtype=np.int64)]]
        return to_local(world, self.strip, self.y_min, self.y_max)

    def samples(self) -> tuple[np.ndarray, np.ndarray]:
        """Every robot at the union of all waypoint times (exact: each robot is linear between its own).

        Waypoint times are put on a microsecond grid first: two planners'
        clocks that differ by rounding alone would otherwise make samples a
        few nanoseconds apart, whose tiny moves read as bogus speeds.
        """
        paths = self.log.paths()
        grid = [np.round(t, TIME_DECIMALS) for t, _ in paths]
        times = np.unique(np.concatenate(grid))
        end = times[-1]
        out = np.empty((len(times), self.p.N, 2))
        for i, (_, xy) in enumerate(paths):  # one interpolation per robot, over all times
            t_i = np.concatenate([grid[i], [end + 1.0]])
            xy = np.vstack([xy, xy[-1:]])
            # a waypoint that shares its grid time with the one before replaces it
            last = np.concatenate([np.diff(t_i) > 0, [True]])
            t_i, xy = t_i[last], xy[last]
            out[:, i, 0] = np.interp(times, t_i, xy[:, 0])
            out[:, i, 1] = np.interp(times, t_i, xy[:, 1])
        return times, out

    # ---------------------------------------------------------- the sweep
    def move(
        self,
        t: float,
        slots: np.ndarray,
        here: np.ndarray,
        there: np.ndarray,
        given: dict[int, np.ndarray] | None = None,
    ) -> float:
        """Move robots straight, or round an obstacle outline where that is blocked; return the arrival time.

        ``given``: ways (polylines ``here[i] .. there[i]``) to drive instead, by index.
        All arrive together, each at constant speed along its way.
        """
        if len(slots) == 0:
            return t
        given = given or {}
        blocked = is_blocked(self.inner, here, there)
        lengths = np.hypot(*(there - here).T)
        detours = {int(i): detour(self.obs, here[i], there[i]) for i in np.nonzero(blocked)[0]}
        detours.update(given)
        for i, pts in detours.items():  # only the few robots whose straight step is blocked
            lengths[i] = float(np.hypot(*np.diff(pts, axis=0).T).sum())
        dur = float(lengths.max()) / self.p.v_max
        for i, pts in detours.items():
            run = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))))
            self.put_path(t + dur * run[1:-1] / max(run[-1], EPS), slots[i], pts[1:-1])
        return t + dur

    def move_in_turn(
        self,
        t: float,
        slots: np.ndarray,
        here: np.ndarray,
        there: np.ndarray,
        standing: np.ndarray | None = None,
        given: dict[int, np.ndarray] | None = None,
    ) -> float:
        """Move robots in waves, none on a way that comes within a robot of another; return the last arrival.

        After a split, a merge or a closed cell several robots relocate into
        new lanes along similar ways. The separation rule: a robot sets off
        only on a way that keeps a robot diameter from every robot standing
        still (those not yet moved at their start, those moved at their
        target, and ``standing``, the platoon's leaders), and from every
        robot moving at the same time (closest approach of the two timed
        motions when both are straight, the distance between the two ways
        otherwise). Each wave takes, in the preferred order, every robot
        that may set off; the next starts when it has arrived. The preferred
        order cannot cross: lanes are assigned in the order of the robots'
        x, so those bound deepest go first (leftmost target first among the
        left movers, rightmost among the right movers). When nobody may set
        off (lanes narrower than a robot) the first in that order goes alone.
        """
        leftward = there[:, 0] < here[:, 0]
        pending = list(np.lexsort((np.where(leftward, there[:, 0], -there[:, 0]), ~leftward)))
        at = here.copy()
        fixed = np.empty((0, 2)) if standing is None else np.asarray(standing, float).reshape(-1, 2)
        given = given or {}
        ways = [given[i] if i in given else self.way(here[i], there[i]) for i in range(len(slots))]
        # Robots with a given way (extra leaders up their sides) go first where they can.
        pending.sort(key=lambda i: i not in given)
        reach = self.p.robot_diameter + 1e-6
        while pending:
            wave: list[int] = []
            for i in pending:
                still = [j for j in pending if j != i and j not in wave]
                moved = [j for j in range(len(slots)) if j not in pending]
                others = np.vstack([at[still + moved].reshape(-1, 2), fixed])
                if len(others) and self.way_clearance(ways[i], others) < reach:
                    continue
                # Nobody takes a place on the way of an extra leader still to pass.
                ahead = [g for g in pending if g in given and g != i and g not in wave]
                if any(self.way_clearance(ways[g], there[i][None]) < reach for g in ahead):
                    continue
                if all(self.pair_clearance(ways[i], ways[j]) >= reach for j in wave):
                    wave.append(i)
            if not wave:
                wave = [pending[0]]
            idx = np.array(wave)
            self.put(t, slots[idx], here[idx])
            sub = {j: given[i] for j, i in enumerate(wave) if i in given}
            t = self.move(t, slots[idx], here[idx], there[idx], sub)
            self.put(t, slots[idx], there[idx])
            at[idx] = there[idx]
            pending = [i for i in pending if i not in wave]
        return t

    @staticmethod
    def pair_clearance(a: np.ndarray, b: np.ndarray) -> float:
        """Closest approach of two robots moving together along ways ``a`` and ``b`` (:meth:`move`'s timing).

        Both straight: their relative motion is linear in the common
        progress, so the closest approach is exact. Otherwise the distance
        between the two ways, which bounds it from below.
        """
        if len(a) == 2 and len(b) == 2:
            r0 = a[0] - b[0]
            dr = (a[1] - a[0]) - (b[1] - b[0])
            dd = float(dr @ dr)
            u = 0.0 if dd == 0.0 else float(np.clip(-(r0 @ dr) / dd, 0.0, 1.0))
            return float(np.hypot(*(r0 + u * dr)))
        la, lb = shapely.linestrings(a), shapely.linestrings(b)
        return float(shapely.distance(la, lb))

    def way(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """The points :meth:`move` drives through from ``a`` to ``b`` (straight, or round obstacles)."""
        if is_blocked(self.inner, a[None], b[None])[0]:
            return detour(self.obs, a, b)
        return np.vstack([a, b])

    @staticmethod
    def way_clearance(way: np.ndarray, points: np.ndarray) -> float:
        """Smallest distance from the polyline ``way`` to any of ``points`` (one shapely call)."""
        line = shapely.linestrings(way) if len(way) > 1 and np.ptp(way, axis=0).any() else None
        if line is None:
            return float(np.hypot(*(points - way[0]).T).min())
        return float(shapely.distance(line, shapely.points(points)).min())

    def move_leaders(self, pl: Platoon, t: float, y: float) -> float:
        """Leaders to their new height ``y + lead`` along their bound; return the arrival time."""
        slots, raw = [], []
        for slot, side in ((pl.left_leader, "left"), (pl.right_leader, "right")):
            if slot < 0:
                continue
            k, split = getattr(pl, side)[-1]
            here = self.position([slot])[0]
            if k >= 0 and split:
                raw.append(self.side_path(k, side, here, y + self.lead))
            else:
                raw.append(self.leader_path(pl, side, here, y + self.lead))
            slots.append(slot)
        end = t
        if not slots:
            return end
        for slot, pts in zip(slots, self.clear_all(raw), strict=True):
            pts = drop_collinear(pts)
            lengths = np.hypot(*np.diff(pts, axis=0).T)
            times = t + np.concatenate(([0.0], np.cumsum(lengths))) / self.p.v_max
            self.put_path(times[1:], slot, pts[1:])
            end = max(end, float(times[-1]))
        return end

    def side_path(self, k: int, side: str, here: np.ndarray, h: float) -> np.ndarray:
        """Points an extra leader drives through on obstacle ``k``'s side up to height ``h``.

        It follows the side only between ``split_h`` and ``merge_h``, where the
        two sides are at least a robot apart: it joins the side there from
        where it was made leader, and leaves it there for a point a robot
        diameter beside the top vertex, on its own side, above the obstacle.
        It never drives round the bottom or top vertex itself: within a
        footprint radius of a vertex (the sides less than a robot apart) it
        would touch the sibling platoon's coverers at their lane ends; the
        tangent passes at the bottom and top heights cover the vertices' feet.
        """
        ob = self.obs[k]
        chain = ob.left if side == "right" else ob.right
        low, high = self.split_h[k], self.merge_h[k]
        if here[1] > high + EPS:  # already past the obstacle's sides: keep above it
            return np.vstack([here, [here[0], max(h, here[1])]])
        at = max(float(here[1]), low)
        pts = [here[None], chain.path(at, min(max(h, at), high))]
        if h > high:
            pts.append(self.beside_top(ob, chain, side, h)[None])
        return np.vstack(pts)

    def beside_top(self, ob, chain, side: str, h: float) -> np.ndarray:
        """Where an extra leader waits past obstacle ``ob``: a robot beside its top vertex, on its own side.

        At the look-ahead height ``h`` (at least a footprint radius over the
        top); where that point is inside another obstacle (two obstacles
        close together), the first free one further up or further out.
        """
        sign = 1.0 if side == "left" else -1.0
        d = self.p.robot_diameter + 0.01
        y0 = max(h, ob.top + self.r)
        for dx, dy in ((1, 0), (1, 1), (1, 2), (2, 0), (2, 1), (2, 2), (1, 3), (3, 0)):
            pt = np.array([chain.xs[-1] + sign * dx * d, y0 + dy * d])
            if not any(other.polygon.contains(shapely.Point(pt)) for other in self.obs):
                return pt
        return np.array([chain.xs[-1] + sign * d, y0])

    def clear(self, path: np.ndarray) -> np.ndarray:
        """The polyline with every segment that cuts a centre obstacle replaced by a detour round it.

        An end point inside a centre obstacle (a leader's target next to a
        neighbouring obstacle) first moves to the nearest point of its outline.
        """
        return self.clear_all([path])[0]

    def clear_all(self, paths: list[np.ndarray]) -> list[np.ndarray]:
        """:meth:`clear` for several polylines: one containment and one crossing test for all."""
        paths = [path.copy() for path in paths]
        if not self.obs:
            return paths
        ends = np.array([path[-1] for path in paths])
        inside = shapely.contains_xy(self.obs_polygons[:, None], ends[:, 0], ends[:, 1])
        for j in np.nonzero(inside.any(axis=0))[
            0
        ]:  # rare: the planner's own order, obstacle by obstacle
            end = shapely.Point(paths[j][-1])
            for ob in self.obs:
                if ob.polygon.contains(end):
                    ring = ob.polygon.exterior
                    end = ring.interpolate(ring.project(end))
                    paths[j][-1] = (end.x, end.y)
        a = np.vstack([path[:-1] for path in paths])
        b = np.vstack([path[1:] for path in paths])
        blocked = np.split(
            is_blocked(self.inner, a, b), np.cumsum([len(p) - 1 for p in paths])[:-1]
        )
        out = []
        for path, cut in zip(paths, blocked, strict=True):
            if not cut.any():
                out.append(path)
                continue
            pieces = [path[:1]]
            for i in range(len(path) - 1):
                pieces.append(
                    detour(self.obs, path[i], path[i + 1])[1:] if cut[i] else path[i + 1 : i + 2]
                )
            out.append(np.vstack(pieces))
        return out

    def closing_height(
        self, pl: Platoon, side: str, y0: float = 0.0, split_only: bool = False
    ) -> float:
        """Lowest height above ``y0`` where an obstacle that did not enter the strip over this boundary reaches it.

        Such an obstacle (one met inside the strip, or over the other boundary)
        closes the cell against the boundary on ``side`` there: that side's
        leader stops at it rather than going round it into another cell.
        ``split_only``: only the obstacles the platoon split at (on its other
        bound), whose closing ends the platoon's cell; an obstacle ahead that
        has not split it yet will split it first. ``inf`` when nothing
        reaches the boundary, or when the platoon's ``side`` bound is not the
        strip boundary.
        """
        if getattr(pl, side)[0][0] >= 0:
            return np.inf
        x_bound = 0.0 if side == "left" else self.width
        own = {k for k, _ in getattr(pl, side)}  # a bound taken over after a closed cell
        far = {k for k, split in (pl.right if side == "left" else pl.left) if split}
        meet = np.inf
        for ob in self.obs:
            if self.entry[ob.index] in (side, "outside") or ob.index in own:
                continue
            if split_only and ob.index not in far:
                continue
            chain = ob.left if side == "left" else ob.right
            at = chain.first_reach(x_bound, y0, self.length, rightwards=side == "right")
            if at is not None:
                meet = min(meet, at)
        return meet

    def leader_path(self, pl: Platoon, side: str, here: np.ndarray, h: float) -> np.ndarray:
        """Points a leader drives through from ``here`` to height ``h`` on its bound.

        On the strip boundary, pushed out round any obstacle that entered the
        strip over this boundary (the passable case); stopped at the closing
        height of any other obstacle that reaches the boundary.
        """
        h = max(float(here[1]), min(h, self.closing_height(pl, side, float(here[1]))))
        x_bound = 0.0 if side == "left" else self.width
        own = {k for k, _ in getattr(pl, side)}
        pushing = [ob for ob in self.obs if self.entry[ob.index] == side or ob.index in own]
        # Heights where the path can bend: its ends, the obstacles' vertices, and a
        # step (RAMP) either side of where a pushing obstacle starts or stops being
        # over the boundary (the leader turns out onto its side over that step).
        cand = [np.array([here[1], h])]
        cand += [ob.left.ys for ob in self.obs] + [ob.right.ys for ob in self.obs]
        for ob in pushing:
            chain = ob.left if side == "left" else ob.right
            f = chain.xs - x_bound
            cross = np.nonzero(np.sign(f[:-1]) * np.sign(f[1:]) < 0)[0]
            yc = chain.ys[cross] + (chain.ys[cross + 1] - chain.ys[cross]) * f[cross] / (
                f[cross] - f[cross + 1]
            )
            cand += [yc, yc - RAMP, yc + RAMP]
            # Where the near side (the one it is pushed onto) crosses the boundary, the
            # leader turns onto it exactly there: cutting that corner left the
            # footprint short of the obstacle's face (a PHY hole under a sloping face).
            near = ob.right if side == "left" else ob.left
            g = near.xs - x_bound
            cross = np.nonzero(np.sign(g[:-1]) * np.sign(g[1:]) < 0)[0]
            cand.append(
                near.ys[cross]
                + (near.ys[cross + 1] - near.ys[cross]) * g[cross] / (g[cross] - g[cross + 1])
            )
        e = np.concatenate(cand)
        ys = np.unique(np.concatenate([[here[1], h], e[(e > here[1]) & (e < h)]]))
        xs = np.full(len(ys), x_bound)
        for ob in pushing:
            inside = (ys >= ob.bottom) & (ys <= ob.top)
            lo, hi = ob.left.x_at(ys), ob.right.x_at(ys)
            if side == "left":
                over = inside & (lo <= xs + EPS) & (hi > xs)
                xs = np.where(over, hi, xs)
            else:
                over = inside & (hi >= xs - EPS) & (lo < xs)
                xs = np.where(over, lo, xs)
        k = getattr(pl, side)[-1][0]
        if (
            k >= 0
        ):  # its bound is an obstacle's side (taken over after a closed cell, say): follow it
            ob = self.obs[k]
            chain = ob.right if side == "left" else ob.left
            on = (ys >= ob.bottom) & (ys <= ob.top)
            xs = np.where(on, chain.x_at(ys), xs)
        return np.vstack([here[None], np.column_stack([xs, ys])])

    # ------------------------------------------------------- transitions
    def transition(self, t: float, nxt: Strip) -> float:
        """§2.6: every robot to its start in the next strip, at v_max, without crossing paths.

        The coverers first slide along the strip end to their first lanes (an
        order-keeping move along one line); then the leaders, waiting a
        look-ahead beyond the end, drive across, down just outside the new
        strip's boundaries and in onto them.
        """
        n = self.p.N
        here_world = self.log.last_xy.copy()
        # Roles by position, not by slot: after a closed cell the strip's
        # boundary leaders may be robots that started as coverers.
        lead = [int(self.slot_robot[s]) for s in self.end_leaders]
        self.enter_strip(nxt)
        local = to_local(here_world, nxt, self.y_min, self.y_max)
        lead.sort(key=lambda r: (local[r, 0], r))
        rest = sorted(set(range(n)) - set(lead), key=lambda r: (local[r, 0], r))
        # The coverers take the new lanes in the order they stand along the end line.
        self.slot_robot = np.array([lead[0], *rest, lead[1]])
        here = local[self.slot_robot]
        self.start_order = tuple(range(1, n - 1))
        first = self.first_platoon(t)
        coverers = np.array(first.coverers)
        lanes = self.lane_ends(first, 0.0)[0]
        t1 = self.move(t, coverers, here[coverers], lanes)
        self.put(t1, coverers, lanes)
        leaders = np.array([0, n - 1])
        out = self.p.robot_diameter * 1.01
        xs = np.array([-out, self.width + out])
        legs = [
            np.column_stack([xs, here[leaders, 1]]),
            np.column_stack([xs, np.full(2, self.lead)]),
            np.array([[0.0, self.lead], [self.width, self.lead]]),
        ]
        now, prev = t1, here[leaders]
        self.put(now, leaders, prev)
        for leg in legs:
            now = self.move(now, leaders, prev, leg)
            self.put(now, leaders, leg)
            prev = leg
        return now
