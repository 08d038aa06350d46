"""PHY: physical coverage: every point of free space passes under some robot's footprint.

The complete-coverage baseline's own promise (Rekleitis et al. 2004, the
paper's §3: interior robots "physically covering all the free space"). The
certification is COV's (:func:`covproof.coverage.certify_coverage`) with the
footprint radius ``robot_diameter / 2`` instead of s_t. Free space here
leaves out a band round every obstacle, :func:`covproof.baseline.physical_band`:
the gap a baseline robot keeps from obstacles (``wall_clearance / 4``),
which no footprint can enter, plus 1 cm, so that the footprints that follow
an obstacle reach past the band's edge and PHY is decided; no wider, so that
a hole near an obstacle is not hidden (docs/properties.md, PHY).

The paper's algorithm does not promise it (§1: the free space "is *sensed* by
the robots, but not necessarily physically covered"): on its traces PHY is
``not applicable`` (see :data:`covproof.properties.APPLIES`).
"""

from __future__ import annotations

import shapely

from covproof.baseline import physical_band
from covproof.coverage import DEFAULT_STEPS, certify_coverage
from covproof.properties.common import make_verdict
from covproof.properties.cov import coverage_details, violation_witness
from covproof.trace import Trace
from covproof.verdicts import Verdict

#: Relative cushion for the certifier's floating-point allowance (it uses 1e-5 r).
ROUNDING = 1e-4


def decided_slack(params) -> float:
    """Smallest band slack (band minus the robots' gap) for which PHY is decided in the certifier's global pass, m.

    A robot that follows an obstacle face at the gap ``g`` it keeps reaches
    exactly ``g`` from the face with its footprint, so it reaches past the
    band's edge (``g`` + slack) by the slack. The certifier's global pass
    proves coverage with discs of radius ``r (1 - sigma) - e - delta``
    (sigma its slack, 5 %; e the measured simplification error, at most
    1 % of r; delta rounding): it certifies the band's edge only if the
    slack exceeds ``r (sigma + 1 %) + delta`` = 9.0 mm for r = 0.15 m. A
    smaller slack is decided, if at all, by the later local passes
    (1.25 % of r + 0.2 %: 2.2 mm) or the tight ones, at several times the
    cost. Robots move straight between the trace's samples (every bend
    point is one), so the holds is exact either way; what the slack costs
    is the zone it hides: points between ``g`` and ``g`` + slack from an
    obstacle are never asked for (docs/baseline.md, "The PHY band").
    """
    first = DEFAULT_STEPS[0]
    return params.robot_radius * (first.slack + first.eps + ROUNDING)


def physical_free_space(trace: Trace) -> shapely.Geometry:
    """Free space without the band of :func:`~covproof.baseline.physical_band` round each obstacle."""
    free = trace.layout.free_space
    if not trace.layout.obstacles:
        return free
    width = physical_band(trace.params)
    band = shapely.union_all([shapely.buffer(ob, width) for ob in trace.layout.obstacles])
    return shapely.difference(free, band)


def check_phy(trace: Trace) -> Verdict:
    """PHY: every point of free space (less the obstacle band) within robot_diameter / 2 of a path.

    Margin (holds): certified slack, m: discs of radius ``D/2 - margin`` still
    cover. Witness (violated): ``point`` and its exact ``distance`` to every
    trajectory segment, beyond ``D/2``.
    """
    radius = trace.params.robot_radius
    region = physical_free_space(trace)
    result = certify_coverage(trace.positions, region, radius)
    pct = 100.0 * result.covered_fraction
    details = coverage_details(result, [])
    if result.verdict == "holds":
        msg = (
            f"every point of free space ({result.free_area:.6g} m², less a {physical_band(trace.params):g} m "
            f"band round obstacles) passed under a footprint of radius {radius:g} m (margin {result.margin:.3g} m)"
        )
        return make_verdict("PHY", "holds", result.margin, None, msg, details)
    if result.verdict == "violated":
        witness, area = violation_witness(result, radius)
        x, y = witness["point"]
        msg = (
            f"{len(result.uncovered)} region(s) never under a footprint, {area:.4g} m² (covered {pct:.4f} %): "
            f"point ({x:.4f}, {y:.4f}) is {witness['distance']:.4f} m from every path, "
            f"beyond the footprint radius {radius:g} m"
        )
        return make_verdict("PHY", "violated", -witness["excess"], witness, msg, details)
    area = sum(r.area for r in result.unresolved)
    witness = {
        "reason": (
            f"{len(result.unresolved)} piece(s) ({area:.3g} m²) are outside the finest inner approximation "
            "but no point in them is farther than the footprint radius from every path"
        ),
        "refine": "pass a finer schedule to covproof.coverage.certify_coverage",
    }
    return make_verdict(
        "PHY",
        "undecided",
        None,
        witness,
        f"physical coverage undecided: {witness['reason']}",
        details,
    )
