"""The optimal strategy for an encounter state, with the paper's maneuver-time tie-break.

``solve`` evaluates the four constant strategies RR, LL, RL, LR exactly (closed-form arcs and a
certified first-root search, ``closest_approach``), keeps the largest miss distance r_T and,
among the strategies within ``tie_tol`` of it, the shortest maneuver time T (Section VI).
Each strategy's maneuver ends at its first closest approach, (2), and is admissible only from a
closing start, (3). ``solve_batch`` is the same over arrays and is bitwise equal to it element
by element (both run ``evaluation.evaluate_state`` and ``paper_rule``).

States are non-dimensional, as in the paper: (x, y) is vehicle 2's position in vehicle 1's body
frame in units of R1 = V1/ω1max, θ the relative heading (radians, clockwise), ω = ω2max/ω1max;
times are in units of 1/ω1max. The speed ratio ν = V2/V1 extends the paper's ν = 1.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import DivergingStartError, InvalidInputError, NoClosestApproachError
from . import closest_approach, evaluation
from .batch import THREADED_MIN, BatchCandidate, BatchSolution, solve_batch
from .candidates import FRAGILE_RDOT, Candidate, SwitchToStraight, switch_of
from .domain import (
    DEFAULT_TIE_TOL,
    E_DIVERGING,
    E_NO_ROOT,
    E_NONFINITE,
    E_OK,
    E_OMEGA,
    E_RANGE,
    E_SPEED_RATIO,
    E_TIE_TOL,
    E_ZERO_RANGE,
    ERROR_MESSAGES,
    OMEGA_MAX,
    OMEGA_MIN,
    RANGE_MAX,
    SPEED_RATIO_MAX,
    SPEED_RATIO_MESSAGE,
    SPEED_RATIO_MIN,
    T_MAX,
)
from .strategies import STRATEGIES, Strategy


@dataclass(frozen=True, slots=True)
class Solution:
    """The optimal strategy for one state, and what every strategy would have given.

    ``tie_break`` is True when two or more strategies were within ``tie_tol`` of the best miss,
    so the maneuver time decided. ``miss_deficit`` is the best miss minus the chosen one (≥ 0,
    at most ``tie_tol``); ``time_advantage`` is how much sooner the chosen strategy ends than
    the next tied one (None without a tie). Misses are in R1, times in 1/ω1max; ``candidates``
    holds None for a strategy that found no closest approach; ``x`` ... ``speed_ratio`` echo the
    state solved (θ as given, not reduced mod 2π).
    """

    strategy: Strategy
    miss: float
    time: float
    tie_break: bool
    miss_deficit: float
    time_advantage: float | None
    candidates: Mapping[Strategy, Candidate | None]
    x: float
    y: float
    theta: float
    omega: float
    tie_tol: float
    speed_ratio: float = 1.0
    switch: SwitchToStraight | None = None

    def to_dict(self) -> dict[str, Any]:
        """The JSON contract of ``pairadvisor solve --json``."""
        return {
            "strategy": self.strategy.value,
            "miss": self.miss,
            "time": self.time,
            "switch": None if self.switch is None else self.switch.to_dict(),
            "tie_break": self.tie_break,
            "miss_deficit": self.miss_deficit,
            "time_advantage": self.time_advantage,
            "candidates": {
                s.value: (None if c is None else c.to_dict()) for s, c in self.candidates.items()
            },
            "state": {
                "x": self.x,
                "y": self.y,
                "theta": self.theta,
                "omega": self.omega,
                "speed_ratio": self.speed_ratio,
            },
            "tie_tol": self.tie_tol,
        }


def check_heading_and_ratios(theta: float, omega: float, nu: float) -> None:
    """Raise ``InvalidInputError`` unless ``theta`` (rad) is finite, ``omega`` (ω) in
    [``OMEGA_MIN``, ``OMEGA_MAX``] and ``nu`` (ν) in [``SPEED_RATIO_MIN``, ``SPEED_RATIO_MAX``]:
    the checks ``solve`` and the unequal-speed diagram share."""
    for name, value in (("theta", theta), ("omega", omega), ("speed_ratio", nu)):
        if not math.isfinite(value):
            raise InvalidInputError(f"{name} must be a finite number, got {value!r}")
    if not SPEED_RATIO_MIN <= nu <= SPEED_RATIO_MAX:
        raise InvalidInputError(SPEED_RATIO_MESSAGE.format(nu=nu))
    if not OMEGA_MIN <= omega <= OMEGA_MAX:
        raise InvalidInputError(
            f"omega must be in [{OMEGA_MIN:g}, {OMEGA_MAX:g}] (ratio of maximum turn rates), "
            f"got {omega!r}"
        )


def _check_scalar(
    x: float, y: float, theta: float, omega: float, tie_tol: float, nu: float
) -> None:
    for name, value in (("x", x), ("y", y)):
        if not math.isfinite(value):
            raise InvalidInputError(f"{name} must be a finite number, got {value!r}")
    check_heading_and_ratios(theta, omega, nu)
    r = math.hypot(x, y)
    if r == 0.0:
        raise InvalidInputError("r = 0: the two vehicles are at the same point")
    if r > RANGE_MAX:
        raise InvalidInputError(f"range {r:g} exceeds {RANGE_MAX:g} turn radii")
    if not (math.isfinite(tie_tol) and tie_tol >= 0.0):
        raise InvalidInputError(f"tie tolerance must be finite and >= 0, got {tie_tol!r}")


def solve(
    x: float,
    y: float,
    theta: float,
    omega: float,
    *,
    tie_tol: float = DEFAULT_TIE_TOL,
    speed_ratio: float = 1.0,
) -> Solution:
    """Optimal constant-turn strategy for the non-dimensional state (x, y, θ, ω).

    ``speed_ratio`` ν = V2/V1 extends the paper's equal-speed model: vehicle 2 flies at ν in
    units of vehicle 1's speed (the dispersal curves of ``dispersal`` hold for ν = 1 only).

    Parameters
    ----------
    x, y : float
        Vehicle 2's position in vehicle 1's body frame (x right, y ahead), in R1; the range
        must be in (0, ``RANGE_MAX``].
    theta : float
        Relative heading θ0, rad, clockwise (any value; taken mod 2π).
    omega : float
        Turn-rate ratio ω = ω2max/ω1max, in [``OMEGA_MIN``, ``OMEGA_MAX``].
    tie_tol : float
        Misses within this of the best (in R1) tie, and then the shortest time wins.
    speed_ratio : float
        ν = V2/V1, in [``SPEED_RATIO_MIN``, ``SPEED_RATIO_MAX``].

    Returns
    -------
    Solution
        The chosen strategy, its miss r_T (R1) and maneuver time T (1/ω1max), and every
        strategy's outcome.

    Raises
    ------
    InvalidInputError
        NaN, infinite or out-of-range input.
    DivergingStartError
        ṙ(0) ≥ 0 (condition (3): no maneuver starts there).
    NoClosestApproachError
        No strategy reaches a closest approach within ``T_MAX``.
    """
    x, y, theta, omega, tie_tol, nu = (float(v) for v in (x, y, theta, omega, tie_tol, speed_ratio))
    _check_scalar(x, y, theta, omega, tie_tol, nu)
    flat = evaluation.solve_state(x, y, theta, omega, nu, T_MAX, tie_tol)
    status = flat[8:12]
    if np.all(status == closest_approach.NOT_CONVERGING):
        th = theta % (2.0 * math.pi)
        rdot = (x * nu * math.sin(th) + y * (nu * math.cos(th) - 1.0)) / math.hypot(x, y)
        raise DivergingStartError(
            f"diverging start: range rate at t = 0 is {rdot:+.6g} >= 0 "
            "(the pair is not closing, no maneuver is needed)"
        )
    winner = int(flat[12])
    if winner < 0:
        raise NoClosestApproachError("no closest approach found within the search horizon")
    candidates = {
        s: (
            Candidate(
                float(flat[k]),
                float(flat[4 + k]),
                switch_of(flat[16 + k], flat[20 + k]),
                bool(flat[24 + k] < FRAGILE_RDOT),
            )
            if status[k] == closest_approach.OK
            else None
        )
        for k, s in enumerate(STRATEGIES)
    }
    tie = bool(flat[13])
    return Solution(
        strategy=STRATEGIES[winner],
        miss=float(flat[winner]),
        time=float(flat[4 + winner]),
        tie_break=tie,
        miss_deficit=float(flat[14]),
        time_advantage=float(flat[15]) if tie else None,
        candidates=candidates,
        x=x,
        y=y,
        theta=theta,
        omega=omega,
        tie_tol=tie_tol,
        speed_ratio=nu,
        switch=candidates[STRATEGIES[winner]].switch,
    )


#: ``optimal`` is the synthesis's entry point: the domain's names and the batch form too.
__all__ = [
    "DEFAULT_TIE_TOL",
    "ERROR_MESSAGES",
    "E_DIVERGING",
    "E_NONFINITE",
    "E_NO_ROOT",
    "E_OK",
    "E_OMEGA",
    "E_RANGE",
    "E_SPEED_RATIO",
    "E_TIE_TOL",
    "E_ZERO_RANGE",
    "OMEGA_MAX",
    "OMEGA_MIN",
    "RANGE_MAX",
    "SPEED_RATIO_MAX",
    "SPEED_RATIO_MESSAGE",
    "SPEED_RATIO_MIN",
    "THREADED_MIN",
    "T_MAX",
    "BatchCandidate",
    "BatchSolution",
    "Candidate",
    "Solution",
    "SwitchToStraight",
    "check_heading_and_ratios",
    "solve",
    "solve_batch",
]
