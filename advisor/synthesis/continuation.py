r"""Continuation of the triple point in ω and of the dispersal curves in r_T (Section V).

The paper solves (18) "incrementally, starting with ω = 1" from the closed forms (19)-(20), and
(21)-(23) incrementally in r_T from the triple point; this module does that with an adaptive
predictor-corrector (``predictor_corrector.follow_all``, re-exported here with ``follow``)
around the Newton correctors of ``loci``, in log ω and log r_T, refusing any step whose root
has the other orientation (Jacobian sign): for small θ0 a second root of the same equations
lies a fraction of a percent away, an intersection of the loci from which the RL path
violates (3).

The triple point is followed in ω from (19)-(20) at ω = 1. For ω < 1 it is followed to 1/ω
instead and mapped back by relabeling-with-mirror, an exact symmetry of the problem that takes
(θ0, ω) to (θ0, 1/ω), exchanges RR and LL and scales lengths and times by ω: stepping below
ω = 1 directly ends, for θ0 below about 0.3, on a second root of (17) from which the RL path
closes and opens again before T_RL (found by the direct cross-check in ``dispersal``). The
curves are then followed in r_T from the triple point, at the requested ω. Head-on (see
``head_on``) there is no triple point and the RR-LL points are followed in ω at fixed r_T from
(24) instead.

Everything here is for the canonical half 0 < θ0 ≤ π, in the paper's units: lengths in
R1 = V1/ω1max, times in 1/ω1max, angles in radians, ω = ω2max/ω1max.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidInputError
from .loci import (
    newton_rl,
    newton_rr_ll,
    newton_triple,
    rl_center,
    rl_orientation,
    rr_ll_orientation,
    rr_ll_time_omega_one,
    same_turn_starts,
    triple_omega_one,
    triple_orientation,
)
from .predictor_corrector import JUMP_FLOOR, MAX_JUMP, follow, follow_all

__all__ = [
    "HEAD_ON_TOL",
    "JUMP_FLOOR",
    "MAX_JUMP",
    "MISS_STEP",
    "OMEGA_STEP",
    "TRIPLE_MAX",
    "Triple",
    "follow",
    "follow_all",
    "head_on",
    "omega_path",
    "trace_rl",
    "trace_rr_ll",
    "trace_rr_ll_head_on",
    "triple_canonical",
]

#: |θ0 - π| below this is treated as exactly head-on (rad).
HEAD_ON_TOL = 1e-9
#: Largest triple-point miss handled, in R1 (near θ0 = π it grows without bound).
TRIPLE_MAX = 1e3
#: Largest step in log ω of the ω path, and in log r_T of the curves.
OMEGA_STEP = 0.1
MISS_STEP = 0.05

Triple = tuple[float, float, float]


def omega_path(
    theta: float,
    omega: float,
    start: Any,
    solver: Callable,
    what: str,
    orientation: Callable[[float, float, Any], float] | None = None,
) -> Any:
    """Follow ``solver(θ0, ω, guess)`` in log ω from ω = 1 (solution ``start``) to ``omega``.

    Parameters
    ----------
    theta : float
        Initial relative heading θ0, rad.
    omega : float
        Turn-rate ratio ω at which the solution is wanted.
    start : float or tuple of float
        The solution at ω = 1 (the closed forms (19)-(20) or (24)).
    solver : callable
        Newton corrector ``solver(theta, omega, guess)``, e.g. ``loci.newton_triple``.
    what : str
        What is being followed, for the error message.
    orientation : callable, optional
        ``orientation(theta, omega, solution)``, whose sign identifies the branch (``follow_all``),
        e.g. ``loci.triple_orientation``.

    Returns
    -------
    float or tuple of float
        The solution at ``omega``.
    """
    u_end = math.log(omega)
    orient = None if orientation is None else (lambda u, x: orientation(theta, math.exp(u), x))
    return follow(
        lambda u, g: solver(theta, math.exp(u), g), 0.0, u_end, start, OMEGA_STEP, what, orient
    )


def head_on(theta: float) -> bool:
    """Head-on, or so close to it that the triple point is beyond ``TRIPLE_MAX`` radii.

    Parameters
    ----------
    theta : float
        Canonical initial relative heading θ0, rad, in (0, π].
    """
    if abs(theta - math.pi) <= HEAD_ON_TOL:
        return True
    return triple_omega_one(theta)[2] > TRIPLE_MAX


def triple_canonical(theta: float, omega: float) -> Triple:
    """(T_LL, T_RR, r_T^tp) of the triple point for 0 < θ0 < π, solving (17)-(18).

    ω ≥ 1: continuation in ω from the closed forms (19)-(20). ω < 1: the same continuation to
    1/ω, then the relabeling-with-mirror symmetry (see ``_swap_omega``), then a Newton polish
    at ω. (Continuing directly below ω = 1 lands, for θ0 below about 0.3, on a second root of
    (17) from which the RL path violates (3); the symmetry gives the true triple point.)

    Parameters
    ----------
    theta : float
        Initial relative heading θ0, rad, in (0, π).
    omega : float
        Turn-rate ratio ω.

    Returns
    -------
    tuple of float
        The maneuver times T_LL, T_RR in 1/ω1max and the miss r_T^tp in R1.

    Raises
    ------
    InvalidInputError
        Head-on or close to it (``head_on``): there is no triple point.
    ContinuationError
        When the continuation stalls.
    """
    if head_on(theta):
        raise InvalidInputError(
            f"theta = {theta!r} is head-on or within {math.pi - theta:.2g} rad of it: the "
            f"triple point lies beyond {TRIPLE_MAX:g} turn radii (r_T^tp -> infinity as "
            "theta -> pi); only the RR-LL curve exists there"
        )
    start = triple_omega_one(theta)
    what = f"triple point for theta={theta:.6g}, omega={omega:.6g}"
    if omega >= 1.0:
        return omega_path(theta, omega, start, newton_triple, what, triple_orientation)
    above = omega_path(theta, 1.0 / omega, start, newton_triple, what, triple_orientation)
    mapped = _swap_omega(1.0 / omega, *above)
    return newton_triple(theta, omega, mapped) or mapped


def _swap_omega(w: float, TL: float, TR: float, r: float) -> Triple:
    """Relabeling (vehicle 2 as reference: ω → 1/ω, θ → 2π - θ, lengths and times × ω) then
    mirroring (θ → 2π - θ, x → -x) maps a solution at (θ0, ω) to one at (θ0, 1/ω) with RR and
    LL exchanged: (T_LL, T_RR, r) → ω (T_RR, T_LL, r)."""
    return w * TR, w * TL, w * r


def trace_rr_ll_head_on(
    theta: float, omega: float, targets: NDArray[np.float64]
) -> tuple[NDArray[np.complex128], NDArray[np.float64], NDArray[np.float64]]:
    """RR-LL points at the misses ``targets`` where there is no triple point (``head_on``).

    Each point is followed in ω at fixed r_T from the ω = 1 solution (24).

    Parameters
    ----------
    theta : float
        Canonical initial relative heading θ0, rad (π or within ``head_on`` of it).
    omega : float
        Turn-rate ratio ω.
    targets : ndarray
        Misses r_T, in R1.

    Returns
    -------
    (q, T_LL, T_RR) : tuple of ndarray
        The starts q = y0 + i x0 in R1 and the maneuver times in 1/ω1max.
    """
    n = targets.size
    TLs, TRs = np.empty(n), np.empty(n)
    for i, r in enumerate(targets):
        T1 = rr_ll_time_omega_one(theta, r)
        TLs[i], TRs[i] = omega_path(
            theta,
            omega,
            (T1, T1),
            lambda t, ww, g, r=r: newton_rr_ll(t, ww, r, *g),
            f"RR-LL point r_T={r:.6g} (head-on)",
            lambda t, ww, g, r=r: rr_ll_orientation(t, ww, r, *g),
        )
    return same_turn_starts(-1.0, TLs, targets, theta, omega), TLs, TRs


def trace_rr_ll(
    theta: float, omega: float, targets: NDArray[np.float64], triple: Triple
) -> tuple[NDArray[np.complex128], NDArray[np.float64], NDArray[np.float64]]:
    """RR-LL points at the misses ``targets`` (increasing, at most r_T^tp), solving (21).

    Followed in r_T downwards from the triple point.

    Parameters
    ----------
    theta : float
        Canonical initial relative heading θ0, rad, in (0, π).
    omega : float
        Turn-rate ratio ω.
    targets : ndarray
        Misses r_T in (0, r_T^tp], increasing, in R1.
    triple : tuple of float
        (T_LL, T_RR, r_T^tp) of the triple point (``triple_canonical``).

    Returns
    -------
    (q, T_LL, T_RR) : tuple of ndarray
        The starts q = y0 + i x0 in R1 and the maneuver times in 1/ω1max.
    """
    TL0, TR0, rtp = triple
    # followed in log r_T: near the triple point the loci vary on the scale of r_T itself,
    # which for small θ0 is many orders below one radius
    states = follow_all(
        lambda u, g: newton_rr_ll(theta, omega, math.exp(u), *g),
        math.log(rtp),
        [math.log(float(r)) for r in targets[::-1]],
        (TL0, TR0),
        MISS_STEP,
        f"RR-LL curve for theta={theta:.6g}, omega={omega:.6g}",
        lambda u, g: rr_ll_orientation(theta, omega, math.exp(u), *g),
    )[::-1]
    TLs = np.array([s[0] for s in states])
    TRs = np.array([s[1] for s in states])
    return same_turn_starts(-1.0, TLs, targets, theta, omega), TLs, TRs


def trace_rl(
    sigma: float, theta: float, omega: float, targets: NDArray[np.float64], triple: Triple
) -> tuple[NDArray[np.complex128], NDArray[np.float64], float]:
    """RL-LL (σ = -1, solving (22)) or RL-RR (σ = 1, (23)) points at the misses ``targets``.

    Followed in r_T upwards from the triple point.

    Parameters
    ----------
    sigma : float
        -1 for RL-LL, +1 for RL-RR.
    theta : float
        Canonical initial relative heading θ0, rad, in (0, π).
    omega : float
        Turn-rate ratio ω.
    targets : ndarray
        Misses r_T ≥ r_T^tp, increasing, in R1.
    triple : tuple of float
        (T_LL, T_RR, r_T^tp) of the triple point (``triple_canonical``).

    Returns
    -------
    (q, T, T_RL) : tuple
        The starts q = y0 + i x0 in R1, the LL (or RR) maneuver times and the RL maneuver time
        θ0/(1 + ω) (the same at every point), in 1/ω1max.
    """
    TL0, TR0, rtp = triple
    name = "RL-LL" if sigma < 0 else "RL-RR"
    C, T_rl = rl_center(theta, omega)
    # followed in log r_T (see ``trace_rr_ll``)
    Ts = np.array(
        follow_all(
            lambda u, g: newton_rl(sigma, theta, omega, math.exp(u), g, C),
            math.log(rtp),
            [math.log(float(r)) for r in targets],
            TL0 if sigma < 0 else TR0,
            MISS_STEP,
            f"{name} curve for theta={theta:.6g}, omega={omega:.6g}",
            lambda u, g: rl_orientation(sigma, theta, omega, math.exp(u), g, C),
        )
    )
    return same_turn_starts(sigma, Ts, targets, theta, omega), Ts, T_rl
