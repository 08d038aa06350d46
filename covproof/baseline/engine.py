"""The complete-coverage baseline of Rekleitis et al. (2004), as the paper's §3 describes it.

Per strip (the same strips and transitions as the paper's algorithm): two
*leaders* drive along the strip boundaries, a look-ahead ``lead`` ahead of the
others, and keep line of sight with each other; the *coverers* between them
travel back and forth across the strip at v_max, each over its own lane,
stepping forward by a pass spacing below the footprint (robot diameter), so
their footprints cover all free space physically. When an obstacle comes
between the leaders (it breaks their line of sight) the platoon splits: the
coverer nearest the obstacle on each side becomes a leader and follows the
obstacle's side, and each side sweeps on as a platoon of its own (repeating
the procedure for further obstacles). Past the obstacle the two platoons
wait for each other and merge; the two obstacle leaders become coverers again.

The run is planned platoon by platoon, pass by pass (each platoon its own
clock, the earliest first): every robot's path is a polyline of timed
waypoints, recorded exactly (every waypoint of every robot is a sample time
of the trace, and robots move straight at constant speed in between). All
robots of a platoon share a pass's timing, so per pass the geometry is
numpy over the platoon's robots. Readings: docs/interpretation.md, "The
complete-coverage baseline"; the model: docs/baseline.md.
"""

from __future__ import annotations

import heapq
from dataclasses import replace

import numpy as np
import shapely

from covproof.baseline.cells import Cells
from covproof.baseline.cups import Cups
from covproof.baseline.geometry import (
    EPS,
    CentreObstacle,
    centre_obstacles,
    interiors,
    spans_at,
)
from covproof.baseline.motion import Motion
from covproof.baseline.platoon import Platoon
from covproof.baseline.waypoints import WaypointLog
from covproof.errors import InputError
from covproof.layout import Layout
from covproof.model import plan_strips, slot_to_robot, to_local
from covproof.params import Params
from covproof.trace import Event, Strip, Trace

#: The algorithm's name in traces.
ALGORITHM = "rekleitis2004"
#: Pass spacing as a fraction of the footprint in the "overlap" pass mode:
#: neighbouring passes overlap by 10 % so physical coverage holds with a margin.
OVERLAP_SPACING = 0.9
#: Leaders drive this many robot diameters ahead of the coverers' pass line.
LEAD_DIAMETERS = 2.0
#: Height step of the search for the last pass under a held-up extra leader (m).
MIN_STEP = 0.02
#: How much wider PHY's obstacle band is than the gap the robots keep (m):
#: the margin by which the footprints reach past the band's edge.
BAND_SLACK = 0.01


def pass_spacing(params: Params) -> float:
    """Forward step between two passes, m."""
    if params.baseline_passes == "tile":
        return params.robot_diameter
    return OVERLAP_SPACING * params.robot_diameter


def centre_gap(params: Params) -> float:
    """Gap a baseline robot's disc keeps from an obstacle, m: a quarter of ``wall_clearance``."""
    return params.wall_clearance / 4.0


def physical_band(params: Params) -> float:
    """Width of the band round each obstacle that PHY leaves out, m: the gap plus ``BAND_SLACK``.

    A baseline robot's footprint reaches exactly ``centre_gap`` from a flat
    obstacle face (closer at corners, whose buffered outline is a chord
    polygon inside the circle), so everything farther than the gap is in
    reach: the band is that gap and a centimetre, enough for PHY to be
    decided (certified with a margin of about ``BAND_SLACK``) and no wider,
    so that a hole the model leaves near an obstacle is not hidden in it.
    """
    return centre_gap(params) + BAND_SLACK


def free_speed(params: Params, width: float | None = None) -> float:
    """The baseline's closed-form progress speed in free space, m/s.

    Each of the N - 2 coverers owns a lane of width l = W / (N - 2). Per pass
    it crosses its lane (``overlap``: centre edge to edge, length l; ``tile``:
    footprint edge to edge, length l - D) and steps forward by the spacing s
    (0.9 D or D), so it advances s per (crossing + s) of driving at v_max:
    v_max s / (l + s) (``overlap``) or v_max D / l (``tile``, the DESIGN.md bound).
    """
    w = params.width if width is None else width
    lane = w / max(params.N - 2, 1)
    s = pass_spacing(params)
    cross = max(lane - params.robot_diameter, 0.0) if params.baseline_passes == "tile" else lane
    return params.v_max * s / (cross + s)


def simulate_baseline(params: Params, layout: Layout) -> Trace:
    """Run the baseline on a layout and return its trace (``algorithm = "rekleitis2004"``)."""
    return BaselineEngine(params, layout).run()


class BaselineEngine(Motion, Cells, Cups):
    """One run of the baseline. Call :meth:`run` once."""

    def __init__(self, params: Params, layout: Layout) -> None:
        if params.N < 3:
            raise InputError(
                "N",
                f"the baseline needs two leaders and at least one interior robot, N = {params.N}",
                fix="use N >= 3 to compare with the complete-coverage baseline",
            )
        self.p = params
        self.layout = layout
        self.strips = plan_strips(params, layout)
        _, self.y_min, _, self.y_max = layout.bounds
        self.length = self.y_max - self.y_min
        self.s = pass_spacing(params)
        self.lead = LEAD_DIAMETERS * params.robot_diameter
        self.r = params.robot_radius
        #: How far a pass may cut into an obstacle's top cap (half the gap: no contact).
        self.cap = centre_gap(params) / 2.0
        self.log = WaypointLog(params.N)
        self.events: list[Event] = []
        self.stuck = False
        self.next_pid = 0
        #: The coverers of a strip's first platoon, left to right (set by each transition).
        self.start_order = tuple(range(1, params.N - 1))

    # ------------------------------------------------------------------ run
    def run(self) -> Trace:
        t = 0.0
        n = self.p.N
        self.emit(0.0, "start", range(n), strip=0)
        for k, strip in enumerate(self.strips):
            if k == 0:  # later strips are entered by the transition (which assigns the roles)
                self.enter_strip(strip)
                self.place_start(0.0)
            t = self.sweep_strip(t)
            if self.stuck:
                break
            self.emit(t, "strip_end", range(n), strip=k)
            if k + 1 < len(self.strips):
                self.emit(t, "transition_start", range(n), strip=k + 1)
                t = self.transition(t, self.strips[k + 1])
                self.emit(
                    t, "transition_end", range(n), strip=k + 1, heading=self.strips[k + 1].heading
                )
        if not self.stuck:
            self.emit(t, "finish", range(n), strip=len(self.strips) - 1)
        times, positions = self.samples()
        return Trace(
            params=self.p,
            layout=self.layout,
            times=times,
            positions=positions,
            events=tuple(sorted(self.events, key=lambda e: e.t)),
            strips=self.strips,
            algorithm=ALGORITHM,
        )

    def enter_strip(self, strip: Strip) -> None:
        self.strip = strip
        self.width = strip.width
        self.slot_robot = slot_to_robot(self.p.N, strip.heading)
        local = [
            shapely.transform(ob, lambda c: to_local(c, strip, self.y_min, self.y_max))
            for ob in self.layout.obstacles
        ]
        self.obs: tuple[CentreObstacle, ...] = centre_obstacles(local, self.r + centre_gap(self.p))
        self.inner = interiors(self.obs)
        self.obs_polygons = np.array([ob.polygon for ob in self.obs], dtype=object)
        shapely.prepare(self.obs_polygons)
        d = self.p.robot_diameter
        self.split_h = {ob.index: ob.split_height(d) for ob in self.obs}
        self.merge_h = {ob.index: ob.merge_height(d) for ob in self.obs}
        # Passes run exactly at the heights where an obstacle (grown by the
        # clearance) starts or stops meeting the strip: there the pass line is
        # tangent to it and covers its foot.
        box = shapely.box(-EPS, -1e9, self.width + EPS, 1e9)
        heights = set()
        #: Where each obstacle enters the strip (its lowest point inside it):
        #: over the "left" or "right" boundary, "inside", or "outside" the strip.
        self.entry: dict[int, str] = {}
        for ob in self.obs:
            inside = shapely.intersection(ob.polygon, box)
            if inside.is_empty:
                self.entry[ob.index] = "outside"
                continue
            bottom, top = float(inside.bounds[1]), float(inside.bounds[3])
            self.entry[ob.index] = self.entry_side(ob, bottom)
            high = self.merge_h[ob.index]
            inner = self.entry[ob.index] == "inside"
            # The last pass of two split platoons runs where the sides come within a
            # robot; the pass before a split and the merged pass run just inside the
            # bottom and top caps (by ``cap``, half the gap: no contact), so that their
            # footprints reach the foot of the vertex between the two sides. Also where
            # the sides are a robot apart within the cap (a slightly tilted bottom or top
            # edge): a tangent pass there left the edge's far end a few millimetres out
            # of reach (benchmark field). A flat edge (a robot wide at the very bottom or
            # top) is met by a tangent pass, which runs along it.
            if inner and top >= ob.top - EPS and high < top - EPS:
                heights |= {min(high, top - self.cap), top - self.cap}
            else:
                heights.add(top)
            if inner and bottom <= ob.bottom + EPS and self.split_h[ob.index] > bottom + EPS:
                heights.add(bottom + self.cap)
            else:
                heights.add(bottom)
        self.critical = np.array(sorted(heights))
        #: Slots of the leaders on the strip's left and right boundary at its end.
        self.end_leaders = [0, self.p.N - 1]
        self.detected: set[int] = set()
        self.joins: dict[int, tuple[tuple[int, ...], float, str, tuple[tuple[int, bool], ...]]] = {}

    def entry_side(self, ob: CentreObstacle, bottom: float) -> str:
        """How the platoons meet obstacle ``ob`` (lowest at ``bottom`` in the strip).

        ``"left"``/``"right"``: it is over that strip boundary at the latest
        height a first pass above its bottom can run (one spacing up), so a
        platoon takes it as that side's bound and its leader goes round it;
        ``"inside"``: it splits the platoon (and may close a cell against a
        boundary higher up, where that side's leader stops).
        """
        y = min(bottom + self.s, ob.top)
        lo, hi = float(ob.left.x_at(y)), float(ob.right.x_at(y))
        if lo <= EPS:
            return "left"
        if hi >= self.width - EPS:
            return "right"
        return "inside"

    # ------------------------------------------------------------ recording
    def emit(self, t: float, kind: str, slots, **data) -> None:
        if hasattr(self, "slot_robot"):
            robots = tuple(sorted(int(self.slot_robot[s]) for s in slots))
        else:
            robots = tuple(sorted(int(s) for s in slots))
        self.events.append(Event(round(float(t), 9), kind, robots, data))

    def place_start(self, t: float) -> None:
        n = self.p.N
        platoon = self.first_platoon(t)
        lanes = self.lane_ends(platoon, 0.0)[0]
        self.put(t, np.array(platoon.coverers), lanes)
        self.put(t, np.array([0, n - 1]), np.array([[0.0, self.lead], [self.width, self.lead]]))

    def first_platoon(self, t: float) -> Platoon:
        n = self.p.N
        self.next_pid += 1
        return Platoon(
            self.next_pid,
            self.start_order,
            0,
            n - 1,
            ((-1, False),),
            ((-1, False),),
            0.0,
            1,
            t,
        )

    def sweep_strip(self, t0: float) -> float:
        """Sweep the current strip from its start positions; return when every platoon is done."""
        first = self.first_platoon(t0)
        self.do_pass(first, 0.0, first.t)
        first = replace(first, direction=-1, t=self.clock)
        queue: list[tuple[float, int, Platoon]] = [(first.t, first.pid, first)]
        waiting: list[Platoon] = []
        finished: list[float] = []
        while queue:
            _, _, pl = heapq.heappop(queue)
            result = self.advance(pl, waiting)
            for nxt in result:
                heapq.heappush(queue, (nxt.t, nxt.pid, nxt))
            if not result and pl.y >= self.length - EPS:
                finished.append(pl.t)
                self.note_end_leaders(pl)
            if self.stuck:
                return max([pl.t, *finished])
        if waiting:
            t = max(w.t for w in waiting)
            slots = [s for w in waiting for s in self.members(w)]
            self.emit(
                t,
                "stuck",
                slots,
                reason="a platoon waits for a merge that never comes",
                model_limit=True,
            )
            self.stuck = True
            return t
        return max(finished) if finished else t0

    def note_end_leaders(self, pl: Platoon) -> None:
        """Remember the leaders on the strip boundaries of a platoon that finished the strip."""
        if pl.left[0][0] < 0 and pl.left_leader >= 0:
            self.end_leaders[0] = pl.left_leader
        if pl.right[0][0] < 0 and pl.right_leader >= 0:
            self.end_leaders[1] = pl.right_leader

    def members(self, pl: Platoon) -> list[int]:
        leaders = [s for s in (pl.left_leader, pl.right_leader) if s >= 0]
        return [*leaders, *pl.coverers]

    def advance(self, pl: Platoon, waiting: list[Platoon]) -> list[Platoon]:
        """One pass of a platoon (or its split, merge or end); the platoons to continue with."""
        pl = self.take_joiners(pl)
        at_end = pl.y >= self.length - EPS
        if pl.cups:
            swept = self.sweep_cups(pl, force=at_end)
            if at_end:  # once more, so that the strip's end time is after the sweep
                return [swept]
            pl = swept
        if at_end:
            return []
        y = self.next_height(pl.y)
        # Bounds that end here: an obstacle the platoon split at means waiting for its sibling.
        for side in ("left", "right"):
            stack = getattr(pl, side)
            k, split = stack[-1]
            top = self.obs[k].top if k >= 0 else np.inf
            # (a pass just inside the cap: ``critical``; a flat top: at the top itself)
            cap = self.cap if k >= 0 and self.merge_h[k] < top - EPS else 0.0
            if k >= 0 and split and (y > self.merge_h[k] + EPS or y >= top - cap - EPS):
                # Above where its sides are a robot apart the two platoons would meet.
                return self.wait_or_merge(pl, side, k, waiting)
            if k >= 0 and y >= self.obs[k].top - EPS:
                pl = replace(pl, **{side: stack[:-1]})
                if stack[-2][0] < 0:  # a cup opens only against the strip boundary
                    pl = self.note_cup(pl, k, side)
        pl, more = self.meet_obstacles(pl, y)
        if self.stuck:
            return []
        if more is not None:
            # Below where the obstacle's sides are a robot apart the two would meet.
            k = more.left[-1][0]
            y = max(y, min(self.split_h[k], self.length))
            # The platoon whose extra leader is nearer its start on the obstacle goes first
            # (the order two platoons of one clock are planned in).
            first, second = sorted((pl, more), key=lambda q: self.start_distance(q, k))
            t = self.relocate_split(first, second, k, y)
            # A lone coverer-leader whose first pass starts at the obstacle first traces its side.
            first, second = (
                replace(q, t=self.trace_side(q, y, t, first=True), fresh=False)
                for q in (first, second)
            )
            return [*self.pass_or_leave(first, y, waiting), *self.pass_or_leave(second, y, waiting)]
        return self.pass_or_leave(pl, y, waiting)

    def pass_or_leave(self, pl: Platoon, y: float, waiting: list[Platoon]) -> list[Platoon]:
        """The pass at height ``y``, or leaving the cell where it has closed there."""
        a, b = self.interval(pl, y)
        # A leader stops where the cell closes against its boundary: passes keep a
        # look-ahead below it (the cell is left once the next pass would come closer).
        closing = min(self.closing_height(pl, sd, split_only=True) for sd in ("left", "right"))
        if b - a < EPS or y > closing - self.lead + EPS:
            return self.leave_cell(pl, y, waiting)
        blocked = self.leader_in_the_way(pl, y, a, b)
        if blocked is not None:
            # The cell ends under the held leader, but first with the highest pass the
            # separation rule allows: ending it one spacing lower left a band taller than
            # a footprint between its last pass and the merged one (a PHY hole).
            last = self.last_clear_height(pl, y)
            if last is not None:
                return [self.pass_at(pl, last)]
            return self.wait_or_merge(pl, *blocked, waiting)
        return [self.pass_at(pl, y)]

    def last_clear_height(self, pl: Platoon, y: float) -> float | None:
        """Highest height between the last pass and ``y`` whose pass keeps a robot from a held leader.

        ``None`` when there is none at least ``MIN_STEP`` above the last pass.
        """
        for h in np.arange(y - MIN_STEP, pl.y + MIN_STEP - EPS, -MIN_STEP):
            a, b = self.interval(pl, float(h))
            if b - a > EPS and self.leader_in_the_way(pl, float(h), a, b) is None:
                return float(h)
        return None

    def next_height(self, y: float) -> float:
        """The next pass height: one spacing on, but never past a critical height or the strip end."""
        nxt = min(y + self.s, self.length)
        ahead = self.critical[(self.critical > y + EPS) & (self.critical < nxt - EPS)]
        return float(ahead[0]) if len(ahead) else nxt

    def interval(self, pl: Platoon, y: float) -> tuple[float, float]:
        """The platoon's free centre interval [A, B] across the strip at height ``y``."""
        lk, rk = pl.left[-1][0], pl.right[-1][0]
        a = 0.0 if lk < 0 else float(self.obs[lk].right.x_at(y))
        b = self.width if rk < 0 else float(self.obs[rk].left.x_at(y))
        return a, b

    def meet_obstacles(self, pl: Platoon, y: float) -> tuple[Platoon, Platoon | None]:
        """Apply the obstacles met inside the platoon's interval at height ``y``.

        An obstacle over one end of the interval becomes that side's bound (the
        leader goes round it, §2.5's passable case); one strictly inside splits
        the platoon (returned second); one over the whole interval closes the cell.
        """
        own = {k for k, _ in (*pl.left, *pl.right)}
        self.detect(pl, y + self.lead)
        for _ in range(len(self.obs) + 1):
            a, b = self.interval(pl, y)
            inside = [
                (k, lo, hi)
                for k, lo, hi in spans_at(self.obs, y)
                if k not in own
                and hi > a + EPS
                and lo < b - EPS
                and self.obs[k].bottom + self.cap < y - EPS < y + self.cap + EPS < self.obs[k].top
            ]
            if not inside:
                return pl, None
            k, lo, hi = inside[0]
            own.add(k)
            if lo <= a + EPS and hi >= b - EPS:
                self.close_cell(pl, f"obstacle {k} closes its cell")
                return pl, None
            # Over an end of the interval, or taken as the strip boundary's (entry_side).
            if lo <= a + EPS or (self.entry[k] == "left" and pl.left[-1][0] < 0):
                pl = replace(pl, left=(*pl.left, (k, False)))
            elif hi >= b - EPS or (self.entry[k] == "right" and pl.right[-1][0] < 0):
                pl = replace(pl, right=(*pl.right, (k, False)))
            else:
                return self.split(pl, k, y, (a, lo, hi, b))
        return pl, None

    def detect(self, pl: Platoon, h: float) -> None:
        """Emit ``obstacle_detected`` when an obstacle first comes between the leaders (their sight line)."""
        for k, lo, hi in spans_at(self.obs, h):
            a, b = self.interval(pl, min(h, self.length))
            if k not in self.detected and hi > a and lo < b:
                self.detected.add(k)
                leaders = [s for s in (pl.left_leader, pl.right_leader) if s >= 0]
                self.emit(pl.t, "obstacle_detected", leaders, obstacle=k, height=float(h))

    # ------------------------------------------------------------ passes
    def lane_ends(self, pl: Platoon, y: float) -> tuple[np.ndarray, np.ndarray]:
        """Start and end point of every coverer's next pass at height ``y``, in coverer order."""
        a, b = self.interval(pl, y)
        m = len(pl.coverers)
        if self.p.baseline_passes == "tile":
            lo_edge = a if pl.left[-1][0] < 0 else a - self.r
            hi_edge = b if pl.right[-1][0] < 0 else b + self.r
            lane = (hi_edge - lo_edge) / m
            lo = lo_edge + np.arange(m) * lane + self.r
            hi = lo - 2 * self.r + lane
            mid = (lo + hi) / 2
            lo, hi = np.minimum(lo, mid), np.maximum(hi, mid)
            lo, hi = np.clip(lo, a, b), np.clip(hi, a, b)
        else:
            lane = (b - a) / m
            lo = a + np.arange(m) * lane
            hi = lo + lane
        start, end = (lo, hi) if pl.direction > 0 else (hi, lo)
        ys = np.full(m, y)
        return np.column_stack([start, ys]), np.column_stack([end, ys])

    def pass_at(self, pl: Platoon, y: float) -> Platoon:
        """Step the platoon to height ``y`` (new lanes, leaders on), then run the pass there."""
        t = pl.t
        start, _ = self.lane_ends(pl, y)
        slots = np.array(pl.coverers)
        here = self.position(pl.coverers)
        t_lead = self.move_leaders(pl, t, y)
        if pl.fresh:  # the new leader gets out of the way, then the coverers relocate in turn
            self.put(t_lead, slots, here)
            leaders = [s for s in (pl.left_leader, pl.right_leader) if s >= 0]
            standing = self.position(leaders) if leaders else None
            t_step = self.move_in_turn(t_lead, slots, here, start, standing)
        else:
            t_step = self.move(t, slots, here, start)
        t1 = max(t_step, t_lead)
        self.put(t1, slots, start)
        self.do_pass(pl, y, t1)
        return replace(pl, y=y, direction=-pl.direction, t=self.clock, fresh=False)

    def do_pass(self, pl: Platoon, y: float, t: float) -> None:
        start, end = self.lane_ends(pl, y)
        slots = np.array(pl.coverers)
        ways = self.lane_ways(pl, y, start, end)
        lengths = np.abs(end[:, 0] - start[:, 0])
        for i, way in ways.items():
            lengths[i] = float(np.hypot(*np.diff(way, axis=0).T).sum())
        dur = float(lengths.max()) / self.p.v_max
        self.put(t, slots, start)
        if pl.fresh:
            t = self.trace_side(pl, y, t, first=True)
            self.put(t, slots, start)
        for i, way in ways.items():  # round a vertex's foot, at the pass's common timing
            run = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(way, axis=0).T))))
            self.put_path(t + dur * run[1:-1] / run[-1], slots[i], way[1:-1])
        self.clock = t + max(dur, EPS * 10)
        self.put(self.clock, np.array(pl.coverers), end)
        self.clock = self.trace_side(pl, y, self.clock)
        for s in (pl.left_leader, pl.right_leader):
            if s >= 0:
                self.put(self.clock, np.array([s]), self.position([s]))
