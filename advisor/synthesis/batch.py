"""``solve`` over arrays: the batch form, flagging invalid rows instead of raising.

Bitwise equal to ``optimal.solve`` element by element (both run ``evaluation.evaluate_state``
and ``closest_approach.paper_rule``). Units as in ``optimal``: R1, 1/ω1max, radians, ω, ν.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import closest_approach, evaluation
from .candidates import FRAGILE_RDOT, Candidate, switch_of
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
    SPEED_RATIO_MIN,
    T_MAX,
)
from .strategies import STRATEGIES, Strategy

#: Batches this large use all cores by default (``solve_batch(threads=...)``).
THREADED_MIN = 4096


@dataclass(frozen=True, slots=True)
class BatchCandidate:
    """One strategy over a batch: miss r_T (R1) and time T (1/ω1max), NaN where the strategy is
    not admissible or the row is invalid; ``switch_vehicle`` 0 (no switch), 1 or 2 and
    ``switch_time`` (1/ω1max, NaN without a switch) as in ``Candidate.switch``; ``fragile``
    as ``Candidate.fragile`` (False where not admissible)."""

    miss: NDArray[np.float64]
    time: NDArray[np.float64]
    switch_vehicle: NDArray[np.int8]
    switch_time: NDArray[np.float64]
    fragile: NDArray[np.bool_]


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
    switch_vehicle: NDArray[np.int8]
    switch_time: NDArray[np.float64]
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
                "switch": None,
                "tie_break": None,
                "candidates": None,
                "error": ERROR_MESSAGES[err],
            }
        tie = bool(self.tie_break[index])
        cands: dict[str, Any] = {}
        for s, c in self.candidates.items():
            m = float(c.miss[index])
            sw = switch_of(c.switch_vehicle[index], c.switch_time[index])
            cands[s.value] = (
                None
                if math.isnan(m)
                else Candidate(m, float(c.time[index]), sw, bool(c.fragile[index])).to_dict()
            )
        sw = switch_of(self.switch_vehicle[index], self.switch_time[index])
        return {
            "strategy": str(self.strategy[index]),
            "miss": float(self.miss[index]),
            "time": float(self.time[index]),
            "switch": None if sw is None else sw.to_dict(),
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
    """``evaluation.solve_many`` (or its threaded twin) on the valid rows.

    Returns (miss, time, status, winner, tie, deficit, advantage, sw_vehicle, sw_time, peak),
    per row and per strategy.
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
    sw_vehicle = np.zeros((n, 4), dtype=np.int64)
    sw_time = np.full((n, 4), np.nan)
    peak = np.full((n, 4), np.nan)
    kernel = evaluation.solve_many_threaded if threaded else evaluation.solve_many
    kernel(
        T_MAX,
        (xf, yf, thf, wf, nf, tf, valid),
        (miss, time, status, winner, tie, deficit, advantage, sw_vehicle, sw_time, peak),
    )
    return miss, time, status, winner, tie, deficit, advantage, sw_vehicle, sw_time, peak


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
    miss, time, status, winner, tie, deficit, advantage, sw_vehicle, sw_time, peak = _run_kernel(
        columns, valid, threaded
    )
    fragile = peak < FRAGILE_RDOT  # False where NaN (not admissible)
    diverging = valid & np.all(status == closest_approach.NOT_CONVERGING, axis=1)
    error[diverging] = E_DIVERGING
    error[valid & ~diverging & (winner < 0)] = E_NO_ROOT
    solved = error == E_OK
    admissible = status == closest_approach.OK
    miss[~admissible] = np.nan
    time[~admissible] = np.nan
    sw_vehicle[~admissible] = 0
    sw_time[sw_vehicle == 0] = np.nan
    code = np.where(solved, winner, -1)
    safe = np.where(solved, winner, 0)
    rows = np.arange(n)
    chosen_miss = np.where(solved, miss[rows, safe], np.nan)
    chosen_time = np.where(solved, time[rows, safe], np.nan)
    chosen_sw = np.where(solved, sw_vehicle[rows, safe], 0)
    chosen_ts = np.where(chosen_sw != 0, sw_time[rows, safe], np.nan)
    tie &= solved
    return BatchSolution(
        strategy=_STRATEGY_NAMES[code].reshape(shape),
        code=code.astype(np.int8).reshape(shape),
        miss=chosen_miss.reshape(shape),
        time=chosen_time.reshape(shape),
        switch_vehicle=chosen_sw.astype(np.int8).reshape(shape),
        switch_time=chosen_ts.reshape(shape),
        tie_break=tie.reshape(shape),
        miss_deficit=np.where(solved, deficit, np.nan).reshape(shape),
        time_advantage=np.where(tie, advantage, np.nan).reshape(shape),
        candidates={
            s: BatchCandidate(
                miss[:, k].reshape(shape),
                time[:, k].reshape(shape),
                sw_vehicle[:, k].astype(np.int8).reshape(shape),
                sw_time[:, k].reshape(shape),
                fragile[:, k].reshape(shape),
            )
            for k, s in enumerate(STRATEGIES)
        },
        error=error.reshape(shape),
    )
