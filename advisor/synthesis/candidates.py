"""One strategy's outcome, and the unequal-speed family's switch to straight flight.

Non-dimensional, as in the paper: misses in R1 = V1/ω1max, times in 1/ω1max.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

#: A candidate whose range opens at its closest approach by less than this (units of V1)
#: before closing again is flagged ``fragile``.
FRAGILE_RDOT = 1e-6


@dataclass(frozen=True, slots=True)
class SwitchToStraight:
    """A member of the unequal-speed family: ``vehicle`` (1 or 2, the slower one) stops its
    max-rate turn and flies straight from ``time`` (1/ω1max after the start) to the closest
    approach."""

    vehicle: int
    time: float

    def to_dict(self) -> dict[str, Any]:
        """``{"vehicle": 1|2, "time": t}``, the JSON contract."""
        return {"vehicle": self.vehicle, "time": self.time}


@dataclass(frozen=True, slots=True)
class Candidate:
    """One strategy's outcome: miss distance r_T and maneuver time T (non-dimensional), and
    the slower vehicle's switch to straight flight when that member of the family is better
    (``None``: both turn at their maximum rate to the end; always at ν = 1). ``fragile``: the
    closest approach is a near-tangency (``closest_approach.peak_opening_rate`` below
    ``FRAGILE_RDOT``): the range opens there by less than a hair and then closes again, so a
    perturbation of the state that small moves the closest approach to a later, different one
    (``None`` where not evaluated)."""

    miss: float
    time: float
    switch: SwitchToStraight | None = None
    fragile: bool | None = None

    def to_dict(self) -> dict[str, Any]:
        """``{"miss", "time", "switch", "fragile"}``, the JSON contract of one candidate."""
        return {
            "miss": self.miss,
            "time": self.time,
            "switch": None if self.switch is None else self.switch.to_dict(),
            "fragile": self.fragile,
        }


def switch_of(vehicle: float, time: float) -> SwitchToStraight | None:
    """The kernel's switch columns as a ``SwitchToStraight`` (``None`` for vehicle 0).

    ``vehicle``: 0 (no switch), 1 or 2, as the kernel's float; ``time``: when it goes straight,
    in 1/ω1max."""
    return None if vehicle == 0 else SwitchToStraight(int(vehicle), float(time))


# The batch form lives in ``batch``; re-exported so that ``optimal`` stays the one entry point.
