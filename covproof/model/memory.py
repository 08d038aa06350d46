"""What each robot senses of the others and remembers of the group.

Every robot keeps its own :class:`~covproof.model.groups.Knowledge` (split facts)
and a table of what it last heard of every other robot (position, stretch
angle, and when). Messages merge these along sensed links: through a whole
connected component each control period (``relay``, the paper), or one link
per period (``neighbour``).
"""

from __future__ import annotations

import numpy as np

from covproof.model.groups import Knowledge
from covproof.model.world import World


def is_in_range(dist: np.ndarray, s_r: float) -> np.ndarray:
    """Which distances are within sensing range.

    Closed range (DESIGN.md: sensed iff |p_i - p_j| <= s_r), with a relative
    1e-9 so that a link of exactly s_r = d survives floating-point rounding.
    """
    return dist <= s_r * (1 + 1e-9)


def sense_links(pos: np.ndarray, world: World, s_r: float) -> np.ndarray:
    """``seen[i, j]``: robots i and j sense each other (range s_r, line of sight).

    One compiled call (:meth:`World.sensed_links`): pairs in range found by a
    sort along x, not all N^2 pairs, then line of sight for those.
    """
    return world.sensed_links(pos, s_r)


def components(adjacency: np.ndarray) -> list[np.ndarray]:
    """Connected components of a small symmetric boolean adjacency matrix."""
    n = len(adjacency)
    label = np.full(n, -1)
    out = []
    for start in range(n):
        if label[start] >= 0:
            continue
        frontier = np.zeros(n, dtype=bool)
        frontier[start] = True
        seen = frontier.copy()
        while frontier.any():
            frontier = adjacency[frontier].any(axis=0) & ~seen
            seen |= frontier
        label[seen] = len(out)
        out.append(np.nonzero(seen)[0])
    return out


class Memories:
    """The robots' knowledge and information tables (``info_*[i, j]``: what i knows of j)."""

    def __init__(self, pos: np.ndarray, angle: float, mode: str):
        n = len(pos)
        self.n = n
        self.mode = mode
        self.know: list[Knowledge] = [Knowledge()] * n
        self.info_pos = np.tile(pos, (n, 1, 1))
        self.info_t = np.zeros((n, n))
        self.info_angle = np.full((n, n), angle)

    def is_current(self, i: int, j: int | slice | np.ndarray, t: float) -> np.ndarray | bool:
        """Whether what ``i`` knows of ``j`` was heard this period (at ``t``)."""
        return self.info_t[i, j] >= t - 1e-9

    def refresh(self, pos: np.ndarray, t: float) -> None:
        """After a jump every robot saw every other move with the formation."""
        self.info_pos[:] = pos
        self.info_t[:] = t

    def communicate(self, seen: np.ndarray, pos: np.ndarray, t: float) -> None:
        """Each robot notes its own state, then messages merge along sensed links."""
        n = self.n
        idx = np.arange(n)
        self.info_pos[idx, idx] = pos
        self.info_t[idx, idx] = t
        if self.mode == "relay":
            # Usually every chain link is sensed: then the group is one component.
            whole = n < 2 or bool(seen[idx[:-1], idx[1:]].all())
            for members in [idx] if whole else components(seen):
                self._merge(members)
        else:
            before_know = list(self.know)
            before = (self.info_pos.copy(), self.info_t.copy(), self.info_angle.copy())
            for i in range(n):
                nbrs = np.concatenate(([i], np.nonzero(seen[i])[0]))
                self._merge_into(i, nbrs, before_know, before)

    def tell(self, i: int, know: Knowledge, seen: np.ndarray) -> None:
        """Robot ``i`` learns ``know`` and passes it on at once as far as this
        period's messages go: its connected component (``relay``) or only
        itself (``neighbour``: the news leaves with next period's messages)."""
        if self.mode == "relay":
            members = next(c for c in components(seen) if i in c)
        else:
            members = np.array([i])
        for m in members.tolist():
            self.know[m] = self.know[m].merge(know)

    def _merge(self, members: np.ndarray) -> None:
        know = self.know[members[0]]
        for m in members[1:]:
            know = know.merge(self.know[m])
        for m in members:
            self.know[m] = know
        rows = self.info_t[members]
        best = members[np.argmax(rows, axis=0)]
        cols = np.arange(self.n)
        self.info_pos[members] = self.info_pos[best, cols]
        self.info_angle[members] = self.info_angle[best, cols]
        self.info_t[members] = self.info_t[best, cols]

    def _merge_into(self, i: int, nbrs: np.ndarray, know: list[Knowledge], before: tuple) -> None:
        info_pos, info_t, info_angle = before
        merged = know[i]
        for m in nbrs:
            merged = merged.merge(know[m])
        self.know[i] = merged
        best = nbrs[np.argmax(info_t[nbrs], axis=0)]
        cols = np.arange(self.n)
        self.info_pos[i] = info_pos[best, cols]
        self.info_angle[i] = info_angle[best, cols]
        self.info_t[i] = info_t[best, cols]
