"""One control period of the sweep: every robot's decision, from what it senses and knows.

:class:`Manoeuvres` holds the per-step behaviour of §2.2-§2.4 (detection and
splits, meetings, followers and wall-following, stretching); leaders, strip
and made, are in :mod:`covproof.model.leaders`. The :class:`~covproof.model.engine.Engine`
adds the run loop, jumping, recording and strip transitions; the state both
use is set up in ``Engine.enter_strip``.
"""

from __future__ import annotations

import math

import numpy as np

from covproof.model.approach import Approaching
from covproof.model.controller import (
    CW,
    clamp,
    contour_step,
    follower_targets,
    limit_step,
    needed_angle,
    round_the_corner,
    step_towards,
)
from covproof.model.groups import BOTH, LEAD, Knowledge, Split, Structure, split_pair
from covproof.model.leaders import Leading
from covproof.model.memory import is_in_range, sense_links
from covproof.model.safety import make_safe
from covproof.model.stretch import STRETCH_STEP, Stretching
from covproof.model.wall_leave import WallLeaving

#: A middle robot seeks its partner only while the neighbour it follows is this
#: far (m) inside its sensing range; nearer the edge it closes up first.
SEEK_SLACK = 0.4


class Manoeuvres(Approaching, Stretching, WallLeaving, Leading):
    """The robots' behaviour in one control period (mixed into the Engine)."""

    def structure_of(self, slot: int) -> Structure:
        return self.mem.know[slot].structure(self.p.N)

    def add_fact(self, slot: int, know: Knowledge) -> None:
        self.mem.know[slot] = self.mem.know[slot].merge(know)

    # ------------------------------------------------------------ sweep step
    def sweep_step(self) -> None:
        p = self.p
        seen = sense_links(self.pos, self.world, p.s_r)
        self.mem.communicate(seen, self.pos, self.t)
        changed = self.detect_obstacles(seen)
        changed |= self.detect_meetings(seen)
        if changed and p.communication == "relay":
            self.mem.communicate(seen, self.pos, self.t)
        moves = np.zeros_like(self.pos)
        self.move_followers(seen, moves)
        self.move_leaders(moves)
        self.publish_angles()
        moves = make_safe(self.pos, moves, self.world, p)
        self.advance(moves, p.dt)

    def detect_obstacles(self, seen: np.ndarray) -> bool:
        """§2.2: a robot sees an obstacle closer than d_o within (-gamma, gamma).

        "The presence of the obstacle is communicated to all the robots in the
        group": a split is passed on as soon as it is made, so a second robot
        of the group that detects an obstacle in the same period already knows
        its group is split (one split per obstacle; another obstacle is the
        nested case of §2.3). Robots it cannot reach this period may split
        too; their identical splits merge as one (:class:`Knowledge`).
        """
        p = self.p
        dist, idx = self.world.nearest(self.pos, within=p.d_o)
        close = np.nonzero(dist < p.d_o)[0]
        if len(close) == 0:
            return False
        near = self.world.nearest_points(self.pos[close], idx[close])
        rel = near - self.pos[close]
        bearing = np.arctan2(rel[:, 0], rel[:, 1])
        changed = False
        for k, s in enumerate(close.tolist()):
            if abs(bearing[k]) >= p.gamma:
                continue
            changed |= self.react_to_obstacle(
                s, int(idx[s]), float(dist[s]), float(bearing[k]), seen
            )
        return changed

    def react_to_obstacle(
        self, s: int, ob: int, dist: float, bearing: float, seen: np.ndarray
    ) -> bool:
        know = self.mem.know[s]
        if ob in know.passed or any(sp.obstacle == ob for sp in know.active):
            return False
        structure = self.structure_of(s)
        iv = structure.interval(s)
        if iv.anchor != "both" and iv.obstacle == ob:
            return False
        parent = None
        if iv.anchor != "both":
            parent = next(sp for sp in know.active if sp.ident in (iv.split_left, iv.split_right))
        key = (iv.a, iv.b, ob)
        pair = split_pair(iv.a, iv.b)
        if pair is None:
            if key not in self.refused:
                self.refused.add(key)
                self.emit("split_refused", [iv.a, iv.b], obstacle=ob, size=iv.size)
            return False
        made = None if parent is None else iv.far_end
        split = Split(
            ident=self.next_split_id,
            low=pair[0],
            a=iv.a,
            b=iv.b,
            obstacle=ob,
            depth=1 if parent is None else parent.depth + 1,
            made_leader=made,
            lead_obstacle=-1 if parent is None else parent.obstacle,
            parent=-1 if parent is None else parent.ident,
            made_at=self.t,
        )
        self.next_split_id += 1
        self.emit(
            "obstacle_detected",
            [s],
            obstacle=ob,
            distance=round(dist, 6),
            bearing=round(bearing, 6),
        )
        if made is not None:
            self.emit("made_leader", [made], obstacle=parent.obstacle)
        self.emit(
            "split",
            list(pair),
            group=sorted([int(self.slot_robot[iv.a]), int(self.slot_robot[iv.b])]),
            obstacle=ob,
            depth=split.depth,
        )
        self.mem.tell(s, Knowledge(frozenset({split})), seen)
        return True

    def detect_meetings(self, seen: np.ndarray) -> bool:
        """§2.2: the split pair meets in its desired relative position -> 'passed'."""
        tol = self.p.meet_tolerance
        changed = False
        for slot in range(self.p.N):
            for sp in self.mem.know[slot].active:
                lo, hi = sp.low, sp.low + 1
                if slot != lo:
                    continue
                if not seen[lo, hi]:
                    self.apart.add(sp.ident)
                    self.parted.add(sp.ident)
                    continue
                want = self.offsets[hi] - self.offsets[lo]
                near = np.hypot(*((self.pos[hi] - self.pos[lo]) - want)) <= tol
                # 'Meet *again*' (§2.2): only after the pair has been apart since
                # the split, or, if it never was, once both are past the obstacle.
                # Apart also while one of them wall-follows: a middle robot
                # waiting at the back for its partner must learn it has been.
                if not near:
                    self.apart.add(sp.ident)
                made = {m for m, _ in self.structure_of(slot).made_leaders}
                if (self.wall[lo] >= 0 and lo not in made) or (
                    self.wall[hi] >= 0 and hi not in made
                ):
                    continue
                if not self.is_met(lo, hi, sp.ident, sp.obstacle, seen):
                    continue
                fact = Knowledge(frozenset(), frozenset({sp.ident}), frozenset({sp.obstacle}))
                self.add_fact(lo, fact)
                self.add_fact(hi, fact)
                self.emit(
                    "rejoin",
                    [lo, hi],
                    group=sorted([int(self.slot_robot[sp.a]), int(self.slot_robot[sp.b])]),
                    obstacle=sp.obstacle,
                )
                # Its made leader, if it still leads (not released, its parent
                # split not rejoined first), follows its old neighbour again.
                if sp.made_leader in made:
                    self.emit(
                        "leader_released",
                        [sp.made_leader],
                        follows=int(
                            self.slot_robot[
                                sp.made_leader - 1 if sp.made_leader == sp.b else sp.made_leader + 1
                            ]
                        ),
                    )
                changed = True
        return changed

    def is_met(self, lo: int, hi: int, split: int, obstacle: int, seen: np.ndarray) -> bool:
        """Has split pair ``lo``, ``hi`` met *again* in its desired relative position (§2.2)?

        "robots N/2 and N/2 + 1 will meet again in their desired relative
        position": they sense each other within ``meet_tolerance`` of that
        relative position, and they have been apart since the split (with
        ``partner_seek = "apart"`` they drift apart right after it, following
        their halves, so only losing sight of each other counts), or, for an
        obstacle too small to hide one from the other, both are past it.
        The rejoin (``detect_meetings``) and a middle robot sent to its
        obstacle (§21) use this one test. A middle robot that met its
        obstacle itself stops *following the edge* on seeing its partner
        again (``may_stop_wall_follow``): the meeting then needs the
        conditions of §2.2 to clear, and requiring the relative position for
        leaving the edge held middle robots on the edge for good (13 of 50
        generated layouts ended stuck, docs/findings.md).
        """
        if not seen[lo, hi]:
            return False
        want = self.offsets[hi] - self.offsets[lo]
        if np.hypot(*((self.pos[hi] - self.pos[lo]) - want)) > self.p.meet_tolerance:
            return False
        met = self.parted if self.p.partner_seek == "apart" else self.apart
        if split in met:
            return True
        behind = self.world.max_y[obstacle] + self.world.offset
        return bool(self.pos[lo, 1] > behind and self.pos[hi, 1] > behind)

    # --------------------------------------------------------------- followers
    def move_followers(self, seen: np.ndarray, moves: np.ndarray) -> None:
        p = self.p
        n = p.N
        step = p.v_max * p.dt
        predicted = self.pos + self.vel * p.dt
        views: dict[int, list[int]] = {}
        for s in range(n):
            views.setdefault(id(self.mem.know[s]), []).append(s)
        for slots_list in views.values():
            structure = self.structure_of(slots_list[0])
            roles = structure.roles
            group = np.array(slots_list, dtype=np.int64)
            leads = roles.code[group] == LEAD
            slots = group[~leads]
            for s in group[leads & (group != 0) & (group != n - 1)].tolist():
                moves[s] = self.move_made_leader(s, structure)
            if len(slots) == 0:
                continue
            angles = self.mem.info_angle[slots, np.maximum(roles.far_end[slots], 0)]
            angles = self.joined_angles(roles.code[slots] == BOTH, slots, angles)
            tg = follower_targets(
                p, self.form, structure, self.pos, predicted, self.vel, angles, slots
            )
            desired = tg.desired.copy()
            f_seen = seen[slots, tg.followed]
            o_seen = np.where(tg.other >= 0, seen[slots, np.maximum(tg.other, 0)], False)
            # Formation mode with one neighbour not sensed: a hidden one is left
            # out; one merely out of range counts where it was last heard of
            # (else two robots cut off together would hold each other in place).
            one = (tg.other >= 0) & (f_seen != o_seen)
            for k in np.nonzero(one)[0]:
                s = slots[k]
                nb, gone = (
                    (tg.followed[k], tg.other[k]) if f_seen[k] else (tg.other[k], tg.followed[k])
                )
                desired[k] = predicted[nb] + self.formation_shift(s, nb)
                if not self.is_hidden(s, gone):
                    from_gone = self.dead_reckon(s, gone) + self.formation_shift(s, gone)
                    desired[k] = 0.5 * (desired[k] + from_gone)
            if p.middle_wall_follow == "until-meet":
                self.seek_partners(structure, slots, desired, f_seen, tg.followed)
            # Condition 3 of §2.2 is a neighbour hidden by an obstacle; one that is
            # merely out of range is caught up with at v_max (§2.2 remark), towards
            # where the robot last heard it was.
            lost = ~(f_seen | o_seen)
            for k in np.nonzero(lost)[0]:
                s = slots[k]
                nb = tg.followed[k]
                if not self.is_hidden(s, nb):
                    lost[k] = False
                    desired[k] = self.relayed_target(s, nb, tg, k)
            # Hysteresis for condition 3 too: a wall-follower must see its
            # neighbour clear of the obstacle by half the clearance to stop.
            grazing = (self.wall[slots] >= 0) & ~lost & (tg.followed >= 0)
            if grazing.any():
                g = np.nonzero(grazing)[0]
                hid, _ = self.world.blocked_segments(
                    self.pos[slots[g]], self.pos[tg.followed[g]], buffer=0.5 * p.wall_clearance
                )
                lost[g[hid]] = True
            reach = self.world.offset + p.wall_clearance
            d_dist, d_ob = self.world.nearest(desired, within=reach)
            unreachable = d_dist < self.world.offset * 0.999
            if p.wall_leave == "progress":
                # Hysteresis for condition 1 too: a wall-follower counts its
                # place reachable only once it lies clear of the obstacle by a
                # whole clearance, or it chatters on and off every period.
                unreachable |= (self.wall[slots] >= 0) & (d_dist < reach * 0.999)
            blocked, b_ob = self.world.blocked_segments(
                self.pos[slots], desired, buffer=p.robot_radius + 0.02
            )
            # Hysteresis: a wall-follower leaves the wall only once its straight
            # path clears the obstacle by half the wall clearance, or it chatters.
            following = self.wall[slots] >= 0
            if following.any():
                wide, w_ob = self.world.blocked_segments(
                    self.pos[slots[following]],
                    desired[following],
                    buffer=p.robot_radius + 0.5 * p.wall_clearance,
                )
                blocked[following] |= wide
                b_ob[following] = np.where(b_ob[following] >= 0, b_ob[following], w_ob)
            # Plain followers (no wall, nothing in the way, not the far end of a
            # split half) just head for their desired position: one array step.
            plain = ~(unreachable | blocked | lost | following) & (slots != roles.far_end[slots])
            moves[slots[plain]] = step_towards(self.pos[slots[plain]], desired[plain], step)
            for k in np.nonzero(~plain)[0].tolist():
                s = int(slots[k])
                reason = (
                    "unreachable"
                    if unreachable[k]
                    else "blocked"
                    if blocked[k]
                    else "no-neighbour"
                    if lost[k]
                    else ""
                )
                ob = -1
                if unreachable[k]:
                    ob = int(d_ob[k])
                elif blocked[k]:
                    ob = int(b_ob[k])
                elif lost[k] and self.wall[s] < 0:
                    ob = self.los_obstacle(s, tg.followed[k])
                moves[s] = self.follower_move(
                    s,
                    structure,
                    desired[k],
                    int(tg.followed[k]),
                    int(tg.side[k]),
                    reason,
                    ob,
                    seen,
                    step,
                )

    def partner_of(self, iv) -> int:
        """The far end's split partner (robot N/2+1 for robot N/2), or -1."""
        if iv.anchor == "left":
            return iv.b + 1 if iv.b + 1 < self.p.N else -1
        if iv.anchor == "right":
            return iv.a - 1
        return -1

    def seek_partners(
        self,
        structure: Structure,
        slots: np.ndarray,
        desired: np.ndarray,
        f_seen: np.ndarray,
        followed: np.ndarray,
    ) -> None:
        """§2.4: the middle robot of a split half heads for its partner until they meet.

        It aims at where its partner (as last heard of) wants it, in the
        formation's relative position; its half stretches behind it.
        """
        for k, s in enumerate(slots.tolist()):
            iv = structure.interval(s)
            partner = self.partner_of(iv)
            if s != iv.far_end or partner < 0 or not f_seen[k] or s in self.approaching:
                # It seeks only while it still sees the neighbour it follows;
                # one sent to its obstacle keeps its place by (3) to follow it.
                continue
            split = iv.split_right if s == iv.b else iv.split_left
            if self.p.partner_seek == "apart" and split not in self.apart:
                # Still side by side after the split: aiming at the partner's
                # relative position, which it already has, would freeze it
                # while its half drives on. It follows its half by (3).
                continue
            gap = math.dist(self.pos[s], self.pos[followed[k]] + self.vel[followed[k]] * self.p.dt)
            if self.p.partner_seek == "apart" and gap > self.p.s_r - SEEK_SLACK:
                # §2.4: it "ensures that its neighbor N/2 - 1 ... stays in its
                # detection range": with that neighbour near the edge of its
                # range it first closes up by (3), then seeks again.
                continue
            want = self.offsets[s] - self.offsets[partner]
            # Where it believes the partner is now: a stale position would
            # hold it in place once it no longer hears of it.
            desired[k] = self.dead_reckon(s, partner) + want

    def is_hidden(self, s: int, nb: int) -> bool:
        """Would ``nb`` be in range where it was last heard of, but behind an obstacle?"""
        where = self.mem.info_pos[s, [nb]]
        if not is_in_range(math.dist(self.pos[s], where[0]), self.p.s_r):
            return False
        blocked, _ = self.world.blocked_segments(self.pos[[s]], where)
        return bool(blocked[0])

    def formation_shift(self, s: int, nb: int) -> tuple[float, float]:
        """Where the preferred formation puts slot ``s`` relative to neighbour ``nb``."""
        sign = 1.0 if s % 2 else -1.0
        return (self.form.lateral if nb < s else -self.form.lateral, sign * self.form.forward)

    def dead_reckon(self, s: int, nb: int) -> np.ndarray:
        """Where ``s`` believes ``nb`` is now, from what it last heard of it.

        The group advances along y at no more than v, so the neighbour is
        assumed to have moved on at v since, up to the strip end. With
        ``reckon = "bounded"`` the belief goes no farther along the strip than
        the most advanced robot ``s`` has current news of (relayed this
        period), each measured from its own place in the formation: else a
        robot that lost one neighbour but hears of its group would drive on
        after a belief alone, beyond its group. A robot with no current news
        of anyone keeps the unbounded belief: it must catch up (§2.2 remark).
        """
        age = self.t - self.mem.info_t[s, nb]
        base = self.mem.info_pos[s, nb] + (0.0, self.p.v * age)
        if self.p.reckon == "bounded":
            current = self.mem.is_current(s, slice(None), self.t)
            current[[s, nb]] = False
            if current.any():
                front = np.max(self.mem.info_pos[s, current, 1] - self.offsets[current, 1])
                base[1] = min(
                    base[1], max(front + self.offsets[nb, 1], self.mem.info_pos[s, nb, 1])
                )
        base[1] = min(base[1], self.length)
        return base

    def relayed_target(self, s: int, nb: int, tg, k: int) -> np.ndarray:
        """Desired position from the neighbour's last relayed position."""
        base = self.dead_reckon(s, nb)
        shift = np.asarray(tg.desired[k]) - (self.pos[nb] + self.vel[nb] * self.p.dt)
        return base + shift

    def los_obstacle(self, s: int, nb: int) -> int:
        """The obstacle hiding neighbour ``nb`` from ``s``, or the nearest one in range."""
        blocked, which = self.world.blocked_segments(self.pos[[s]], self.pos[[nb]])
        if blocked[0]:
            return int(which[0])
        dist, idx = self.world.nearest(self.pos[[s]], within=self.p.s_r)
        return int(idx[0]) if dist[0] <= self.p.s_r else -1

    def follower_move(
        self, s, structure, desired, followed, side, reason, ob, seen, step
    ) -> np.ndarray:
        p = self.p
        iv = structure.interval(s)
        if self.wall[s] < 0 and self.is_to_approach(s, structure, seen, desired, side):
            self.approach_obstacle(s, iv, side)
        elif self.wall[s] < 0 and reason and ob >= 0:
            self.wall[s] = ob
            self.turned_back.pop(s, None)
            self.wall_dir[s] = side if p.wall_side == "paper" else self.side_of_leader(iv, ob, side)
            self.sticky[s] = p.middle_wall_follow == "until-meet" and s == iv.far_end
            if s == iv.far_end and ob == iv.obstacle:
                # It met its split's obstacle itself: no approach (§2.4) later.
                self.approached.add((iv.split_right if s == iv.b else iv.split_left, s))
            self.emit("wall_follow_on", [s], obstacle=ob, reason=reason)
        elif self.wall[s] >= 0 and self.may_stop_wall_follow(s, iv, seen) and not reason:
            self.emit("wall_follow_off", [s], obstacle=int(self.wall[s]))
            self.wall[s] = -1
            self.sticky[s] = False
            self.approaching.pop(s, None)
        if self.wall[s] < 0:
            move = step_towards(self.pos[s], desired, step)
            if s == iv.far_end and seen[s, followed]:
                # Heading for its partner, it keeps the neighbour it follows in range.
                move = limit_step(self.pos[s], move, math.inf, self.pos[followed], p.s_r - 0.1)
            return move
        move = contour_step(self.world, int(self.wall[s]), self.pos[s], int(self.wall_dir[s]), step)
        # Where the neighbour will be after this period (it moves too).
        anchor = self.pos[followed] + self.vel[followed] * p.dt if seen[s, followed] else None
        if p.wall_leave == "progress" and not self.sticky[s]:
            move = self.keep_place(s, move, desired, followed, bool(seen[s, followed]), step)
        if p.wall_leave == "progress" and self.sticky[s] and anchor is None and followed >= 0:
            # §2.4: the middle robot "ensures that its neighbor ... stays in its
            # detection range", also once it has lost it: where it believes it is.
            anchor = self.dead_reckon(s, followed)
        rear = None
        if self.sticky[s]:
            cx, cy = self.world.centroids[int(self.wall[s])]
            rear = (cx, cy, int(self.wall_dir[s]))
        # 'level' pace: never ahead (in y) of its desired position, or going round
        # at v_max it overtakes its place and drives away from its chain. Middle
        # robots follow the edge until they meet their partner (§7) either way.
        level = p.wall_pace == "level" and not self.sticky[s]
        y_cap = float(desired[1]) if level else math.inf
        if s in self.approaching and anchor is not None:
            approach = self.approach_move(s, desired, anchor, rear, step)
            if approach.any() and self.is_clear(s, self.pos[s] + approach):
                return approach
            # Its straight way along the edge is blocked (a corner between it
            # and its place): it follows the edge, as §2.4 programs it to.
        limited = limit_step(self.pos[s], move, y_cap, anchor, p.s_r - 0.1, rear)
        if not limited.any() and anchor is not None and rear is None and not level:
            limited = round_the_corner(
                self.world, int(self.wall[s]), self.pos[s], int(self.wall_dir[s]), move, anchor
            )
        if not limited.any() and anchor is not None and math.dist(self.pos[s], anchor) > p.s_r:
            # Its neighbour is already out of range and the edge leads farther
            # from it: held by the range limit it would stand there for good
            # (its leader no longer hears of it, so nobody waits). It catches
            # up along the sightline while that is clear (§2.2 remark), else
            # follows the edge: the range is lost already, going round is how
            # it gets back.
            limited = self.catch_up(s, anchor, step)
            if not limited.any():
                limited = limit_step(self.pos[s], move, y_cap, None, p.s_r - 0.1, rear)
        partner = self.partner_of(iv)
        in_sight = partner >= 0 and seen[s, partner]
        if rear is not None and self.pos[s, 1] > rear[1] and not limited.any() and not in_sight:
            # Waiting at the back of the obstacle with no partner in sight: it
            # is not coming this way (the obstacle was not between the halves).
            self.sticky[s] = False
        return limited

    def side_of_leader(self, iv, ob: int, side: int) -> int:
        """The paper's side, reversed round an obstacle on the subgroup leader's line."""
        anchor = {"left": iv.a, "right": iv.b}.get(iv.anchor)
        if iv.anchor == "both":
            # A joined group in formation mode: the leader of the robot's own
            # half (the paper's side, CW, is S1's, led by the left leader).
            anchor = iv.a if side == CW else iv.b
        leader = self.leaders.get(anchor)  # strip leaders only, not made leaders
        if leader is None:
            return side
        minx, _, maxx, _ = self.world.obstacles[ob].bounds
        # On the leader's boundary the leader goes round inside, unless it met a
        # dead end there and projected its boundary outwards (§2.5).
        if minx < leader.base_x < maxx and not leader.projections.get(ob):
            return -side
        return side

    def may_stop_wall_follow(self, s: int, iv, seen: np.ndarray) -> bool:
        """'basic': as soon as the conditions clear; 'until-meet': also see the partner (§2.4)."""
        if not self.sticky[s] or iv.anchor == "both":
            return True
        partner = self.partner_of(iv)
        split = iv.split_right if s == iv.b else iv.split_left
        # Met *again* (§2.2, as in detect_meetings): seeing the partner before
        # the pair has been apart is the split itself, not the meeting.
        if self.approaching.get(s) == split:
            # Its partner is coming round the far side: it waits at the back.
            return 0 <= partner < self.p.N and self.is_met(
                min(s, partner), max(s, partner), split, int(self.wall[s]), seen
            )
        if 0 <= partner < self.p.N and seen[s, partner] and split in self.apart:
            # Met (§2.4): now the conditions of §2.2 apply; while they hold it
            # stays sticky, waiting at the back next to its partner.
            return True
        # Round the back of the obstacle with no partner in sight: the partner is
        # not coming this way (the obstacle was not between the subgroups).
        ob = int(self.wall[s])
        if self.pos[s, 1] >= self.world.max_y[ob] + self.world.offset - 0.05:
            self.sticky[s] = False
            return True
        return False

    def publish_angles(self) -> None:
        """§2.4: the middle robot of a split subgroup stretches it as far as needed."""
        p = self.p
        rate = p.stretch_rate * p.dt
        for s in range(p.N):
            if not self.mem.know[s].active:
                self.mem.info_angle[s, s] = self.form.angle  # joined: the preferred link
                self.angle_emitted.pop(s, None)
                continue
            structure = self.structure_of(s)
            iv = structure.interval(s)
            current = self.mem.info_angle[s, s]
            target = self.form.angle
            seeking = self.p.middle_wall_follow == "until-meet" and self.partner_of(iv) >= 0
            if iv.anchor != "both" and s == iv.far_end and (self.wall[s] >= 0 or seeking):
                anchor = iv.a if iv.anchor == "left" else iv.b
                extent = abs(self.pos[s, 0] - self.mem.info_pos[s, anchor, 0])
                target = needed_angle(p, self.form, extent, iv.size - 1)
            new = current + clamp(target - current, -rate, rate)
            if iv.anchor == "both":
                # A joined group uses its preferred formation: nothing to relax.
                self.mem.info_angle[s, s] = self.form.angle
                self.angle_emitted.pop(s, None)
                continue
            self.mem.info_angle[s, s] = new
            last = self.angle_emitted.get(s, self.form.angle)
            if abs(new - last) >= STRETCH_STEP or (new == self.form.angle and last != new):
                self.angle_emitted[s] = new
                self.emit("stretch", [iv.a, iv.b], angle=round(new, 6))
