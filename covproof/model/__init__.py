"""The model: the paper's algorithm as a decentralised discrete-event simulation.

In: a :class:`~covproof.params.Params` and a :class:`~covproof.layout.Layout`.
Out: a frozen :class:`~covproof.trace.Trace` (every robot's position at every
sample, and the events), through :func:`simulate`.

Open :mod:`covproof.model.engine` first: it runs the strips, steps or jumps
the control periods and records the trace. The rest, bottom up:

- :mod:`~covproof.model.world`: what can be sensed (obstacles, line of sight, contours),
  answered by compiled kernels (:mod:`~covproof.model.kernels`,
  :mod:`~covproof.model.kernels_jump`) on an :class:`~covproof.model.obstacles.ObstacleTable`,
  loaded by :mod:`~covproof.model.compiled` (cache folder, the announced first compile);
- :mod:`~covproof.model.formation`: strips and the preferred zigzag;
- :mod:`~covproof.model.groups`: splits, subgroups and roles from shared facts;
- :mod:`~covproof.model.memory`: what each robot has heard of the others;
- :mod:`~covproof.model.controller`: one robot's desired position and move;
- :mod:`~covproof.model.leaders`: leaders on boundaries, dead ends, wall-following leaders;
- :mod:`~covproof.model.manoeuvres`: splits, wall-following, rejoining;
- :mod:`~covproof.model.safety`: no robot into an obstacle or another robot;
- :mod:`~covproof.model.modes`: each robot's role and mode, recorded as ``mode`` events;
- :mod:`~covproof.model.scenarios`: the embedded default and the paper's figures.
"""

from covproof.model.engine import STEADY_TOL, Engine, simulate
from covproof.model.formation import (
    Formation,
    formation_offsets_world,
    plan_strips,
    preferred_formation,
    slot_to_robot,
    to_local,
    to_world,
)
from covproof.model.modes import CONDITIONS, MODES, ModeRecorder
from covproof.model.scenarios import (
    SCENARIOS,
    benchmark_layout,
    default_layout,
    figure4,
    figure5,
    figure6_dead_end,
    figure6_passable,
    figure7,
    nested,
    regular_polygon,
)

__all__ = [
    "CONDITIONS",
    "MODES",
    "SCENARIOS",
    "STEADY_TOL",
    "Engine",
    "Formation",
    "ModeRecorder",
    "benchmark_layout",
    "default_layout",
    "figure4",
    "figure5",
    "figure6_dead_end",
    "figure6_passable",
    "figure7",
    "formation_offsets_world",
    "nested",
    "plan_strips",
    "preferred_formation",
    "prepare_engine",
    "regular_polygon",
    "simulate",
    "slot_to_robot",
    "to_local",
    "to_world",
]


def prepare_engine() -> bool:
    """Compile the engine's kernels now if the cache lacks them (announced on stderr).

    Returns whether it compiled. Call it before spawning processes that
    simulate, so that each of them loads the cache instead of compiling.
    """
    import sys

    from covproof.model.compiled import prepare

    return prepare(sys.stderr)[2]
