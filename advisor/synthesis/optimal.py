"""The optimal strategy for an encounter state, with the paper's maneuver-time tie-break.

``solve`` evaluates the four constant strategies RR, LL, RL, LR exactly (closed-form arcs and a
certified first-root search, ``closest_approach``), keeps the largest miss distance r_T and,
among the strategies within ``tie_tol`` of it, the shortest maneuver time T (Section VI).
Each strategy's maneuver ends at its first closest approach, (2), and is admissible only from a
closing start, (3). ``solve_batch`` is the same over arrays and is bitwise equal to it element
by element (both run ``closest_approach.evaluate_state`` and ``paper_rule``).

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
from numpy.typing import ArrayLike, NDArray

from ..errors import DivergingStartError, InvalidInputError, NoClosestApproachError
from . import closest_approach
from .domain import (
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

#: Default tie tolerance on the miss distance: numerical noise (the kernel resolves r_T to
#: about 1e-15 and the dispersal continuation to about 1e-12), so the tie-break applies on the
#: dispersal curves and nowhere else. The physical layer sets a practical one.
DEFAULT_TIE_TOL = 1e-9

#: Batches this large use all cores by default (``solve_batch(threads=...)``).
THREADED_MIN = 4096


@dataclass(frozen=True, slots=True)
class Candidate:
    """One strategy's outcome: miss distance r_T and maneuver time T (non-dimensional)."""

    miss: float
    time: float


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

    def to_dict(self) -> dict[str, Any]:
        """The JSON contract of ``pairadvisor solve --json``."""
        return {
            "strategy": self.strategy.value,
            "miss": self.miss,
            "time": self.time,
            "tie_break": self.tie_break,
            "miss_deficit": self.miss_deficit,
            "time_advantage": self.time_advantage,
            "candidates": {
                s.value: (None if c is None else {"miss": c.miss, "time": c.time})
                for s, c in self.candidates.items()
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


def _check_scalar(
    x: float, y: float, theta: float, omega: float, tie_tol: float, nu: float
) -> None:
    for name, value in (
        ("x", x),
        ("y", y),
        ("theta", theta),
        ("omega", omega),
        ("speed_ratio", nu),
    ):
        if not math.isfinite(value):
            raise InvalidInputError(f"{name} must be a finite number, got {value!r}")
    if not SPEED_RATIO_MIN <= nu <= SPEED_RATIO_MAX:
        raise InvalidInputError(SPEED_RATIO_MESSAGE.format(nu=nu))
    if not OMEGA_MIN <= omega <= OMEGA_MAX:
        raise InvalidInputError(
            f"omega must be in [{OMEGA_MIN:g}, {OMEGA_MAX:g}] (ratio of maximum turn rates), "
            f"got {omega!r}"
        )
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
    flat = closest_approach.solve_state(x, y, theta, omega, nu, T_MAX, tie_tol)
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
            Candidate(float(flat[k]), float(flat[4 + k]))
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
    )


@dataclass(frozen=True, slots=True)
class BatchCandidate:
    """One strategy over a batch: miss r_T (R1) and time T (1/ω1max), NaN where the strategy is
    not admissible or the row is invalid."""

    miss: NDArray[np.float64]
    time: NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class BatchSolution:
    """``solve`` over arrays. Every field has the broadcast shape of the inputs.

    ``strategy`` holds "RR", "LL", "RL", "LR" (or "" where ``error`` is non-zero) and ``code``
    the matching index 0..3 (or -1). ``error`` is 0 where solved, otherwise one of the
    ``E_*`` codes, explained by ``ERROR_MESSAGES``.
    """

    strategy: NDArray[np.str_]
    code: NDArray[np.int8]
    miss: NDArray[np.float64]
    time: NDArray[np.float64]
    tie_break: NDArray[np.bool_]
    miss_deficit: NDArray[np.float64]
    time_advantage: NDArray[np.float64]
    candidates: Mapping[Strategy, BatchCandidate]
    error: NDArray[np.int8]

    def row(self, index: int | tuple[int, ...]) -> dict[str, Any]:
        """One element in the JSON schema of ``solve`` (with an ``error`` field if unsolved).

        ``index`` is a flat index or a tuple into the broadcast shape.
        """
        err = int(self.error[index])
        if err != E_OK:
            return {
                "strategy": None,
                "miss": None,
                "time": None,
                "tie_break": None,
                "candidates": None,
                "error": ERROR_MESSAGES[err],
            }
        tie = bool(self.tie_break[index])
        cands: dict[str, Any] = {}
        for s, c in self.candidates.items():
            m = float(c.miss[index])
            cands[s.value] = None if math.isnan(m) else {"miss": m, "time": float(c.time[index])}
        return {
            "strategy": str(self.strategy[index]),
            "miss": float(self.miss[index]),
            "time": float(self.time[index]),
            "tie_break": tie,
            "miss_deficit": float(self.miss_deficit[index]),
            "time_advantage": float(self.time_advantage[index]) if tie else None,
            "candidates": cands,
        }


_STRATEGY_NAMES = np.array([s.value for s in STRATEGIES] + [""])


def _flat_columns(*arrays: ArrayLike) -> tuple[tuple[NDArray[np.float64], ...], tuple[int, ...]]:
    """Broadcast the inputs, return them as flat contiguous float64 copies and the shape."""
    broadcast = np.broadcast_arrays(*(np.asarray(v, dtype=np.float64) for v in arrays))
    shape = broadcast[0].shape
    return tuple(np.array(a, dtype=np.float64).ravel() for a in broadcast), shape


def _input_errors(xf, yf, thf, wf, tf, nf) -> NDArray[np.int8]:
    """The ``E_*`` code of every row's input (0 where valid); later checks take precedence."""
    error = np.zeros(xf.size, dtype=np.int8)
    with np.errstate(invalid="ignore", over="ignore"):
        finite = (
            np.isfinite(xf) & np.isfinite(yf) & np.isfinite(thf) & np.isfinite(wf) & np.isfinite(nf)
        )
        r = np.hypot(xf, yf)
        error[~((tf >= 0.0) & np.isfinite(tf))] = E_TIE_TOL
        error[r > RANGE_MAX] = E_RANGE
        error[~((nf >= SPEED_RATIO_MIN) & (nf <= SPEED_RATIO_MAX))] = E_SPEED_RATIO
        error[r == 0.0] = E_ZERO_RANGE
        error[~((wf >= OMEGA_MIN) & (wf <= OMEGA_MAX))] = E_OMEGA
        error[~finite] = E_NONFINITE
    return error


def _run_kernel(columns, valid: NDArray[np.bool_], threaded: bool) -> tuple[NDArray, ...]:
    """``closest_approach.solve_many`` (or its threaded twin) on the valid rows.

    Returns (miss, time, status, winner, tie, deficit, advantage), per row and per strategy.
    """
    xf, yf, thf, wf, tf, nf = columns
    n = xf.size
    miss = np.full((n, 4), np.nan)
    time = np.full((n, 4), np.nan)
    status = np.full((n, 4), -1, dtype=np.int64)
    winner = np.full(n, -1, dtype=np.int64)
    tie = np.zeros(n, dtype=np.bool_)
    deficit = np.full(n, np.nan)
    advantage = np.full(n, np.nan)
    kernel = closest_approach.solve_many_threaded if threaded else closest_approach.solve_many
    kernel(
        T_MAX,
        (xf, yf, thf, wf, nf, tf, valid),
        (miss, time, status, winner, tie, deficit, advantage),
    )
    return miss, time, status, winner, tie, deficit, advantage


def solve_batch(
    x: ArrayLike,
    y: ArrayLike,
    theta: ArrayLike,
    omega: ArrayLike,
    *,
    tie_tol: ArrayLike = DEFAULT_TIE_TOL,
    speed_ratio: ArrayLike = 1.0,
    threads: bool | None = None,
) -> BatchSolution:
    """``solve`` over broadcastable arrays; invalid rows are flagged in ``error``, not raised.

    Parameters
    ----------
    x, y, theta, omega, tie_tol, speed_ratio : array_like
        As in ``solve`` (R1, R1, rad, ω, R1, ν), broadcast against each other.
    threads : bool, optional
        Split the rows across numba's threads (all cores). Default: only for batches of at
        least ``THREADED_MIN`` states, where it pays for starting the threads. Results are
        bitwise the same either way.

    Returns
    -------
    BatchSolution
        Every field in the broadcast shape; element by element bitwise equal to ``solve``
        where ``error`` is 0 (``E_OK``), otherwise the ``E_*`` code of the reason.
    """
    columns, shape = _flat_columns(x, y, theta, omega, tie_tol, speed_ratio)
    n = columns[0].size
    error = _input_errors(*columns)
    valid = error == E_OK
    threaded = n >= THREADED_MIN if threads is None else threads
    miss, time, status, winner, tie, deficit, advantage = _run_kernel(columns, valid, threaded)
    diverging = valid & np.all(status == closest_approach.NOT_CONVERGING, axis=1)
    error[diverging] = E_DIVERGING
    error[valid & ~diverging & (winner < 0)] = E_NO_ROOT
    solved = error == E_OK
    admissible = status == closest_approach.OK
    miss[~admissible] = np.nan
    time[~admissible] = np.nan
    code = np.where(solved, winner, -1)
    safe = np.where(solved, winner, 0)
    rows = np.arange(n)
    chosen_miss = np.where(solved, miss[rows, safe], np.nan)
    chosen_time = np.where(solved, time[rows, safe], np.nan)
    tie &= solved
    return BatchSolution(
        strategy=_STRATEGY_NAMES[code].reshape(shape),
        code=code.astype(np.int8).reshape(shape),
        miss=chosen_miss.reshape(shape),
        time=chosen_time.reshape(shape),
        tie_break=tie.reshape(shape),
        miss_deficit=np.where(solved, deficit, np.nan).reshape(shape),
        time_advantage=np.where(tie, advantage, np.nan).reshape(shape),
        candidates={
            s: BatchCandidate(miss[:, k].reshape(shape), time[:, k].reshape(shape))
            for k, s in enumerate(STRATEGIES)
        },
        error=error.reshape(shape),
    )
