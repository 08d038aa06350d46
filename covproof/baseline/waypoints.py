"""The baseline's record of where each robot is when: timed waypoints, kept as numpy chunks.

Every recording call appends one chunk (a time, or times, for some robots
and their world positions); the robots' current positions and kept times
are numpy arrays, so recording a whole platoon, or a whole polyline of one
robot, is a handful of array operations, not a Python loop per robot.

The rule a waypoint follows (the planner's, unchanged): a waypoint no later
than the robot's last *kept* time (plus ``EPS``) does not start a new
waypoint; it moves the last one there, which keeps its time.
"""

from __future__ import annotations

import numpy as np

#: Times closer than this count as equal (s).
EPS = 1e-9


class WaypointLog:
    """Timed waypoints of ``n`` robots (world frame), recorded in chunks."""

    def __init__(self, n: int) -> None:
        self.n = n
        #: Time of each robot's last kept waypoint (-inf: none yet).
        self.kept_t = np.full(n, -np.inf)
        #: Each robot's current position (that of its last waypoint).
        self.last_xy = np.full((n, 2), np.nan)
        self._t: list[np.ndarray] = []
        self._robot: list[np.ndarray] = []
        self._xy: list[np.ndarray] = []
        self._new: list[np.ndarray] = []

    def add(self, t: float, robots: np.ndarray, world: np.ndarray) -> None:
        """Robots ``robots`` (distinct) are at ``world`` at time ``t``."""
        robots = np.asarray(robots, dtype=np.int64).reshape(-1)
        new = t > self.kept_t[robots] + EPS
        self.kept_t[robots] = np.where(new, t, self.kept_t[robots])
        self.last_xy[robots] = world
        self._append(np.full(len(robots), float(t)), robots, world, new)

    def add_path(self, times: np.ndarray, robot: int, world: np.ndarray) -> None:
        """One robot passes the points ``world`` at the (non-decreasing) ``times``."""
        times = np.asarray(times, dtype=float)
        if len(times) == 0:
            return
        new = np.empty(len(times), dtype=bool)
        kept = float(self.kept_t[robot])
        for i, t in enumerate(times.tolist()):  # the rule is sequential; a few points per call
            new[i] = t > kept + EPS
            if new[i]:
                kept = t
        self.kept_t[robot] = kept
        self.last_xy[robot] = world[-1]
        self._append(times, np.full(len(times), robot, dtype=np.int64), world, new)

    def _append(
        self, t: np.ndarray, robots: np.ndarray, world: np.ndarray, new: np.ndarray
    ) -> None:
        self._t.append(t)
        self._robot.append(robots)
        self._xy.append(np.asarray(world, dtype=float).reshape(-1, 2))
        self._new.append(new)

    def paths(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per robot, its kept waypoints: ``(times, positions)``, in the order recorded."""
        t = np.concatenate(self._t)
        robot = np.concatenate(self._robot)
        xy = np.vstack(self._xy)
        new = np.concatenate(self._new)
        order = np.argsort(robot, kind="stable")
        t, robot, xy, new = t[order], robot[order], xy[order], new[order]
        bounds = np.searchsorted(robot, np.arange(self.n + 1))
        out = []
        for i in range(self.n):  # one slice per robot
            lo, hi = bounds[i], bounds[i + 1]
            starts = lo + np.nonzero(new[lo:hi])[0]
            # a kept waypoint ends where the robot was last put before the next one
            ends = np.concatenate([starts[1:], [hi]]) - 1
            out.append((t[starts], xy[ends]))
        return out
