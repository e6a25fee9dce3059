"""Every strategy of one state, and the choice: the kernel behind ``solve`` and ``solve_batch``.

``evaluate_state`` scores the four direction pairs RR, LL, RL, LR (``closest_approach.first_cpa``
at the constant max rates, and at ν ≠ 1 the slower vehicle's best switch to straight flight,
``switching.best_switch``); ``solve_state`` adds the paper's rule (``closest_approach.paper_rule``);
``solve_many`` and ``solve_many_threaded`` run the same per-row code over arrays, so the scalar
and batch answers are bitwise equal. Units are the paper's (R1, 1/ω1max, ω1max, ν = V2/V1).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .closest_approach import (
    _S1,
    _S2,
    NOT_CONVERGING,
    OK,
    TWO_PI,
    first_cpa,
    paper_rule,
    peak_opening_rate,
    propagate,
)
from .switching import MAX_SWITCH_CANDIDATES, best_switch


@njit(cache=True)
def evaluate_state(x, y, theta, omega, nu, t_max, tie_tol, miss, time, status, sw_vehicle, sw_time):
    """Fill the per-strategy outputs (length 4, order RR, LL, RL, LR) for one state.

    (x, y) in R1, θ in rad, ω the turn-rate ratio, ν = V2/V1, ``t_max`` in 1/ω1max; each
    strategy is ``first_cpa`` at rates (σ1, ω σ2). At ν ≠ 1 the slower vehicle may go straight
    at an optimised time (``best_switch``); that member replaces the constant pair when its
    miss is larger by more than ``tie_tol`` (R1). A start with ṙ(0) ≥ 0 (the first row of
    (1)) marks all four NOT_CONVERGING with T = 0 and r_T the initial range.

    Parameters
    ----------
    x, y : float
        Vehicle 2's position in vehicle 1's body frame (x right, y ahead), in R1.
    theta : float
        Relative heading θ, rad (any value; reduced modulo 2π).
    omega : float
        Turn-rate ratio ω = ω2max/ω1max (dimensionless, in units of ω1max).
    nu : float
        Speed ratio ν = V2/V1.
    t_max : float
        Search horizon, in 1/ω1max.
    tie_tol : float
        A switch must beat the constant pair's miss by more than this (R1).
    miss, time, status, sw_vehicle, sw_time : arrays of length 4
        Filled in place: each strategy's r_T (R1), T (1/ω1max; the first ṙ = 0, (2), from
        ṙ(0) < 0, (3)), status code (OK, NOT_CONVERGING, NO_ROOT), the vehicle that goes
        straight (0 none, 1, 2) and when (1/ω1max; 0 without a switch). Nothing is returned.
    """
    th = theta % TWO_PI
    for k in range(4):
        sw_vehicle[k] = 0
        sw_time[k] = 0.0
    # r ṙ(0) is the same for every strategy: ν x sin θ + y (ν cos θ - 1)
    if x * (nu * math.sin(th)) + y * (nu * math.cos(th) - 1.0) >= 0.0:
        for k in range(4):
            miss[k] = math.hypot(x, y)
            time[k] = 0.0
            status[k] = NOT_CONVERGING
        return
    buf = np.empty(MAX_SWITCH_CANDIDATES if nu != 1.0 else 0)
    for k in range(4):
        s1, s2 = _S1[k], omega * _S2[k]
        T, rT, code = first_cpa(x, y, th, s1, s2, nu, t_max)
        miss[k] = rT
        time[k] = T
        status[k] = code
        if code == OK and nu != 1.0:
            vehicle, ts, Ts, rs = best_switch(x, y, th, s1, s2, nu, T, rT + tie_tol, t_max, buf)
            if vehicle != 0:
                miss[k] = rs
                time[k] = Ts
                sw_vehicle[k] = vehicle
                sw_time[k] = ts


@njit(cache=True)
def opening_rates(x, y, theta, omega, nu, time, status, sw_vehicle, sw_time, peak):
    """Fill ``peak`` (length 4) with each strategy's ``peak_opening_rate`` after its closest
    approach (units of V1; NaN where not admissible): at the rates flown then, the switching
    vehicle's 0 after its switch. ``x``, ``y`` (R1), ``theta`` (rad), ``omega``, ``nu``: the
    state, as given to ``evaluate_state``; ``time``, ``status``, ``sw_vehicle``, ``sw_time``:
    what it filled in (1/ω1max, codes, 0/1/2, 1/ω1max). Nothing is returned."""
    th = theta % TWO_PI
    for k in range(4):
        if status[k] != OK:
            peak[k] = math.nan
            continue
        s1, s2 = _S1[k], omega * _S2[k]
        x0, y0, t0, T = x, y, th, time[k]
        if sw_vehicle[k] != 0:
            x0, y0, t0 = propagate(x, y, th, s1, s2, nu, sw_time[k])
            T -= sw_time[k]
            if sw_vehicle[k] == 1:
                s1 = 0.0
            else:
                s2 = 0.0
        peak[k] = peak_opening_rate(x0, y0, t0, s1, s2, nu, T)


@njit(cache=True)
def solve_state(x, y, theta, omega, nu, t_max, tie_tol):
    """Evaluate the four strategies and decide; returns a flat float array of length 28.

    Arguments as in ``evaluate_state``, ``tie_tol`` as in ``paper_rule``. Layout: miss[0:4]
    (R1), time[4:8] (1/ω1max), status[8:12], winner, tie_break, deficit, advantage, then the
    switching vehicle [16:20] (0, 1, 2), switch time [20:24] (1/ω1max) and the peak opening
    rate after the closest approach [24:28] (``opening_rates``, V1).

    ``x``, ``y`` (R1), ``theta`` (rad), ``omega`` (ω2max/ω1max), ``nu`` (V2/V1) and ``t_max``
    (1/ω1max) as in ``evaluate_state``; ``tie_tol`` (R1) as in ``paper_rule`` (the Section VI
    tie-break). Returns the 28 floats above: winner -1 when no strategy is admissible,
    tie_break 1.0 or 0.0, deficit in R1, advantage in 1/ω1max (NaN without a tie).
    """
    flat = np.empty(28)
    miss = flat[0:4]
    time = flat[4:8]
    sw_time = flat[20:24]
    peak = flat[24:28]
    status = np.empty(4, dtype=np.int64)
    sw_vehicle = np.empty(4, dtype=np.int64)
    evaluate_state(x, y, theta, omega, nu, t_max, tie_tol, miss, time, status, sw_vehicle, sw_time)
    opening_rates(x, y, theta, omega, nu, time, status, sw_vehicle, sw_time, peak)
    winner, tie, deficit, advantage = paper_rule(miss, time, status, tie_tol)
    for k in range(4):
        flat[8 + k] = status[k]
        flat[16 + k] = sw_vehicle[k]
    flat[12] = winner
    flat[13] = 1.0 if tie else 0.0
    flat[14] = deficit
    flat[15] = advantage
    return flat


@njit(cache=True)
def _solve_row(i, t_max, inputs, outputs):
    x, y, theta, omega, nu, tie_tol, valid = inputs
    miss, time, status, winner, tie, deficit, advantage, sw_vehicle, sw_time, peak = outputs
    if not valid[i]:
        winner[i] = -1
        return
    evaluate_state(
        x[i], y[i], theta[i], omega[i], nu[i], t_max, tie_tol[i],
        miss[i], time[i], status[i], sw_vehicle[i], sw_time[i],
    )  # fmt: skip
    opening_rates(
        x[i], y[i], theta[i], omega[i], nu[i], time[i], status[i], sw_vehicle[i], sw_time[i],
        peak[i],
    )  # fmt: skip
    winner[i], tie[i], deficit[i], advantage[i] = paper_rule(
        miss[i], time[i], status[i], tie_tol[i]
    )


@njit(cache=True)
def solve_many(t_max, inputs, outputs):
    """Batch form of :func:`solve_state` over flat arrays; rows with ``valid`` False skipped.

    ``inputs`` = (x, y, theta, omega, nu, tie_tol, valid), ``outputs`` = (miss, time, status,
    winner, tie, deficit, advantage, sw_vehicle, sw_time, peak), filled in place.
    ``solve_many_threaded`` is the same with the rows split across threads; both run the same
    per-row code (``_solve_row``), so their results are bitwise identical.

    ``t_max``: the search horizon of every row, in 1/ω1max. ``inputs``: arrays of one length N,
    in the units of ``solve_state`` (x, y and ``tie_tol`` in R1, theta in rad, omega and nu
    dimensionless ratios, valid bool). ``outputs``: miss, time, status, sw_vehicle, sw_time,
    peak of shape (N, 4) (R1, 1/ω1max, status codes, 0/1/2, 1/ω1max, V1) and winner, tie,
    deficit (R1), advantage (1/ω1max) of length N; a skipped row only gets winner -1, its
    other entries are left as they were. Returns nothing.
    """
    for i in range(inputs[0].shape[0]):
        _solve_row(i, t_max, inputs, outputs)


@njit(cache=True, parallel=True)
def solve_many_threaded(t_max, inputs, outputs):
    """:func:`solve_many` with the rows split across numba's threads.

    ``t_max`` (1/ω1max), ``inputs`` and ``outputs`` as in ``solve_many``; the outputs are
    filled in place, bitwise identical to ``solve_many``'s. Returns nothing.
    """
    for i in prange(inputs[0].shape[0]):
        _solve_row(i, t_max, inputs, outputs)
