"""Names of the dispersal curves and the records the dispersal functions return (Section V).

Units are the paper's: positions (x, y) of vehicle 2 in vehicle 1's body frame and misses r_T
in R1 = V1/ω1max, maneuver times in 1/ω1max, θ0 in radians (clockwise), ω = ω2max/ω1max. The
``to_dict`` methods are the JSON contracts of the command line.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidInputError
from .strategies import Strategy


class Curve(StrEnum):
    """A dispersal curve, named by its two strategies (lower case, as on the command line)."""

    RR_LL = "rr-ll"
    RL_LL = "rl-ll"
    RL_RR = "rl-rr"
    LR_LL = "lr-ll"
    LR_RR = "lr-rr"

    @property
    def strategies(self) -> tuple[Strategy, Strategy]:
        """The two strategies that tie on this curve, in the order of the name."""
        a, b = self.value.upper().split("-")
        return Strategy(a), Strategy(b)

    def mirrored(self) -> Curve:
        """Image under the mirror symmetry (x, θ) → (-x, 2π - θ): R and L swap in both names."""
        a, b = self.strategies
        return Curve.from_strategies(a.mirrored(), b.mirrored())

    @classmethod
    def from_strategies(cls, a: Strategy, b: Strategy) -> Curve:
        """The curve on which strategies ``a`` and ``b`` tie (in either order).

        Raises ``KeyError`` for a pair that has no dispersal curve (e.g. RL and LR).
        """
        for c in cls:
            if set(c.strategies) == {a, b}:
                return c
        raise KeyError((a, b))


@dataclass(frozen=True)
class TriplePoint:
    """The point where RR, LL and RL (LR for θ0 > π) give the same miss r_T^tp, (17)-(18).

    ``x``, ``y``: the start, vehicle 2 in vehicle 1's body frame, in R1; ``miss`` r_T^tp in R1;
    ``times`` the three maneuver times in 1/ω1max (T_RL = θ0/(1 + ω), the first of (10));
    ``theta`` θ0 in rad and ``omega`` ω as requested; ``residual`` the largest difference, in
    R1, between the direct method's miss and ``miss`` over the three strategies.
    """

    theta: float
    omega: float
    x: float
    y: float
    miss: float
    times: Mapping[Strategy, float]
    residual: float  # max |direct miss - miss| over the three strategies

    def to_dict(self) -> dict[str, Any]:
        """The JSON contract of ``pairadvisor triple --json``."""
        return {
            "x": self.x,
            "y": self.y,
            "miss": self.miss,
            "times": {s.value: t for s, t in self.times.items()},
            "theta": self.theta,
            "omega": self.omega,
            "residual": self.residual,
        }


@dataclass(frozen=True)
class DispersalPoint:
    """One point of a dispersal curve: the start (x, y) from which both strategies reach r_T.

    ``x``, ``y`` and ``miss`` in R1, ``times`` (the two strategies') in 1/ω1max, ``theta`` in
    rad; ``residual`` the largest |direct miss - miss| of the two strategies, in R1.
    """

    curve: Curve
    theta: float
    omega: float
    miss: float
    x: float
    y: float
    times: Mapping[Strategy, float]
    residual: float

    def to_dict(self) -> dict[str, Any]:
        """The JSON contract of ``pairadvisor dispersal --miss R --json``."""
        return {
            "curve": self.curve.value,
            "miss": self.miss,
            "x": self.x,
            "y": self.y,
            "times": {s.value: t for s, t in self.times.items()},
            "residual": self.residual,
        }


@dataclass(frozen=True)
class DispersalCurve:
    """A whole dispersal curve as arrays ordered by increasing miss r_T.

    The fields are those of ``DispersalPoint`` as arrays (same units); ``triple`` is the triple
    point the curve starts or ends at (None head-on).
    """

    curve: Curve
    theta: float
    omega: float
    miss: NDArray[np.float64]
    x: NDArray[np.float64]
    y: NDArray[np.float64]
    times: Mapping[Strategy, NDArray[np.float64]]
    residual: NDArray[np.float64]
    triple: TriplePoint | None = field(default=None)

    def __len__(self) -> int:
        return int(self.miss.size)

    def points(self) -> Iterator[DispersalPoint]:
        """The samples one by one, in order of increasing miss."""
        for i in range(len(self)):
            yield DispersalPoint(
                curve=self.curve,
                theta=self.theta,
                omega=self.omega,
                miss=float(self.miss[i]),
                x=float(self.x[i]),
                y=float(self.y[i]),
                times={s: float(t[i]) for s, t in self.times.items()},
                residual=float(self.residual[i]),
            )

    def to_dict(self) -> dict[str, Any]:
        """The JSON contract of ``pairadvisor dispersal --json`` without ``--miss``."""
        return {
            "curve": self.curve.value,
            "theta": self.theta,
            "omega": self.omega,
            "points": [p.to_dict() for p in self.points()],
        }


def canonical_curve(curve: Curve, mirrored: bool) -> Curve:
    """The curve's name in the canonical half 0 < θ0 ≤ π; refuses curves of the other half.

    ``mirrored``: θ0 is in (π, 2π) and is handled by the mirror symmetry (x, θ) → (-x, 2π - θ).
    """
    valid = (
        (Curve.RR_LL, Curve.LR_RR, Curve.LR_LL)
        if mirrored
        else (Curve.RR_LL, Curve.RL_LL, Curve.RL_RR)
    )
    if curve not in valid:
        half = "(pi, 2 pi)" if mirrored else "(0, pi)"
        raise InvalidInputError(
            f"curve {curve.value} does not exist for theta in {half}: the curves there are "
            + ", ".join(c.value for c in valid)
        )
    return curve.mirrored() if mirrored else curve


def parse_curve(curve: Curve | str) -> Curve:
    """The ``Curve`` named by ``curve`` (any case); ``InvalidInputError`` for other names."""
    try:
        return Curve(str(curve).lower())
    except ValueError:
        names = ", ".join(c.value for c in Curve)
        raise InvalidInputError(f"unknown curve {curve!r}: expected one of {names}") from None
