r"""Loci of initial positions that reach a given miss, and the Newton correctors on them.

The loci are derived here from the backward solution of (9) (``kinematics.start_from_terminal``)
rather than copied from the transcription. With A(s, T) = (e^{isT} - 1)/(is) (``kinematics.arc``),
q = y + i x and σ = ±1:

* RR (σ = 1) and LL (σ = -1) end on a terminal zero range-rate line, φ_T = θ_T/2 - π for RR and
  φ_T = θ_T/2 for LL, with θ_T = θ0 + σ(ω - 1)T (Property 2, (16)). The start that reaches miss
  r in time T is

      q_σ(T, r) = -σ r e^{i(θ0 + σ(1 + ω)T)/2} - e^{iθ0} A(σω, T) + A(σ, T),

  the spirals (14)-(15);
* RL ends with θ_T = 0 at T_RL = θ0/(1 + ω) (first equation of (10)); its starts with miss r
  form the circle |q - C| = r about C = A(1, T_RL) - e^{iθ0} A(-ω, T_RL), which is (11).

Then the RR-LL point solves q_LL(T_LL, r) = q_RR(T_RR, r) (the paper's (21)), the RL-LL point
|q_LL(T_LL, r) - C| = r ((22)), the RL-RR point |q_RR(T_RR, r) - C| = r ((23)) and the triple
point all three at once ((17)-(18)). Expanding these reproduces (18) and (21)-(23) term by term
except for two additive "- 2" terms that the transcription has and the derivation does not: at
the end of the second equation of (21), and in the second brace of the third equation of (18).
The closed forms (19)-(20) do satisfy the derived equations at ω = 1 (tests check this).

Everything here is for the canonical half 0 < θ0 < π (``dispersal`` maps the other half by the
mirror symmetry). Units are the paper's: lengths in R1 = V1/ω1max, times in 1/ω1max, angles in
radians, ω = ω2max/ω1max. The Newton correctors return None when they do not converge; the
continuation (``continuation``) then shortens its step.
"""

from __future__ import annotations

import cmath
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .kinematics import arc, start_from_terminal

#: Newton convergence on the maneuver times and r_T (non-dimensional).
NEWTON_TOL = 1e-13
#: ... and when rounding keeps the steps above NEWTON_TOL, steps below this still converge
#: (the direct cross-check, at ``dispersal.CHECK_TIME``, is the final judge).
NEWTON_STALL = 1e-11
#: Iteration cap of each Newton corrector.
NEWTON_ITER = 30
#: ... and ``newton_rl`` also converges when its step is within this many rounding units of
#: the residual's terms, over its slope: the resolution of T in double precision. At large r_T
#: the RL circle and the spiral meet at a shallow angle, that resolution is a few 1e-11, and
#: the steps, noise by then, never got below NEWTON_STALL.
NEWTON_NOISE = 4.0 * 2.0**-52


def _arcs(rates: tuple[float, ...], times: float | tuple[float, ...]) -> list[complex]:
    """``kinematics.arc`` at several (rate, time) pairs in one numpy call, as Python complex.

    One call per Newton iteration instead of one per arc: numpy's per-call cost on tiny arrays
    dominates, and the scalar arithmetic around it is faster in ``cmath``.
    """
    return arc(rates, times).tolist()


def _start(
    sigma: float, T: float, r: float, theta: float, omega: float, a_w: complex, a_1: complex
) -> tuple[complex, complex, complex]:
    """q_σ(T, r) and its partials from the arcs a_w = A(σω, T) and a_1 = A(σ, T)."""
    ph = cmath.exp(0.5j * (theta + sigma * (1.0 + omega) * T))
    eth = cmath.exp(1j * theta)
    q = -sigma * r * ph - eth * a_w + a_1
    dT = (
        -0.5j * r * (1.0 + omega) * ph
        - eth * cmath.exp(1j * sigma * omega * T)
        + cmath.exp(1j * sigma * T)
    )
    dr = -sigma * ph
    return q, dT, dr


def same_turn_start(
    sigma: float, T: float, r: float, theta: float, omega: float
) -> tuple[complex, complex, complex]:
    """Start q_σ(T, r) of the RR (σ = 1) or LL (σ = -1) path reaching miss r at time T.

    The spirals (14) (LL) and (15) (RR), from the backward solution of (9) with the terminal
    condition (5) on the terminal zero range-rate line (16).

    Parameters
    ----------
    sigma : float
        +1 for RR, -1 for LL (the common control σ1 = σ2).
    T : float
        Maneuver time, in 1/ω1max.
    r : float
        Miss distance r_T, in R1.
    theta : float
        Initial relative heading θ0, rad, in (0, π).
    omega : float
        Turn-rate ratio ω = ω2max/ω1max.

    Returns
    -------
    (q, dq_dT, dq_dr) : tuple of complex
        The start q = y0 + i x0 (in R1) and its partial derivatives in T and in r.
    """
    a_w, a_1 = _arcs((sigma * omega, sigma), T)
    return _start(sigma, T, r, theta, omega, a_w, a_1)


def same_turn_starts(
    sigma: ArrayLike, T: ArrayLike, r: ArrayLike, theta: float, omega: float
) -> NDArray[np.complex128]:
    """The starts q_σ(T, r) of ``same_turn_start`` over arrays, without the partials.

    Literally the backward solution of (9), ``kinematics.start_from_terminal``, from the
    terminal point q_T = -σ r e^{iθ_T/2} (the condition (5) on the line (16)) with
    θ_T = θ0 + σ(ω - 1)T. Used for whole curves at once; the arguments broadcast.

    Parameters
    ----------
    sigma : array_like
        +1 for RR, -1 for LL.
    T : array_like
        Maneuver times, in 1/ω1max.
    r : array_like
        Misses r_T, in R1.
    theta : float
        Initial relative heading θ0, rad, in (0, π].
    omega : float
        Turn-rate ratio ω.

    Returns
    -------
    ndarray of complex
        The starts q = y0 + i x0, in R1.
    """
    sigma = np.asarray(sigma, dtype=float)
    T = np.asarray(T, dtype=float)
    theta_T = theta + sigma * (omega - 1.0) * T
    q_T = -sigma * np.asarray(r, dtype=float) * np.exp(0.5j * theta_T)
    return start_from_terminal(q_T, theta, sigma, sigma * omega, T)


def _same_turn_pair(
    T_LL: float, T_RR: float, r: float, theta: float, omega: float
) -> tuple[tuple[complex, complex, complex], tuple[complex, complex, complex]]:
    """``same_turn_start`` for LL at T_LL and RR at T_RR, with one call of ``kinematics.arc``."""
    lw, l1, rw, r1 = _arcs((-omega, -1.0, omega, 1.0), (T_LL, T_LL, T_RR, T_RR))
    return _start(-1.0, T_LL, r, theta, omega, lw, l1), _start(1.0, T_RR, r, theta, omega, rw, r1)


def rl_center(theta: float, omega: float) -> tuple[complex, float]:
    """Centre C of the RL circle of starts (11) and the RL maneuver time T_RL.

    Parameters
    ----------
    theta : float
        Initial relative heading θ0, rad, in (0, π).
    omega : float
        Turn-rate ratio ω.

    Returns
    -------
    (C, T_RL) : tuple of complex and float
        C = A(1, T_RL) - e^{iθ0} A(-ω, T_RL) as y + i x, in R1; the starts of RL paths with miss
        r form the circle |q - C| = r. T_RL = θ0/(1 + ω), in 1/ω1max (first equation of (10)).
    """
    T = theta / (1.0 + omega)
    a_1, a_w = _arcs((1.0, -omega), T)
    return a_1 - cmath.exp(1j * theta) * a_w, T


def triple_omega_one(theta: float) -> tuple[float, float, float]:
    """(T_LL, T_RR, r_T) at the triple point for ω = 1: the closed forms (19)-(20).

    Parameters
    ----------
    theta : float
        Initial relative heading θ0, rad, in (0, π).

    Returns
    -------
    (T_LL, T_RR, r_T) : tuple of float
        The equal maneuver times (19), in 1/ω1max, and the miss (20), in R1.
    """
    s, c = math.sin(0.5 * theta), math.cos(0.5 * theta)
    r = (1.0 - c) ** 2 / (s + c - 1.0)
    T = math.acos(2.0 * s / (r + 2.0 * s))
    return T, T, r


def rr_ll_time_omega_one(theta: float, r: float) -> float:
    """T_LL = T_RR on the RR-LL curve for ω = 1: Proposition 1, (24).

    Parameters
    ----------
    theta : float
        Initial relative heading θ0, rad, in (0, π].
    r : float
        Miss distance r_T, in R1.

    Returns
    -------
    float
        The common maneuver time, in 1/ω1max.
    """
    s = math.sin(0.5 * theta)
    return math.acos(2.0 * s / (r + 2.0 * s))


def _solve3(J: list[list[float]], F: list[float]) -> list[float]:
    return list(np.linalg.solve(np.array(J), -np.array(F)))


def newton_triple(
    theta: float, omega: float, guess: tuple[float, float, float]
) -> tuple[float, float, float] | None:
    """Newton's method on the triple-point conditions (17), derived form of (18).

    Solves q_LL(T_LL, r) = q_RR(T_RR, r) and |q_LL(T_LL, r) - C| = r for (T_LL, T_RR, r).

    Parameters
    ----------
    theta : float
        Initial relative heading θ0, rad, in (0, π).
    omega : float
        Turn-rate ratio ω.
    guess : tuple of float
        Starting (T_LL, T_RR, r_T), times in 1/ω1max, miss in R1.

    Returns
    -------
    tuple of float or None
        (T_LL, T_RR, r_T^tp), or None without convergence or with a non-positive component.
    """
    TL, TR, r = guess
    C, _ = rl_center(theta, omega)
    for _ in range(NEWTON_ITER):
        (qL, dL, rL), (qR, dR, rR) = _same_turn_pair(TL, TR, r, theta, omega)
        F1 = qL - qR
        D = qL - C
        F = [F1.real, F1.imag, abs(D) ** 2 - r * r]
        J = [
            [dL.real, -dR.real, (rL - rR).real],
            [dL.imag, -dR.imag, (rL - rR).imag],
            [2.0 * (D.conjugate() * dL).real, 0.0, 2.0 * (D.conjugate() * rL).real - 2.0 * r],
        ]
        try:
            step = _solve3(J, F)
        except np.linalg.LinAlgError:
            return None
        TL, TR, r = TL + step[0], TR + step[1], r + step[2]
        if not all(math.isfinite(v) for v in (TL, TR, r)):
            return None
        last = max(abs(s) for s in step)
        if last < NEWTON_TOL * max(1.0, r):
            break
    if last >= NEWTON_STALL * max(1.0, r):
        return None
    return (float(TL), float(TR), float(r)) if TL > 0 and TR > 0 and r > 0 else None


def newton_rr_ll(
    theta: float, omega: float, r: float, T_LL: float, T_RR: float
) -> tuple[float, float] | None:
    """Newton's method on the RR-LL condition q_LL(T_LL, r) = q_RR(T_RR, r), derived (21).

    Parameters
    ----------
    theta : float
        Initial relative heading θ0, rad, in (0, π].
    omega : float
        Turn-rate ratio ω.
    r : float
        Miss distance r_T, in R1 (held fixed).
    T_LL, T_RR : float
        Starting maneuver times, in 1/ω1max.

    Returns
    -------
    tuple of float or None
        (T_LL, T_RR), or None without convergence or with a non-positive time.
    """
    TL, TR = T_LL, T_RR
    for _ in range(NEWTON_ITER):
        (qL, dL, _), (qR, dR, _) = _same_turn_pair(TL, TR, r, theta, omega)
        F = qL - qR
        det = -dL.real * dR.imag + dR.real * dL.imag
        if det == 0.0:
            return None
        # [dL.re -dR.re; dL.im -dR.im] [a b] = -[F.re F.im]
        a = (-F.real * -dR.imag - -dR.real * -F.imag) / det
        b = (dL.real * -F.imag - dL.imag * -F.real) / det
        TL, TR = TL + a, TR + b
        if not (math.isfinite(TL) and math.isfinite(TR)):
            return None
        last = max(abs(a), abs(b))
        if last < NEWTON_TOL:
            break
    if last >= NEWTON_STALL:
        return None
    return (TL, TR) if TL > 0 and TR > 0 else None


def newton_rl(
    sigma: float, theta: float, omega: float, r: float, T: float, center: complex | None = None
) -> float | None:
    """Newton's method on |q_σ(T, r) - C| = r: the RL-LL (22) or RL-RR (23) point, derived.

    Parameters
    ----------
    sigma : float
        -1 for the RL-LL curve (unknown T_LL), +1 for RL-RR (unknown T_RR).
    theta : float
        Initial relative heading θ0, rad, in (0, π).
    omega : float
        Turn-rate ratio ω.
    r : float
        Miss distance r_T, in R1 (held fixed).
    T : float
        Starting maneuver time of the same-turn strategy, in 1/ω1max.
    center : complex, optional
        ``rl_center(theta, omega)[0]`` if already known (it depends on θ0 and ω only).

    Returns
    -------
    float or None
        The maneuver time, or None without convergence or when it is not positive.
    """
    C = rl_center(theta, omega)[0] if center is None else center
    step, noise = math.inf, 0.0
    for _ in range(NEWTON_ITER):
        q, dT, _ = same_turn_start(sigma, T, r, theta, omega)
        D = q - C
        f = abs(D) ** 2 - r * r
        fp = 2.0 * (D.conjugate() * dT).real
        if fp == 0.0:
            return None
        step = -f / fp
        noise = NEWTON_NOISE * (abs(D) ** 2 + r * r) / abs(fp)
        T += step
        if not math.isfinite(T):
            return None
        if abs(step) < max(NEWTON_TOL, noise):
            break
    if abs(step) >= max(NEWTON_STALL, noise):
        return None
    return T if T > 0 else None


# --- orientation of the roots: which branch a continuation is on ------------------------------
#
# Neighbouring simple roots of the same equations have Jacobian determinants of opposite sign
# (a scalar f(T) crosses zero upwards, then downwards; in several unknowns the same holds for
# the degree). Along one branch the sign is constant until a fold, where the determinant
# vanishes. ``predictor_corrector.follow_all`` refuses a step whose root has the other sign:
# Newton has then converged to a neighbouring branch (a nearby intersection of the loci from
# which one of the strategies violates (3)), not to the one being followed.


def triple_orientation(theta: float, omega: float, state: tuple[float, float, float]) -> float:
    """Determinant of the Jacobian of ``newton_triple``'s equations at ``state``.

    At heading ``theta`` (θ0, rad) and turn-rate ratio ``omega`` (ω, dimensionless); ``state``
    is (T_LL, T_RR, r_T) in 1/ω1max and R1. Its sign identifies the branch (section comment).
    """
    TL, TR, r = state
    C, _ = rl_center(theta, omega)
    (qL, dL, rL), (_, dR, rR) = _same_turn_pair(TL, TR, r, theta, omega)
    D = qL - C
    J = [
        [dL.real, -dR.real, (rL - rR).real],
        [dL.imag, -dR.imag, (rL - rR).imag],
        [2.0 * (D.conjugate() * dL).real, 0.0, 2.0 * (D.conjugate() * rL).real - 2.0 * r],
    ]
    return float(np.linalg.det(np.array(J)))


def rr_ll_orientation(theta: float, omega: float, r: float, T_LL: float, T_RR: float) -> float:
    """Determinant of the Jacobian of ``newton_rr_ll``'s equations (21) in (T_LL, T_RR).

    At heading ``theta`` (θ0, rad), turn-rate ratio ``omega`` (ω, dimensionless) and miss ``r``
    (r_T, R1), for the maneuver times ``T_LL``, ``T_RR`` in 1/ω1max (sign: section comment).
    """
    (_, dL, _), (_, dR, _) = _same_turn_pair(T_LL, T_RR, r, theta, omega)
    return -dL.real * dR.imag + dR.real * dL.imag


def rl_orientation(
    sigma: float, theta: float, omega: float, r: float, T: float, center: complex | None = None
) -> float:
    """Derivative in T of ``newton_rl``'s residual |q_σ(T, r) - C|² - r² ((22) or (23)).

    ``sigma`` is -1 for RL-LL, +1 for RL-RR; heading ``theta`` (θ0, rad), turn-rate ratio
    ``omega`` (ω, dimensionless), miss ``r`` (r_T, R1), maneuver time ``T`` (1/ω1max);
    ``center`` is ``rl_center(theta, omega)[0]`` (R1) if already known. In R1² ω1max.
    """
    C = rl_center(theta, omega)[0] if center is None else center
    q, dT, _ = same_turn_start(sigma, T, r, theta, omega)
    return 2.0 * ((q - C).conjugate() * dT).real
