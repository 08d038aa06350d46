"""Parameter sets around a given one, for sensitivity searches.

Every perturbation is a bounded integer step that shrinks towards 0, so a
shrunk parameter set is the one you started from with as few keys changed,
by as little, as the failure allows.
"""

from __future__ import annotations

from hypothesis import strategies as st

from covproof.generators.shapes import centred_integers
from covproof.params import Params

#: Keys varied by :func:`parameter_sets` and the relative size of one step.
RELATIVE_KEYS: tuple[str, ...] = ("d", "s_t", "s_r", "v", "robot_diameter")


def parameter_sets(
    around: Params,
    rel_step: float = 0.02,
    max_steps: int = 5,
    vary_n: bool = True,
    vary_width: bool = True,
    keys: tuple[str, ...] = RELATIVE_KEYS,
) -> st.SearchStrategy[Params]:
    """Strategy for parameter sets near ``around``.

    Parameters
    ----------
    around
        The centre; the shrinker returns to it key by key.
    rel_step, max_steps
        Each key in ``keys`` moves by ``k * rel_step`` of its value, ``|k| <= max_steps``.
    vary_n
        Also move N by -2, 0 or +2 (never below 4).
    vary_width
        Also draw the strip width: the paper's ``(N/2 - 1) d`` (shrink target),
        the "naive" ``(N - 1) d`` of §2.4, or the paper's width scaled by a step.
    keys
        Float keys to vary (any float key of :class:`~covproof.params.Params`).

    Returns
    -------
    SearchStrategy[Params]
        Valid parameter sets (positive lengths and speeds); they may break the
        paper's preconditions, which the PRM property reports.
    """
    if not 0.0 < rel_step * max_steps < 1.0:
        raise ValueError("rel_step * max_steps must be in (0, 1) so every value stays positive")
    steps = centred_integers(max_steps)
    n_step = st.sampled_from((0, -2, 2)) if vary_n else st.just(0)
    width_mode = st.sampled_from(("paper", "naive", "scaled")) if vary_width else st.just("paper")

    def build(args: tuple[dict[str, int], int, str, int]) -> Params:
        moves, dn, mode, w_step = args
        changes: dict[str, object] = {
            key: getattr(around, key) * (1.0 + rel_step * k) for key, k in moves.items() if k
        }
        n = max(around.N + dn, 4)
        changes["N"] = n
        d = float(changes.get("d", around.d))  # type: ignore[arg-type]
        if mode == "naive":
            changes["strip_width"] = (n - 1) * d
        elif mode == "scaled":
            changes["strip_width"] = (n / 2.0 - 1.0) * d * (1.0 + rel_step * w_step)
        elif around.strip_width is None:
            changes["strip_width"] = None
        return around.with_(**changes)

    moves_st = st.fixed_dictionaries({key: steps for key in keys})
    return st.tuples(moves_st, n_step, width_mode, steps).map(build)
