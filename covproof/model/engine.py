"""The discrete-event engine: the one mutable core; it returns a frozen Trace.

A run sweeps the strips in order. In steady formation motion (the group
joined and in its preferred formation, leaders on their boundaries, every
chain link sensed, no robot near enough to an obstacle to react to it) the
engine jumps to the next event: a robot coming that near an obstacle, a
sensed link appearing or vanishing, or the strip end (the last control
instant before the event, then steps onto it). Otherwise it steps every
robot's controller with the control period ``dt``. Every sample is a
row of the trace; between samples each robot moves on a straight segment at
constant speed, so the trace is exact.

Decentralisation: each robot decides from its own sensing and its own
:class:`~covproof.model.groups.Knowledge` and information table, which messages
merge along sensed links (``communication = "relay"``: through the whole
connected component each period; ``"neighbour"``: one link per period).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import shapely

from covproof.layout import Layout
from covproof.model.controller import (
    CCW,
    CW,
    contour_step,
    step_towards,
)
from covproof.model.formation import (
    plan_strips,
    preferred_formation,
    slot_to_robot,
    to_local,
    to_world,
)
from covproof.model.leaders import LOOK_AHEAD, LeaderState
from covproof.model.manoeuvres import Manoeuvres
from covproof.model.memory import Memories, is_in_range
from covproof.model.modes import ModeRecorder
from covproof.model.safety import closest_approach, make_safe
from covproof.model.world import World
from covproof.params import Params
from covproof.trace import Event, Strip, Trace

#: Largest deviation (m) from the preferred formation that still counts as
#: steady motion; the jump segment ends exactly on the formation.
STEADY_TOL = 0.01
#: Tolerance (m) for "every robot is back in formation" at a strip end.
STRIP_END_TOL = 0.05
#: A jump ends this far (m) short of the first possible change of a sensed link.
LINK_MARGIN = 0.01


def simulate(
    params: Params,
    layout: Layout,
    *,
    jump: bool = True,
    on_progress: Callable[[float, float], None] | None = None,
) -> Trace:
    """Run the model on a layout and return its trace.

    Parameters
    ----------
    params, layout
        What to simulate.
    jump
        ``True`` (default): jump over steady formation motion. ``False``: step
        every control period everywhere (same model; for benchmarks).
    on_progress
        Called now and then with ``(simulated seconds, obstacle-free sweep
        seconds)``, for a progress bar; it does not change the run.
    """
    return Engine(params, layout, jump=jump, on_progress=on_progress).run()


class Engine(Manoeuvres):
    """One run. Call :meth:`run` once."""

    def __init__(
        self,
        params: Params,
        layout: Layout,
        *,
        jump: bool = True,
        on_progress: Callable[[float, float], None] | None = None,
    ):
        self.p = params
        self.on_progress = on_progress
        self.layout = layout
        self.jump = jump
        self.strips = plan_strips(params, layout)
        _, self.y_min, _, self.y_max = layout.bounds
        self.length = self.y_max - self.y_min
        self.t = 0.0
        self.times: list[float] = []
        self.samples: list[np.ndarray] = []
        self.events: list[Event] = []
        sweep = sum(self.length / params.v + s.width / params.v_max for s in self.strips)
        self.sweep_time = sweep
        self.time_limit = params.time_factor * sweep + 120.0
        self.stall_window = max(60.0, 20.0 * params.d / params.v)
        self.done = False
        self.next_split_id = 1
        self.modes = ModeRecorder(params.N)

    # ------------------------------------------------------------------ run loop
    def run(self) -> Trace:
        self.enter_strip(0, None)
        self.record()
        self.emit("start", range(self.p.N), strip=0)
        steps = 0
        while not self.done:
            steps += 1
            if self.on_progress is not None and steps % 64 == 0:
                self.on_progress(self.t, self.sweep_time)
            if self.t > self.time_limit:
                self.emit("time_limit", range(self.p.N), limit=self.time_limit)
                break
            if self.phase == "sweep":
                if not (self.jump and self.try_jump()):
                    self.sweep_step()
                if not self.done and self.is_strip_done():
                    self.end_strip()
                elif not self.done:
                    self.watch_progress()
            else:
                self.transition_step()
        return Trace(
            params=self.p,
            layout=self.layout,
            times=np.array(self.times),
            positions=np.array(self.samples),
            events=tuple(self.events),
            strips=self.strips,
        )

    def watch_progress(self) -> None:
        """End the run with a ``stuck`` event once the group stops advancing.

        Progress is the mean forward position of the robots; if it gains less
        than 0.5 m in ``stall_window`` seconds some subgroup is stuck (STK), and
        running on to the time limit would only cost time.
        """
        mean_y = float(self.pos[:, 1].mean())
        if mean_y > self.best_progress + 0.5:
            self.best_progress, self.progress_t = mean_y, self.t
        elif self.t - self.progress_t > self.stall_window:
            self.emit("stuck", range(self.p.N), reason=f"no progress for {self.stall_window:g} s")
            self.done = True

    # ------------------------------------------------------------ strip set-up
    def enter_strip(self, k: int, world_pos: np.ndarray | None) -> None:
        p = self.p
        n = p.N
        self.k = k
        self.strip: Strip = self.strips[k]
        self.form = preferred_formation(p, self.strip.width)
        self.offsets = np.asarray(self.form.offsets)
        self.slot_robot = slot_to_robot(n, self.strip.heading)
        local_obs = [
            shapely.transform(ob, lambda c: to_local(c, self.strip, self.y_min, self.y_max))
            for ob in self.layout.obstacles
        ]
        self.world = World(local_obs, p.robot_radius, p.wall_clearance)
        if world_pos is None:
            self.pos = self.offsets.copy()
        else:
            self.pos = to_local(world_pos[self.slot_robot], self.strip, self.y_min, self.y_max)
        self.vel = np.tile([0.0, p.v], (n, 1))
        self.mem = Memories(self.pos, self.form.angle, p.communication)
        self.wall = np.full(n, -1, dtype=np.int64)
        self.wall_dir = np.zeros(n, dtype=np.int64)
        self.sticky = np.zeros(n, dtype=bool)
        # wall-follower -> (spot it was last turned back at, shuttling there?, went that way)
        self.turned_back: dict[int, tuple] = {}
        self.link_angle = np.full(n, self.form.angle)  # per slot, for (3) (§2.4, §23)
        self.angle_emitted: dict[int, float] = {}
        self.refused: set[tuple[int, int, int]] = set()
        self.apart: set[int] = set()
        self.parted: set[int] = set()  # splits whose pair lost sight of each other
        # (split, middle robot) that followed, or was sent to, the split's obstacle
        self.approached: set[tuple[int, int]] = set()
        self.approaching: dict[int, int] = {}  # middle robot sent to its obstacle -> split
        self.leaders = {
            0: LeaderState(0.0, 0.0, -1.0),
            n - 1: LeaderState(self.strip.width, self.strip.width, 1.0),
        }
        self.cap = {s: self.end_y(s) for s in (0, n - 1)}
        self.phase = "sweep"
        self.best_progress, self.progress_t = float(self.pos[:, 1].mean()), self.t

    # ------------------------------------------------------------- recording
    def record(self) -> None:
        world = to_world(self.pos, self.strip, self.y_min, self.y_max)
        out = np.empty_like(world)
        out[self.slot_robot] = world
        if self.times and self.t <= self.times[-1]:
            self.samples[-1] = out
        else:
            self.times.append(self.t)
            self.samples.append(out)
        self.modes.observe(self)  # role and mode changes as events (covproof.model.modes)

    def emit(self, kind: str, slots, **data) -> None:
        robots = tuple(sorted(int(self.slot_robot[s]) for s in slots))
        self.events.append(Event(round(self.t, 9), kind, robots, data))

    def advance(self, moves: np.ndarray, duration: float) -> None:
        self.pos = self.pos + moves
        self.vel = moves / duration
        self.t += duration
        self.record()

    # ----------------------------------------------------------------- jumping
    def try_jump(self) -> bool:
        """Jump over steady formation motion to the next event, if steady now."""
        p = self.p
        n = p.N
        if any(k.active for k in self.mem.know) or (self.wall >= 0).any():
            return False
        if any(st.mode != "line" or st.line_x != st.base_x for st in self.leaders.values()):
            return False
        ref = (self.pos - self.offsets).mean(axis=0)
        if np.abs(self.pos - (ref + self.offsets)).max() > STEADY_TOL:
            return False
        ref[0] = 0.0  # the template's lateral place is fixed by the boundaries
        # The jump also closes the deviation from the formation and snaps it to
        # the boundaries: every robot strays at most ``wobble`` from translating.
        snap = ref + self.offsets - self.pos
        wobble = float(np.hypot(snap[:, 0], snap[:, 1]).max())
        reach = self.obstacle_reach() + wobble
        dist, _ = self.world.nearest(self.pos, within=reach)
        if (dist <= reach).any():
            return False
        to_end = self.cap[0] - (ref[1] + self.offsets[0, 1])
        travel = min(
            self.world.first_approach(self.pos, to_end, reach),
            self.first_sight_change(to_end, snap, wobble) - LINK_MARGIN,
        )
        if travel < to_end:
            # Stop on the control-period grid, as a stepped run would, and
            # step from there onto the event.
            period = p.v * p.dt
            travel = math.floor(travel / period) * period
        else:
            travel = to_end
        if travel <= 2 * p.v * p.dt:
            return False
        target = ref + self.offsets + (0.0, travel)
        moves = target - self.pos
        duration = travel / p.v
        speed = np.hypot(moves[:, 0], moves[:, 1]) / duration
        if speed.max() > p.v_max:
            return False
        self.advance(moves, duration)
        self.vel = np.tile([0.0, p.v], (n, 1))
        self.mem.refresh(self.pos, self.t)
        return True

    def obstacle_reach(self) -> float:
        """Closest a robot may come to an obstacle while the formation just translates.

        Within it a robot may detect the obstacle (d_o) or its controller may
        react to the obstacle's edge (the wall clearance plus a period's move,
        and the leaders' look-ahead); farther away only line of sight matters.
        """
        p = self.p
        edge = self.world.offset + 2 * p.v_max * p.dt + 2 * LOOK_AHEAD
        return max(p.d_o, edge) + 0.05

    def first_sight_change(self, travel: float, snap: np.ndarray, wobble: float) -> float:
        """Forward travel after which some sensed link may appear or vanish.

        ``snap`` is each robot's move besides the translation (``wobble`` its
        largest length). Returns 0 if the jump is not steady motion: a chain
        neighbour not sensed now, or a pair coming into or out of range.
        """
        pos = self.pos
        a, b = np.triu_indices(self.p.N, 1)
        at_start = is_in_range(np.hypot(*(pos[a] - pos[b]).T), self.p.s_r)
        i, j = a[at_start], b[at_start]
        blocked, _ = self.world.blocked_segments(pos[i], pos[j])
        chain = j == i + 1
        if chain.sum() < self.p.N - 1 or blocked[chain].any():
            return 0.0
        # Distances change only by the snap. Along linear motion distance is
        # convex: in range at both ends is in range throughout, and out at
        # both ends must not dip in between.
        end = pos + snap
        at_end = is_in_range(np.hypot(*(end[a] - end[b]).T), self.p.s_r)
        ever = is_in_range(closest_approach(pos, snap, a, b), self.p.s_r)
        if not (np.array_equal(at_end, at_start) and np.array_equal(ever, at_start)):
            return 0.0
        return self.world.first_link_change(pos[i], pos[j], blocked, travel, wobble)

    # ---------------------------------------------------------- strip ends
    def is_strip_done(self) -> bool:
        n = self.p.N
        if any(k.active for k in self.mem.know) or (self.wall >= 0).any():
            return False
        if any(
            self.pos[s, 1] < self.cap[s] - 1e-6 or st.line_x != st.base_x
            for s, st in self.leaders.items()
        ):
            return False
        ref = self.pos[0] - self.offsets[0]
        return bool(np.abs(self.pos - (ref + self.offsets)).max() <= STRIP_END_TOL) and n > 0

    def end_strip(self) -> None:
        self.emit("strip_end", range(self.p.N), strip=self.k)
        if self.k + 1 >= len(self.strips):
            self.emit("finish", range(self.p.N), strip=self.k)
            self.done = True
            return
        nxt = self.strips[self.k + 1]
        form = preferred_formation(self.p, nxt.width)
        robots = slot_to_robot(self.p.N, nxt.heading)
        world_targets = np.empty((self.p.N, 2))
        world_targets[robots] = to_world(np.asarray(form.offsets), nxt, self.y_min, self.y_max)
        own = world_targets[self.slot_robot]
        self.targets = to_local(own, self.strip, self.y_min, self.y_max)
        self.phase = "transition"
        self.emit("transition_start", range(self.p.N), strip=self.k + 1)

    def transition_step(self) -> None:
        """§2.6: move the group to the start of the next strip, reversed."""
        p = self.p
        delta = self.targets - self.pos
        far = np.hypot(delta[:, 0], delta[:, 1])
        blocked, which = self.world.blocked_segments(
            self.pos, self.targets, buffer=p.robot_radius + 0.02
        )
        if not blocked.any():
            duration = max(far.max() / p.v_max, p.dt)
            self.advance(delta, duration)
        else:
            moves = step_towards(self.pos, self.targets, p.v_max * p.dt)
            for s in np.nonzero(blocked)[0]:
                contour = self.world.contour(int(which[s]))
                sp = contour.locate(self.pos[s])
                ccw = contour.tangent_at(sp, CCW)
                direction = CCW if float(np.dot(ccw, delta[s])) >= 0 else CW
                moves[s] = contour_step(
                    self.world, int(which[s]), self.pos[s], direction, p.v_max * p.dt
                )
            self.advance(make_safe(self.pos, moves, self.world, p), p.dt)
        if np.abs(self.targets - self.pos).max() <= 1e-9:
            world_pos = np.empty_like(self.pos)
            world_pos[self.slot_robot] = to_world(self.pos, self.strip, self.y_min, self.y_max)
            self.enter_strip(self.k + 1, world_pos)
            self.emit("transition_end", range(p.N), strip=self.k, heading=self.strip.heading)
