"""The regions of a synthesis diagram at any speed ratio ν: the grid solved, its classes with
the slower vehicle's switch to straight flight, the zero range-rate line of ν, input checks.
Used by ``diagram``; units are the paper's (R1, 1/ω1max, rad), ν = V2/V1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .optimal import check_heading_and_ratios, solve_batch
from .strategies import STRATEGIES

FloatArray = NDArray[np.float64]

#: ``SynthesisDiagram.classes``: strategy code k (0 RR, 1 LL, 2 RL, 3 LR) plus this where the
#: chosen maneuver has the slower vehicle switch to straight flight (4 RR ... 7 LR with switch).
SWITCH_CLASS = 4


def class_label(cls: int, switch_vehicle: int = 0) -> str:
    """Legend text of a ``SynthesisDiagram.classes`` value: "RR", ..., "RR, then vehicle 2
    straight" (``switch_vehicle``: which vehicle switches, 0 if unknown), "diverging" for -1."""
    if cls < 0:
        return "diverging"
    name = STRATEGIES[cls % SWITCH_CLASS].value
    if cls < SWITCH_CLASS:
        return name
    who = f"vehicle {switch_vehicle}" if switch_vehicle else "the slower vehicle"
    return f"{name}, then {who} straight"


def check_unequal_speed(theta: float, omega: float, nu: float) -> None:
    """Check ``theta`` (rad), ``omega`` (ω) and ``nu`` (ν) for a diagram at ν ≠ 1 (at ν = 1
    the dispersal curve checks), as ``solve`` does; raises ``InvalidInputError``."""
    check_heading_and_ratios(theta, omega, nu)


def zero_range_rate_bearing(theta: float, speed_ratio: float = 1.0) -> float:
    """Bearing φ (rad, clockwise from +y, in [0, π)) of the line ṙ(0) = 0 through the origin
    for ``theta`` (θ0, rad) and ``speed_ratio`` (ν).

    ṙ = ν cos(θ0 - φ) - cos φ vanishes where tan φ = (1 - ν cos θ0)/(ν sin θ0); at ν = 1 that
    is φ = θ0/2 (Property 1), returned as exactly ``(θ0 mod 2π)/2``.
    """
    th = theta % (2 * math.pi)
    if speed_ratio == 1.0:
        return 0.5 * th
    return math.atan2(1.0 - speed_ratio * math.cos(th), speed_ratio * math.sin(th)) % math.pi


@dataclass(frozen=True)
class GridSolution:
    """The fields of ``solve_batch`` a diagram keeps, on the grid."""

    code: NDArray[np.int8]
    miss: FloatArray
    tie_break: NDArray[np.bool_]
    switch_vehicle: NDArray[np.int8]
    switch_time: FloatArray


def solve_grid(X: FloatArray, Y: FloatArray, theta: float, omega: float, nu: float):
    """``solve_batch`` over the grid ``X``, ``Y`` (R1) at ``theta`` (θ0, rad), ``omega`` (ω) and
    ``nu`` (ν), element by element the same, with the cells in a fixed
    shuffled order: numba splits the rows into one contiguous block per thread, and a grid
    in row order puts the (cheap) diverging half-plane in one thread's block and the closing
    half in another's. Returns the ``GridSolution``, shaped like ``X``."""
    order = np.random.default_rng(0).permutation(X.size)
    sol = solve_batch(X.ravel()[order], Y.ravel()[order], theta, omega, speed_ratio=nu)
    back = np.empty_like(order)
    back[order] = np.arange(order.size)

    def grid(a: NDArray) -> NDArray:
        return a[back].reshape(X.shape)

    return GridSolution(
        code=grid(sol.code),
        miss=grid(sol.miss),
        tie_break=grid(sol.tie_break),
        switch_vehicle=grid(sol.switch_vehicle),
        switch_time=grid(sol.switch_time),
    )
