"""A middle robot sent to its split's obstacle: §2.4 beside a boundary obstacle.

:class:`Approaching` is mixed into :class:`~covproof.model.manoeuvres.Manoeuvres`.
§2.4: "When robot N/2 (resp. N/2 + 1) encounters the obstacle, it is now
programmed to follow the obstacle's edge until it meets its neighbor". At an
obstacle across the *other* half's strip boundary, where that half goes round
outside behind its leader (§2.5), the middle robot of this half never comes
near the obstacle by itself, and the band between its lane and the
obstacle's inner face is nobody's (docs/findings.md F1). With
``middle_approach = "lost"`` it is sent to the obstacle once the pair has
come apart and follows its edge level with its half until the pair meets
(docs/interpretation.md §21).
"""

from __future__ import annotations

import math

import numpy as np

from covproof.model.controller import CW, limit_step, step_towards


class Approaching:
    """The approach rule of a middle robot (mixed into Manoeuvres)."""

    def is_on_leader_line(self, iv, ob: int) -> bool:
        """Does obstacle ``ob`` lie across the strip boundary of ``iv``'s strip leader (§2.5)?"""
        anchor = {"left": iv.a, "right": iv.b}.get(iv.anchor)
        leader = self.leaders.get(anchor)
        if leader is None:
            return False
        minx, _, maxx, _ = self.world.obstacles[ob].bounds
        return minx < leader.base_x < maxx

    def approach_side(self, iv, ob: int, side: int) -> int:
        """The side a middle robot goes round its split's obstacle (as ``follower_move``)."""
        return side if self.p.wall_side == "paper" else self.side_of_leader(iv, ob, side)

    def is_to_approach(self, s: int, structure, seen: np.ndarray, desired, side: int) -> bool:
        """Should middle robot ``s`` go to its split's obstacle and follow its edge?

        With ``middle_approach = "lost"``, yes when all hold: the pair has
        come apart since the split (so the partner is following its own
        half); ``s`` has not yet followed this obstacle (once per split: a
        middle robot released at the back does not come again); it still
        senses the neighbour it follows and is not past the obstacle; the
        obstacle lies across the strip boundary of the *partner's* leader
        (§2.5: that half goes round it there); the pair goes round it on
        opposite sides, each by its own side rule (the obstacle is between
        the halves); and its place by (3) faces the edge it goes round (left
        of the obstacle going clockwise), so it can follow that edge level
        with its half.
        """
        if self.p.middle_approach != "lost" or self.p.middle_wall_follow != "until-meet":
            return False
        iv = structure.interval(s)
        partner = self.partner_of(iv)
        if s != iv.far_end or partner < 0 or iv.obstacle < 0:
            return False
        split = iv.split_right if s == iv.b else iv.split_left
        if split not in self.apart or (split, s) in self.approached:
            return False
        followed = s - 1 if s == iv.b else s + 1
        if not seen[s, followed]:
            return False  # it closes up on its own half first
        if self.pos[s, 1] >= self.world.max_y[iv.obstacle] + self.world.offset:
            return False
        theirs_iv = structure.interval(partner)
        if not self.is_on_leader_line(theirs_iv, iv.obstacle):
            return False
        mine = self.approach_side(iv, iv.obstacle, side)
        theirs = self.approach_side(theirs_iv, iv.obstacle, -side)
        cx = self.world.centroids[iv.obstacle][0]
        on_left = float(desired[0]) < cx
        return mine != theirs and on_left == (mine == CW)

    def approach_obstacle(self, s: int, iv, side: int) -> None:
        """Start following the edge of the split's obstacle (sticky, until the meeting)."""
        ob = iv.obstacle
        split = iv.split_right if s == iv.b else iv.split_left
        self.approached.add((split, s))
        self.approaching[s] = split
        self.wall[s] = ob
        self.wall_dir[s] = self.approach_side(iv, ob, side)
        self.sticky[s] = True
        self.emit("wall_follow_on", [s], obstacle=ob, reason="approach")

    def approach_move(self, s, desired, anchor, rear, step) -> np.ndarray:
        """A middle robot sent to its obstacle follows its edge level with its half.

        It heads for the point of the wall-following contour nearest its
        place by (3), so it crosses to the obstacle and then slides along
        the edge as its place moves on, pulled back into the range of the
        neighbour it follows (§2.4: it "ensures that its neighbor ... stays
        in its detection range"): it never stops where its half leaves it.
        """
        reach = self.p.s_r - 0.1
        contour = self.world.contour(int(self.wall[s]))
        goal = contour.point_at(contour.locate(np.asarray(desired, dtype=float)))
        off = goal - anchor
        dist = float(np.hypot(*off))
        if dist > reach:
            goal = anchor + off * (reach / dist)
        return limit_step(
            self.pos[s], step_towards(self.pos[s], goal, step), math.inf, None, reach, rear
        )
