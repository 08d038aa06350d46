"""A wall-follower away from its place: leaving the wall, waiting, catching up.

:class:`WallLeaving` is mixed into :class:`~covproof.model.manoeuvres.Manoeuvres`.
§2.2: a robot wall-follows "until none of the above conditions is satisfied.
After that, it assumes its desired position again". ``keep_place`` is the
``wall_leave = "progress"`` reading of that sentence (docs/interpretation.md
§16); ``catch_up`` is the §2.2 remark ("the robot simply rides towards the
desired position at the maximum allowed velocity, trying to catch up") for a
follower whose neighbour is already out of range. Both read only what the
robot senses or believes (``dead_reckon``), never another robot's true state
when it is unsensed.
"""

from __future__ import annotations

import math

import numpy as np

from covproof.model.controller import is_carried_back, step_towards


class WallLeaving:
    """How a wall-follower gets back to its place (mixed into Manoeuvres)."""

    def is_clear(self, s: int, end: np.ndarray, spare: float = 0.02) -> bool:
        """Is the straight path from robot ``s`` to ``end`` clear of every obstacle
        (``spare`` m beyond the robot's radius; 2 cm by default)?"""
        blocked, _ = self.world.blocked_segments(
            self.pos[[s]], np.asarray(end, dtype=float)[None], buffer=self.p.robot_radius + spare
        )
        return not blocked[0]

    def catch_up(self, s: int, target: np.ndarray, step: float) -> np.ndarray:
        """A step towards ``target`` if the whole straight path to it is clear, else none."""
        return step_towards(self.pos[s], target, step) if self.is_clear(s, target) else np.zeros(2)

    def keep_place(
        self,
        s: int,
        move: np.ndarray,
        desired: np.ndarray,
        followed: int,
        sees: bool,
        step: float,
    ) -> np.ndarray:
        """A wall-follower's move when the contour carries it away from its place.

        §2.2: it wall-follows "until none of the above conditions is
        satisfied. After that, it assumes its desired position again". Once it
        is ahead (along the strip) of its desired position, or the contour
        carries it backwards, going on round the contour away from that
        position would circle the obstacle; instead it heads straight for its
        place while that first step is clear, and otherwise waits until the
        group carries its place on. Otherwise it follows the contour as the
        paper says, even where that takes it farther for a while (round the
        corner of an obstacle that hides its place; a wait there could hold
        the chain its place depends on).
        """
        here = math.dist(self.pos[s], desired)
        back = is_carried_back(
            self.world, int(self.wall[s]), self.pos[s], int(self.wall_dir[s]), move
        )
        if not back:
            self.turned_back.pop(s, None)
        away = self.pos[s, 1] > desired[1] or back
        # Waiting is for its place to come; if the neighbour it follows is
        # leaving its range instead, its place is not coming that way.
        # Where it believes that neighbour is: sensed (one period ahead), or as
        # last heard of and dead-reckoned; never its true, unsensed state.
        ahead = None
        if followed >= 0:
            ahead = (
                self.pos[followed] + self.vel[followed] * self.p.dt
                if sees
                else self.dead_reckon(s, followed)
            )
        leaving = ahead is not None and math.dist(self.pos[s], ahead) > self.p.s_r - 0.1
        if not away or math.dist(self.pos[s] + move, desired) < here - 1e-9:
            # Behind its place and not carried backwards, or the contour still
            # brings it nearer: the paper's wall-following.
            return move
        if leaving or not sees:
            # Close up on that neighbour along the sightline while it is clear
            # (§2.4: the neighbour "stays in its detection range"), else the
            # paper's contour (condition 3: it goes round to restore sight).
            towards = step_towards(self.pos[s], ahead, step)
            # Hysteresis, as for leaving the wall (move_followers): a step that
            # way clear by 2 cm may lead back into the very spot the contour
            # just took it out of (the next step that way is blocked), and it
            # would shuttle between the two for good (tests/data/f2/
            # chatter-stuck-n10). Once it is turned back at the same spot
            # twice, it takes that way again only with half the wall
            # clearance to spare, until the contour stops carrying it back.
            spot, chatter, went = self.turned_back.get(s, (None, False, False))
            spare = 0.5 * self.p.wall_clearance if chatter else 0.02
            if self.is_clear(s, self.pos[s] + towards, spare):
                self.turned_back[s] = (spot, chatter, True)
                return towards
            if went:
                again = spot is not None and math.dist(spot, self.pos[s]) < 0.5 * step
                self.turned_back[s] = (self.pos[s].copy(), chatter or again, False)
            return move
        direct = step_towards(self.pos[s], desired, step)
        if self.is_clear(s, self.pos[s] + direct):
            return direct
        # Waiting is only for a robot ahead of its place: the group carries
        # the place on to it. Behind its place, with the obstacle in the way,
        # the place never comes (the chain behind follows it, its leader waits
        # for its middle robot): the paper's wall-following goes on.
        if self.pos[s, 1] <= desired[1] or self.is_unreachable(desired):
            return move
        return np.zeros(2)

    def is_unreachable(self, place: np.ndarray) -> bool:
        """Is ``place`` closer to an obstacle than a wall-follower's centre may come?

        Condition 1 of §2.2 ("the desired position cannot be reached"): a
        robot whose place is there wall-follows; waiting for that place
        (keep_place) would hold it in the way of the robots that go round.
        Stricter than ``move_followers``' condition 1, which adds a whole
        clearance of hysteresis for wall-followers: reusing that one here
        breaks CON by 3 mm on tests/data/f2/behind-its-place-n12 (robots 6
        and 7 at 3.3027 m, t = 39.3 s), so this test stays its own.
        """
        dist, _ = self.world.nearest(np.asarray(place, dtype=float)[None], within=self.world.offset)
        return bool(dist[0] < self.world.offset - 1e-9)
