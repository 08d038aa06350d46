"""What each robot perceives in one control period, from the world's arrays in one compiled call.

The sensing step sits between the world (ground truth) and the per-robot
controller: a robot perceives only the robots within s_r in line of sight
(their offsets from itself) and the obstacles within s_r (the nearest one,
its distance and nearest point; within d_o it is detected, §2.2). Row ``i``
of an :class:`Observation` is robot ``i``'s perception, and depends only on
its own position and on what lies within s_r of it: moving a robot that no
one senses changes no other robot's row (``tests/test_sensing.py``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from covproof.model.world import World


@dataclass(frozen=True, slots=True)
class Observation:
    """Every robot's perception in one control period (row ``i``: robot ``i``).

    Attributes
    ----------
    seen
        ``(N, N)`` bool: robot i senses robot j (within s_r, closed, and in
        line of sight); symmetric, False on the diagonal.
    offsets
        ``(N, N, 2)``: where i perceives j, relative to itself (m); nan
        where j is not sensed.
    obstacle
        ``(N,)`` index of the nearest obstacle within s_r (-1: none).
    obstacle_distance
        ``(N,)`` distance to it (m; inf: none).
    obstacle_point
        ``(N, 2)`` its nearest point (local frame, m; nan: none).
    detected
        ``(N,)`` bool: that obstacle is nearer than d_o (the paper's detection).
    """

    seen: np.ndarray
    offsets: np.ndarray
    obstacle: np.ndarray
    obstacle_distance: np.ndarray
    obstacle_point: np.ndarray
    detected: np.ndarray

    def row(self, i: int) -> tuple[np.ndarray, ...]:
        """Robot ``i``'s perception alone, as arrays (for comparing perceptions)."""
        return (
            self.seen[i],
            self.offsets[i],
            self.obstacle[i : i + 1],
            self.obstacle_distance[i : i + 1],
            self.obstacle_point[i],
            self.detected[i : i + 1],
        )


def sense(world: World, pos: np.ndarray, s_r: float, d_o: float) -> Observation:
    """Every robot's perception of the robots at ``pos`` (local frame) and of ``world``.

    One compiled call: pairs within range by a sort along x, line of sight by
    segment tests against the obstacles' boxes and edges, nearest obstacles
    pruned at s_r.
    """
    seen, dist, idx, near = world.sense_all(pos, s_r)
    offsets = np.where(seen[..., None], pos[None, :, :] - pos[:, None, :], np.nan)
    return Observation(
        seen=seen,
        offsets=offsets,
        obstacle=idx,
        obstacle_distance=dist,
        obstacle_point=near,
        detected=dist < d_o,
    )
