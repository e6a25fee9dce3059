"""Synthesis-of-optimal-control diagram data (the paper's Figures 2-4, 6, 7) as plain arrays.

For given θ0 and ω: the optimal strategy over a grid of initial positions, the zero range-rate
line (Property 1), the dispersal curves and the triple point (Section V), and the optimal
trajectories that start at a reference RR-LL dispersal point and at the triple point, with the
terminal zero range-rate lines (16) on which the RR and LL trajectories end. A plotting or
logging layer draws these; nothing here draws or logs.

At a speed ratio ν = V2/V1 ≠ 1 the regions come from the unequal-speed synthesis (the slower
vehicle may stop its max-rate turn and fly straight: ``switch``), the zero range-rate line is
that of ν, and the dispersal curves, the triple point and the trajectories from them are
omitted: they are the paper's equal-speed theory (``note`` says so).

Trajectories are in vehicle 1's body frame, as in the paper's figures: the path of vehicle 2
relative to vehicle 1, which starts at the initial position and ends at the closest approach.
Units are the paper's: lengths in R1 = V1/ω1max, times in 1/ω1max, angles in radians.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidInputError
from .dispersal import (
    Curve,
    DispersalCurve,
    DispersalPoint,
    TriplePoint,
    dispersal_curve,
    dispersal_point,
)
from .kinematics import relative_state
from .regions import (
    SWITCH_CLASS,
    check_unequal_speed,
    class_label,
    solve_grid,
    zero_range_rate_bearing,
)
from .strategies import Strategy

FloatArray = NDArray[np.float64]

#: Default half-width (R1) at ν ≠ 1, where no triple point sets it: this many of the larger of
#: the two turn radii (R1 and R2 = ν/ω in R1), within [2, 20] radii.
UNEQUAL_SPEED_EXTENT_RADII = 4.0
#: ``SynthesisDiagram.note`` at ν ≠ 1.
EQUAL_SPEED_ONLY_NOTE = (
    "speed ratio nu = {nu:.4g} != 1: dispersal curves, triple point and the trajectories from "
    "them are omitted (they are the paper's equal-speed theory); the regions and the zero "
    "range-rate line are those of nu"
)


@dataclass(frozen=True)
class Trajectory:
    """A relative path in vehicle 1's body frame for one strategy, from t = 0 to T.

    ``t`` in 1/ω1max (200 samples), ``x``, ``y`` in R1; ``miss`` the final range (R1) and
    ``time`` the maneuver time T (1/ω1max).
    """

    strategy: Strategy
    label: str
    t: FloatArray
    x: FloatArray
    y: FloatArray
    miss: float
    time: float


@dataclass(frozen=True)
class Line:
    """A line through the origin at bearing ``phi`` (rad, clockwise from +y), across the grid.

    ``x``, ``y``: its two end points, in R1, at √2 times the grid's half-width from the origin.
    """

    name: str
    phi: float
    x: FloatArray  # the two end points
    y: FloatArray


@dataclass(frozen=True)
class SynthesisDiagram:
    """Everything in one synthesis diagram. ``region[j, i]`` is the strategy code (0 RR, 1 LL,
    2 RL, 3 LR) at (x[i], y[j]), -1 where the start is diverging (ṙ(0) ≥ 0) or invalid.

    ``x``, ``y``: the grid axes, in R1; ``miss``: the optimal miss r_T there, in R1 (NaN where
    unsolved); ``tie_break``: where the maneuver time decided; ``terminal_lines``: the lines
    (16) on which the reference point's RR and LL trajectories end; ``reference``: that RR-LL
    dispersal point (None if the requested miss is beyond the triple point's).

    ``speed_ratio``: ν = V2/V1; ``switch[j, i]``: 0, or the vehicle (1 or 2) whose chosen
    maneuver stops its max-rate turn and flies straight from ``switch_time[j, i]`` (1/ω1max,
    NaN without a switch); always 0 at ν = 1. At ν ≠ 1 ``curves``, ``terminal_lines`` and
    ``trajectories`` are empty, ``triple`` and ``reference`` None, and ``note`` says why (None
    at ν = 1).
    """

    theta: float
    omega: float
    x: FloatArray
    y: FloatArray
    region: NDArray[np.int8]
    miss: FloatArray
    tie_break: NDArray[np.bool_]
    zero_range_rate: Line
    terminal_lines: Mapping[Strategy, Line]
    curves: Mapping[Curve, DispersalCurve]
    triple: TriplePoint | None
    reference: DispersalPoint | None
    trajectories: tuple[Trajectory, ...]
    speed_ratio: float
    switch: NDArray[np.int8]
    switch_time: FloatArray
    note: str | None

    @property
    def extent(self) -> float:
        """Half-width of the grid, in R1."""
        return float(self.x[-1])

    @property
    def classes(self) -> NDArray[np.int8]:
        """``region``, plus ``SWITCH_CLASS`` where the chosen maneuver switches (-1 stays)."""
        return np.where(
            (self.region >= 0) & (self.switch != 0), self.region + SWITCH_CLASS, self.region
        ).astype(np.int8)

    @property
    def switching_vehicle(self) -> int:
        """The vehicle that may switch to straight flight: 2 if ν < 1, 1 if ν > 1, 0 at ν = 1."""
        return 0 if self.speed_ratio == 1.0 else (2 if self.speed_ratio < 1.0 else 1)


def _line(name: str, phi: float, half: float) -> Line:
    s, c = math.sin(phi), math.cos(phi)
    k = half * math.sqrt(2.0)
    return Line(name, phi, np.array([-k * s, k * s]), np.array([-k * c, k * c]))


def _trajectory(
    strategy: Strategy, label: str, x0: float, y0: float, theta: float, omega: float, T: float
) -> Trajectory:
    t = np.linspace(0.0, T, 200)
    x, y, _ = relative_state(x0, y0, theta, strategy.sigma1, omega * strategy.sigma2, t)
    return Trajectory(strategy, label, t, x, y, float(np.hypot(x[-1], y[-1])), T)


def _curves(rr_ll: DispersalCurve, extent: float) -> dict[Curve, DispersalCurve]:
    """The RR-LL curve and, away from head-on, the two RL (LR for θ0 > π) curves.

    The RL curves are traced far enough (in miss, R1) to cross a grid of half-width ``extent``.
    """
    theta, w, triple = rr_ll.theta, rr_ll.omega, rr_ll.triple
    curves: dict[Curve, DispersalCurve] = {Curve.RR_LL: rr_ll}
    if triple is None:
        return curves
    mirrored = (theta % (2 * math.pi)) > math.pi + 1e-9
    opposite = Strategy.LR if mirrored else Strategy.RL
    for other in (Strategy.LL, Strategy.RR):
        c = Curve.from_strategies(opposite, other)
        # far enough to cross the grid: the curves run roughly radially outwards
        curves[c] = dispersal_curve(c, theta, w, miss_max=triple.miss + 2.0 * extent)
    return curves


def _reference_paths(
    reference: DispersalPoint, extent: float
) -> tuple[dict[Strategy, Line], list[Trajectory]]:
    """The RR and LL trajectories from an RR-LL dispersal point and the lines (16) they end on.

    ``extent``: the grid's half-width, in R1, to which the lines are drawn.
    """
    theta, w = reference.theta, reference.omega
    th = theta % (2 * math.pi)
    terminal: dict[Strategy, Line] = {}
    trajectories: list[Trajectory] = []
    for s in (Strategy.RR, Strategy.LL):
        T = reference.times[s]
        label = f"{s.value} from the RR-LL dispersal point"
        trajectories.append(_trajectory(s, label, reference.x, reference.y, theta, w, T))
        # (16): θ_T = θ0 + σ1(ω - 1)T, and the path ends on the line φ_T = θ_T/2 (mod π)
        theta_T = th + s.sigma1 * (w - 1.0) * T
        terminal[s] = _line(f"{s.value} terminal zero range rate", 0.5 * theta_T, extent)
    return terminal, trajectories


def default_extent(theta: float, omega: float, speed_ratio: float = 1.0) -> float:
    """The default half-width (R1) for ``theta`` (θ0, rad), ``omega`` (ω) and ``speed_ratio``
    (ν): at ν = 1 1.5 times the triple point's distance (2 head-on), at ν ≠ 1
    ``UNEQUAL_SPEED_EXTENT_RADII`` times the larger turn radius max(1, ν/ω); both within
    [2, 20]."""
    if speed_ratio == 1.0:
        triple = dispersal_curve(Curve.RR_LL, theta, omega).triple
        ref = math.hypot(triple.x, triple.y) if triple is not None else 2.0
        return min(20.0, max(2.0, 1.5 * ref))
    radius = max(1.0, speed_ratio / omega)
    return min(20.0, max(2.0, UNEQUAL_SPEED_EXTENT_RADII * radius))


def synthesis_diagram(
    theta: float,
    omega: float,
    *,
    speed_ratio: float = 1.0,
    n: int = 500,
    extent: float | None = None,
    reference_miss: float | None = None,
) -> SynthesisDiagram:
    """Diagram data on an ``n`` x ``n`` grid over [-extent, extent]².

    ``extent`` defaults to 1.5 times the triple point's distance, within [2, 20] radii (at
    ν ≠ 1, where there is no triple point: ``default_extent``, 4 times the larger turn radius).
    ``reference_miss`` (default half the triple point's miss, or 1 head-on) picks the RR-LL
    dispersal point whose trajectories and terminal lines (16) are included (ν = 1 only).

    Parameters
    ----------
    theta : float
        Initial relative heading θ0, rad (clockwise).
    omega : float
        Turn-rate ratio ω = ω2max/ω1max.
    speed_ratio : float
        ν = V2/V1, in [0.25, 4]; 1 is the paper's equal speeds.
    n : int
        Grid points per side, 2 to 4000.
    extent : float, optional
        Half-width of the grid, in R1.
    reference_miss : float, optional
        Miss r_T of the reference RR-LL dispersal point, in R1 (below r_T^tp).

    Returns
    -------
    SynthesisDiagram
        The regions (``solve_batch`` over the grid at ν), the zero range-rate line (Property 1,
        or its ν form), and at ν = 1 the dispersal curves and triple point (Section V) and the
        trajectories.
    """
    if not (isinstance(n, int) and 2 <= n <= 4000):
        raise InvalidInputError(f"grid size n must be an integer in [2, 4000], got {n!r}")
    nu = float(speed_ratio)
    if nu != 1.0:
        return _unequal_speed_diagram(float(theta), float(omega), nu, n, extent)
    return _equal_speed_diagram(theta, omega, n, extent, reference_miss)


def _equal_speed_diagram(
    theta: float, omega: float, n: int, extent: float | None, reference_miss: float | None
) -> SynthesisDiagram:
    """``synthesis_diagram`` at ν = 1: the paper's diagram, dispersal curves and all."""
    rr_ll = dispersal_curve(Curve.RR_LL, theta, omega)
    triple = rr_ll.triple
    w = rr_ll.omega
    if extent is None:
        ref = math.hypot(triple.x, triple.y) if triple is not None else 2.0
        extent = min(20.0, max(2.0, 1.5 * ref))
    if not (math.isfinite(extent) and extent > 0):
        raise InvalidInputError(f"extent must be a finite number > 0, got {extent!r}")
    curves = _curves(rr_ll, extent)

    xs = np.linspace(-extent, extent, n)
    ys = np.linspace(-extent, extent, n)
    X, Y = np.meshgrid(xs, ys)
    sol = solve_grid(X, Y, theta, w, 1.0)

    th = theta % (2 * math.pi)
    zrr = _line("zero range rate", 0.5 * th, extent)

    r_ref = reference_miss
    if r_ref is None:
        r_ref = 0.5 * triple.miss if triple is not None else 1.0
    reference = None
    terminal: dict[Strategy, Line] = {}
    trajectories: list[Trajectory] = []
    if triple is None or r_ref < triple.miss:
        reference = dispersal_point(Curve.RR_LL, theta, w, r_ref)
        terminal, trajectories = _reference_paths(reference, extent)
    if triple is not None:
        for s, T in triple.times.items():
            trajectories.append(
                _trajectory(s, f"{s.value} from the triple point", triple.x, triple.y, theta, w, T)
            )
    return SynthesisDiagram(
        theta=float(theta),
        omega=w,
        x=xs,
        y=ys,
        region=sol.code,
        miss=sol.miss,
        tie_break=sol.tie_break,
        zero_range_rate=zrr,
        terminal_lines=terminal,
        curves=curves,
        triple=triple,
        reference=reference,
        trajectories=tuple(trajectories),
        speed_ratio=1.0,
        switch=sol.switch_vehicle,
        switch_time=sol.switch_time,
        note=None,
    )


def _unequal_speed_diagram(
    theta: float, omega: float, nu: float, n: int, extent: float | None
) -> SynthesisDiagram:
    """``synthesis_diagram`` at ν ≠ 1: regions (with switch) and the zero range-rate line."""
    check_unequal_speed(theta, omega, nu)
    if extent is None:
        extent = default_extent(theta, omega, nu)
    if not (math.isfinite(extent) and extent > 0):
        raise InvalidInputError(f"extent must be a finite number > 0, got {extent!r}")
    xs = np.linspace(-extent, extent, n)
    ys = np.linspace(-extent, extent, n)
    X, Y = np.meshgrid(xs, ys)
    sol = solve_grid(X, Y, theta, omega, nu)
    zrr = _line("zero range rate", zero_range_rate_bearing(theta, nu), extent)
    return SynthesisDiagram(
        theta=theta,
        omega=omega,
        x=xs,
        y=ys,
        region=sol.code,
        miss=sol.miss,
        tie_break=sol.tie_break,
        zero_range_rate=zrr,
        terminal_lines={},
        curves={},
        triple=None,
        reference=None,
        trajectories=(),
        speed_ratio=nu,
        switch=sol.switch_vehicle,
        switch_time=sol.switch_time,
        note=EQUAL_SPEED_ONLY_NOTE.format(nu=nu),
    )


#: ``class_label``, ``SWITCH_CLASS`` and ``zero_range_rate_bearing`` come from ``regions``.
__all__ = [
    "EQUAL_SPEED_ONLY_NOTE",
    "SWITCH_CLASS",
    "UNEQUAL_SPEED_EXTENT_RADII",
    "Line",
    "SynthesisDiagram",
    "Trajectory",
    "class_label",
    "default_extent",
    "synthesis_diagram",
    "zero_range_rate_bearing",
]
