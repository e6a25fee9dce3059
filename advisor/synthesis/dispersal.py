r"""Dispersal curves and the triple point of the synthesis (Section V): the public surface.

On a dispersal curve two strategies give the same miss distance; at the triple point three do.
The curves are intersections of the loci of initial positions that reach a given miss r_T
(``loci``: the paper's (11), (14)-(15), derived from the backward solution of (9)), followed by
continuation (``continuation``): the triple point (17)-(18) from the ω = 1 closed forms
(19)-(20) by steps in ω, then each curve ((21), (22), (23)) by steps in r_T from the triple
point; head-on, the RR-LL points by steps in ω at fixed r_T from (24).

Every point returned is cross-checked against the direct method (``optimal.solve_batch``): the
competing strategies started there must reach the same miss at the times found here, and no
other strategy may do better. A continuation that lands on a point failing this raises
``ContinuationError`` instead of returning it.

Domain: 0 < θ0 < π directly; π < θ0 < 2π by the mirror symmetry (x, θ) → (-x, 2π - θ), under
which RR and LL swap and LR replaces RL (the curves are then named ``lr-rr`` and ``lr-ll``).
Head-on, and within about 1e-3 rad of it (r_T^tp at ω = 1 beyond ``continuation.TRIPLE_MAX``
= 1000 radii): no triple point and no RL curves (r_T^tp → ∞ as θ0 → π); the RR-LL curve is
computed for any r_T by continuation in ω at fixed r_T from (24), and at θ0 = π exactly it is
the half-line x = 0, y > 0 with equal maneuver times (mirror symmetry). θ0 = 0 (equal headings,
equal speeds) has no closing geometry and is refused. For small θ0 the equations have other
roots next to the curves and the triple point (a fraction of a percent away): intersections of
the loci from which the RL path closes and opens again before T_RL, violating (3). The
continuation stays on its branch (``continuation.follow_all``); a point that still fails the
direct cross-check raises ``ContinuationError`` instead of being returned.

Units are the paper's: positions (x, y) and misses in R1 = V1/ω1max, times in 1/ω1max, θ0 in
radians (clockwise), ω = ω2max/ω1max. The curves hold for equal speeds (ν = 1) only.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

from ..errors import ContinuationError, InvalidInputError
from .continuation import (
    HEAD_ON_TOL,
    Triple,
    head_on,
    trace_rl,
    trace_rr_ll,
    trace_rr_ll_head_on,
    triple_canonical,
)
from .curves import (
    Curve,
    DispersalCurve,
    DispersalPoint,
    TriplePoint,
    canonical_curve,
    parse_curve,
)
from .loci import rl_center, same_turn_start
from .optimal import OMEGA_MAX, OMEGA_MIN, RANGE_MAX, solve_batch
from .strategies import Strategy

TWO_PI = 2.0 * math.pi
#: |θ0| (or |2π - θ0|) below this is refused: equal headings never close (rad).
PARALLEL_TOL = 1e-6
#: Cross-check tolerance between the continuation and the direct method: misses (R1) ...
CHECK_MISS_ABS = 1e-9
CHECK_MISS_REL = 1e-8
#: ... and maneuver times (relative to max(1, T), T in 1/ω1max).
CHECK_TIME = 1e-8
#: Default number of points on a whole curve.
DEFAULT_POINTS = 200


# --- validation and symmetry -----------------------------------------------------------------


def _check(theta: float, omega: float) -> tuple[float, float, bool]:
    """Validate; return (canonical θ in (0, π], ω, mirrored?)."""
    for name, v in (("theta", theta), ("omega", omega)):
        if not math.isfinite(v):
            raise InvalidInputError(f"{name} must be a finite number, got {v!r}")
    if not OMEGA_MIN <= omega <= OMEGA_MAX:
        raise InvalidInputError(f"omega must be in [{OMEGA_MIN:g}, {OMEGA_MAX:g}], got {omega!r}")
    th = theta % TWO_PI
    if th < PARALLEL_TOL or TWO_PI - th < PARALLEL_TOL:
        raise InvalidInputError(
            f"theta = {theta!r} is at (or within {PARALLEL_TOL:g} rad of) 0: with equal headings "
            "and equal speeds the range never changes, there is no synthesis"
        )
    if th > math.pi + HEAD_ON_TOL:
        return TWO_PI - th, omega, True
    return th, omega, False


def _mirror_times(times: dict[Strategy, float], mirrored: bool) -> dict[Strategy, float]:
    return {(s.mirrored() if mirrored else s): t for s, t in times.items()}


# --- the direct cross-check ------------------------------------------------------------------


def _cross_check(
    th: float,
    w: float,
    q: NDArray[np.complex128],
    r: NDArray[np.float64],
    times: Mapping[Strategy, NDArray[np.float64]],
    what: str,
) -> NDArray[np.float64]:
    """Direct-method check of canonical points; returns the miss residuals, raises on failure.

    Each start q (y + i x, in R1) is solved by ``solve_batch`` at (θ0, ω); each strategy of
    ``times`` must reach the miss ``r`` (within ``CHECK_MISS_ABS + CHECK_MISS_REL r``) at its
    time (within ``CHECK_TIME max(1, T)``), and no strategy may reach more.
    """
    sol = solve_batch(q.imag, q.real, th, w)
    tol = CHECK_MISS_ABS + CHECK_MISS_REL * r
    residual = np.zeros(r.shape)
    for i in np.flatnonzero(sol.error != 0):
        raise ContinuationError(
            f"{what}: point {i} (r_T={r[i]:.6g}) is not a converging start: "
            f"{sol.row(int(i)).get('error')}"
        )
    best = np.nanmax(np.stack([c.miss for c in sol.candidates.values()]), axis=0)
    for s, T in times.items():
        m = sol.candidates[s].miss
        t = sol.candidates[s].time
        residual = np.maximum(residual, np.abs(m - r))
        bad = ~(np.abs(m - r) <= tol) | ~(np.abs(t - T) <= CHECK_TIME * np.maximum(1.0, T))
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ContinuationError(
                f"{what}: at r_T={r[i]:.6g} the direct method gives {s.value} miss {m[i]:.10g} "
                f"in time {t[i]:.10g}, the continuation {r[i]:.10g} in time {T[i]:.10g}; the "
                "intersection of the loci is not a dispersal point here (condition (3) fails)"
            )
    beaten = best > r + tol
    if beaten.any():
        i = int(np.flatnonzero(beaten)[0])
        raise ContinuationError(
            f"{what}: at r_T={r[i]:.6g} another strategy reaches {best[i]:.10g}: the point is not "
            "on the optimal envelope"
        )
    return residual


# --- the triple point ------------------------------------------------------------------------


def _checked_triple(
    th: float, w: float, what: str
) -> tuple[Triple, complex, dict[Strategy, float], float]:
    """Canonical triple point with its start q, times and direct-check residual."""
    TL, TR, r = triple_canonical(th, w)
    q, _, _ = same_turn_start(-1.0, TL, r, th, w)
    _, T_rl = rl_center(th, w)
    times = {Strategy.RR: TR, Strategy.LL: TL, Strategy.RL: T_rl}
    miss_residual = _cross_check(
        th, w, np.array([q]), np.array([r]), {s: np.array([t]) for s, t in times.items()}, what
    )
    return (TL, TR, r), q, times, float(miss_residual[0])


def triple_point(theta: float, omega: float) -> TriplePoint:
    """The triple point for (θ0, ω) by continuation in ω from (19)-(20), checked directly.

    Parameters
    ----------
    theta : float
        Initial relative heading θ0, rad (clockwise), not 0 or π (mod 2π) or near them.
    omega : float
        Turn-rate ratio ω = ω2max/ω1max, in [``OMEGA_MIN``, ``OMEGA_MAX``].

    Returns
    -------
    TriplePoint
        The start where RR, LL and RL (LR for θ0 > π) reach the same miss r_T^tp, the solution
        of (17)-(18); lengths in R1, times in 1/ω1max.

    Raises
    ------
    InvalidInputError
        Invalid input, θ0 near 0, or head-on (no triple point).
    ContinuationError
        When the continuation stalls or its result fails the direct cross-check.
    """
    th, w, mirrored = _check(float(theta), float(omega))
    (_, _, r), q, times, miss_residual = _checked_triple(
        th, w, f"triple point for theta={theta:.6g}, omega={omega:.6g}"
    )
    return _public_triple(float(theta), w, mirrored, q, r, times, miss_residual)


def _public_triple(theta, w, mirrored, q, r, times, miss_residual) -> TriplePoint:
    """Map a canonical triple point back to the requested half (mirror when θ0 > π)."""
    return TriplePoint(
        theta=theta,
        omega=w,
        x=-q.imag if mirrored else q.imag,
        y=q.real,
        miss=r,
        times=_mirror_times(times, mirrored),
        residual=miss_residual,
    )


def _triple_or_none(th: float, w: float, theta: float, mirrored: bool):
    """The canonical (T_LL, T_RR, r_T^tp) and the public triple point; (None, None) head-on."""
    if head_on(th):
        return None, None
    what = f"triple point for theta={theta:.6g}, omega={w:.6g}"
    canon, q, times, miss_residual = _checked_triple(th, w, what)
    return canon, _public_triple(float(theta), w, mirrored, q, canon[2], times, miss_residual)


# --- the curves ------------------------------------------------------------------------------


def _trace(
    curve: Curve,
    th: float,
    w: float,
    targets: NDArray[np.float64],
    triple: Triple | None,
) -> tuple[NDArray[np.complex128], dict[Strategy, NDArray[np.float64]]]:
    """Canonical points of ``curve`` at the misses ``targets`` (increasing), by continuation.

    ``triple`` is the canonical (T_LL, T_RR, r_T) of the triple point (None when head-on).
    Returns the starts q = y + i x (R1) and the two strategies' maneuver times (1/ω1max).
    """
    if head_on(th):
        if curve is not Curve.RR_LL:
            raise InvalidInputError(
                "head-on (or within 1e-3 rad of it): only the RR-LL dispersal curve exists"
            )
        q, TLs, TRs = trace_rr_ll_head_on(th, w, targets)
        return q, {Strategy.RR: TRs, Strategy.LL: TLs}

    assert triple is not None
    rtp = triple[2]
    if curve is Curve.RR_LL:
        if targets[-1] > rtp * (1 + 1e-12):
            raise InvalidInputError(
                f"the RR-LL curve holds misses r_T in (0, {rtp:.10g}] (the triple point); "
                f"r_T = {targets[-1]:.10g} lies on rl-ll / rl-rr"
            )
        q, TLs, TRs = trace_rr_ll(th, w, targets, triple)
        return q, {Strategy.RR: TRs, Strategy.LL: TLs}

    sigma, other = (-1.0, Strategy.LL) if curve is Curve.RL_LL else (1.0, Strategy.RR)
    if targets[0] < rtp * (1 - 1e-12):
        raise InvalidInputError(
            f"the {curve.value.upper()} curve holds misses r_T >= {rtp:.10g} (the triple point); "
            f"r_T = {targets[0]:.10g} lies on rr-ll"
        )
    q, Ts, T_rl = trace_rl(sigma, th, w, targets, triple)
    return q, {other: Ts, Strategy.RL: np.full(targets.size, T_rl)}


def _finish(
    curve: Curve,
    theta: float,
    w: float,
    mirrored: bool,
    th: float,
    targets: NDArray[np.float64],
    triple: Triple | None,
    triple_point: TriplePoint | None = None,
) -> DispersalCurve:
    """Trace, cross-check and map back to the requested half."""
    canon = canonical_curve(curve, mirrored)
    q, times = _trace(canon, th, w, targets, triple)
    miss_residual = _cross_check(
        th, w, q, targets, times, f"{curve.value} for theta={theta:.6g}, omega={w:.6g}"
    )
    return DispersalCurve(
        curve=curve,
        theta=float(theta),
        omega=w,
        miss=targets.copy(),
        x=-q.imag if mirrored else q.imag.copy(),
        y=q.real.copy(),
        times={(s.mirrored() if mirrored else s): t for s, t in times.items()},
        residual=miss_residual,
        triple=triple_point,
    )


def dispersal_point(curve: Curve | str, theta: float, omega: float, miss: float) -> DispersalPoint:
    """The start on ``curve`` from which its two strategies both reach miss ``miss``.

    Parameters
    ----------
    curve : Curve or str
        ``rr-ll``, ``rl-ll``, ``rl-rr`` for 0 < θ0 ≤ π; ``rr-ll``, ``lr-ll``, ``lr-rr`` beyond.
    theta : float
        Initial relative heading θ0, rad (clockwise).
    omega : float
        Turn-rate ratio ω = ω2max/ω1max.
    miss : float
        The common miss r_T, in R1: at most r_T^tp on RR-LL (solving (21)), at least r_T^tp on
        the others ((22), (23)).

    Returns
    -------
    DispersalPoint
        The start (x, y) in R1 and the two maneuver times in 1/ω1max, checked directly.

    Raises
    ------
    InvalidInputError
        Invalid input, a curve that does not exist there, or a miss outside the curve's range.
    ContinuationError
        When the continuation stalls or its result fails the direct cross-check.
    """
    curve = parse_curve(curve)
    if not (math.isfinite(miss) and miss > 0.0):
        raise InvalidInputError(f"miss must be a finite number > 0, got {miss!r}")
    if miss > RANGE_MAX:
        raise InvalidInputError(f"miss {miss:g} exceeds {RANGE_MAX:g} turn radii")
    th, w, mirrored = _check(float(theta), float(omega))
    canonical_curve(curve, mirrored)
    canon, _ = _triple_or_none(th, w, theta, mirrored)
    one = _finish(curve, theta, w, mirrored, th, np.array([float(miss)]), canon)
    return next(one.points())


def _targets(canon_curve: Curve, canon: Triple | None, points: int, miss_max: float | None):
    """The misses sampled on a whole curve (see ``dispersal_curve``)."""
    if canon is None:
        top = 4.0 if miss_max is None else float(miss_max)
        lo = None
    else:
        rtp = canon[2]
        if canon_curve is Curve.RR_LL:
            top, lo = rtp, None
        else:
            top = 2.0 * rtp + 4.0 if miss_max is None else float(miss_max)
            lo = rtp
            if not top > rtp:
                raise InvalidInputError(f"miss_max must exceed the triple point's r_T = {rtp:.10g}")
    if not (math.isfinite(top) and 0.0 < top <= RANGE_MAX):
        raise InvalidInputError(f"miss_max must be a finite number in (0, {RANGE_MAX:g}]")
    if lo is None:
        targets = top * np.arange(1, points + 1) / points
    else:
        targets = lo + (top - lo) * np.arange(points) / (points - 1)
    targets[-1] = top  # exactly: on RR-LL the last sample is the triple point
    return targets


def dispersal_curve(
    curve: Curve | str,
    theta: float,
    omega: float,
    *,
    points: int = DEFAULT_POINTS,
    miss_max: float | None = None,
) -> DispersalCurve:
    """The whole curve as ``points`` samples ordered by increasing miss.

    RR-LL: r_T in (0, r_T^tp], the last sample being the triple point. RL-LL, RL-RR (LR-* for
    θ0 > π): r_T in [r_T^tp, miss_max], default miss_max = 2 r_T^tp + 4. Head-on (θ0 = π):
    RR-LL only, r_T in (0, miss_max], default miss_max = 4.

    Parameters
    ----------
    curve : Curve or str
        ``rr-ll``, ``rl-ll``, ``rl-rr`` for 0 < θ0 ≤ π; ``rr-ll``, ``lr-ll``, ``lr-rr`` beyond.
    theta : float
        Initial relative heading θ0, rad (clockwise).
    omega : float
        Turn-rate ratio ω = ω2max/ω1max.
    points : int
        Number of samples, 2 to 100000.
    miss_max : float, optional
        Largest miss sampled, in R1 (ignored on RR-LL away from head-on).

    Returns
    -------
    DispersalCurve
        Starts in R1 and maneuver times in 1/ω1max, each point checked directly; with the
        triple point (None head-on).

    Raises
    ------
    InvalidInputError
        Invalid input or a curve that does not exist there.
    ContinuationError
        When the continuation stalls or a point fails the direct cross-check.
    """
    curve = parse_curve(curve)
    if not (isinstance(points, int) and 2 <= points <= 100_000):
        raise InvalidInputError(f"points must be an integer in [2, 100000], got {points!r}")
    th, w, mirrored = _check(float(theta), float(omega))
    canon_curve = canonical_curve(curve, mirrored)
    canon, triple = _triple_or_none(th, w, theta, mirrored)
    targets = _targets(canon_curve, canon, points, miss_max)
    return _finish(curve, theta, w, mirrored, th, targets, canon, triple)
