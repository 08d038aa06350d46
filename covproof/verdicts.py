"""Verdicts: holds (with margin), violated (with witness) or undecided (with reason)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

VerdictKind = Literal["holds", "violated", "undecided"]

#: Stable property codes, in report order.
CODES: tuple[str, ...] = ("COV", "OVL", "CON", "STK", "COL", "FRM", "PRM")


@dataclass(frozen=True, slots=True)
class Verdict:
    """The result of checking one property.

    Attributes
    ----------
    code
        One of :data:`CODES`.
    verdict
        ``"holds"``, ``"violated"`` or ``"undecided"``.
    margin
        For ``holds``: how far from the bound the worst case stayed (in the
        property's unit); may also be set for the other verdicts.
    witness
        For ``violated``: what anyone can check independently (time, robots,
        point, measured value, bound). For ``undecided``: why, and how to refine.
    message
        One line for people, carrying the numbers involved.
    details
        Extra data for reports (e.g. uncovered regions, coverage over time).
    """

    code: str
    verdict: VerdictKind
    margin: float | None = None
    witness: dict[str, Any] | None = None
    message: str = ""
    details: dict[str, Any] = field(default_factory=dict)

    @property
    def holds(self) -> bool:
        return self.verdict == "holds"

    def to_json(self) -> dict[str, Any]:
        return {
            "code": self.code,
            "verdict": self.verdict,
            "margin": self.margin,
            "witness": self.witness,
            "message": self.message,
        }
