r"""Dispersal curves and the triple point of the synthesis (Section V).

On a dispersal curve two strategies give the same miss distance; at the triple point three do.
The curves are found as intersections of the loci of initial positions that reach a given miss
r_T (the paper's (11)-(15)) and followed by continuation: the triple point from the ω = 1
closed forms (19)-(20) by steps in ω, then each curve by steps in r_T from the triple point.

Loci, derived here from the backward solution of (9) (``kinematics.start_from_terminal``) rather
than copied from the transcription. With A(s, T) = (e^{isT} - 1)/(is), q = y + i x and σ = ±1:

* RR (σ = 1) and LL (σ = -1) end on a terminal zero range-rate line, φ_T = θ_T/2 - π for RR and
  φ_T = θ_T/2 for LL, with θ_T = θ0 + σ(ω - 1)T (Property 2). The start that reaches miss r in
  time T is

      q_σ(T, r) = -σ r e^{i(θ0 + σ(1 + ω)T)/2} - e^{iθ0} A(σω, T) + A(σ, T);

* RL ends with θ_T = 0 at T_RL = θ0/(1 + ω) (first equation of (10)); its starts with miss r
  form the circle |q - C| = r about C = A(1, T_RL) - e^{iθ0} A(-ω, T_RL), which is (11).

Then the RR-LL point solves q_LL(T_LL, r) = q_RR(T_RR, r) (the paper's (21)), the RL-LL point
|q_LL(T_LL, r) - C| = r ((22)), the RL-RR point |q_RR(T_RR, r) - C| = r ((23)) and the triple
point all three at once ((17)-(18)). Expanding these reproduces (18) and (21)-(23) term by term
except for two additive "- 2" terms that the transcription has and the derivation does not: at
the end of the second equation of (21), and in the second brace of the third equation of (18).
The closed forms (19)-(20) do satisfy the derived equations at ω = 1 (tests check this).

Every point returned is cross-checked against the direct method (``optimal.solve_batch``): the
competing strategies started there must reach the same miss at the times found here, and no
other strategy may do better. A continuation that lands on a point failing this raises
``ContinuationError`` instead of returning it.

Continuation. The triple point is followed in ω from the closed forms (19)-(20) at ω = 1. For
ω < 1 it is followed to 1/ω instead and mapped back by relabeling-with-mirror, an exact
symmetry of the problem that takes (θ0, ω) to (θ0, 1/ω), exchanges RR and LL and scales lengths
and times by ω: stepping below ω = 1 directly ends, for θ0 below about 0.3, on a second root of
(17) from which the RL path closes and opens again before T_RL (found by the cross-check). The
curves are then followed in r_T from the triple point, at the requested ω.

Domain: 0 < θ0 < π directly; π < θ0 < 2π by the mirror symmetry (x, θ) → (-x, 2π - θ), under
which RR and LL swap and LR replaces RL (the curves are then named ``lr-rr`` and ``lr-ll``).
Head-on, and within about 1e-3 rad of it (r_T^tp at ω = 1 beyond ``TRIPLE_MAX`` = 1000 radii):
no triple point and no RL curves (r_T^tp → ∞ as θ0 → π); the RR-LL curve is computed for any
r_T by continuation in ω at fixed r_T from (24), and at θ0 = π exactly it is the half-line
x = 0, y > 0 with equal maneuver times (mirror symmetry). θ0 = 0 (equal headings, equal speeds)
has no closing geometry and is refused. Very small θ0 (below about 0.1 rad for ω = 4 or 1/4,
0.02 for ω near 1) changes the structure: parts of the RL curves, or the triple point itself,
fail the cross-check because the RL path from them violates (3); these requests raise
``ContinuationError`` saying so.
"""

from __future__ import annotations

import cmath
import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import ContinuationError, InvalidInputError
from .optimal import OMEGA_MAX, OMEGA_MIN, RANGE_MAX, solve_batch
from .strategies import Strategy

TWO_PI = 2.0 * math.pi
#: |θ0 - π| below this is treated as exactly head-on.
HEAD_ON_TOL = 1e-9
#: |θ0| (or |2π - θ0|) below this is refused: equal headings never close.
PARALLEL_TOL = 1e-6
#: Newton convergence on the maneuver times and r_T (non-dimensional).
NEWTON_TOL = 1e-13
#: ... and when rounding keeps the steps above NEWTON_TOL, steps below this still converge
#: (the direct cross-check, at CHECK_TIME, is the final judge).
NEWTON_STALL = 1e-11
#: Cross-check tolerance between the continuation and the direct method.
CHECK_MISS_ABS = 1e-9
CHECK_MISS_REL = 1e-8
CHECK_TIME = 1e-8
#: Continuation steps may change a component by at most this fraction of its size (or of
#: JUMP_FLOOR for components near zero).
MAX_JUMP = 0.2
JUMP_FLOOR = 1e-12
#: Largest triple-point miss handled (near θ0 = π it grows without bound).
TRIPLE_MAX = 1e3
#: Default number of points on a whole curve.
DEFAULT_POINTS = 200


class Curve(StrEnum):
    """A dispersal curve, named by its two strategies (lower case, as on the command line)."""

    RR_LL = "rr-ll"
    RL_LL = "rl-ll"
    RL_RR = "rl-rr"
    LR_LL = "lr-ll"
    LR_RR = "lr-rr"

    @property
    def strategies(self) -> tuple[Strategy, Strategy]:
        a, b = self.value.upper().split("-")
        return Strategy(a), Strategy(b)

    def mirrored(self) -> Curve:
        a, b = self.strategies
        return Curve.from_strategies(a.mirrored(), b.mirrored())

    @classmethod
    def from_strategies(cls, a: Strategy, b: Strategy) -> Curve:
        for c in cls:
            if set(c.strategies) == {a, b}:
                return c
        raise KeyError((a, b))


@dataclass(frozen=True)
class TriplePoint:
    """The point where RR, LL and RL (LR for θ0 > π) give the same miss r_T^tp."""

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
    """One point of a dispersal curve: the start (x, y) from which both strategies reach r_T."""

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
    """A whole dispersal curve as arrays ordered by increasing miss r_T."""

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


# --- loci (canonical half 0 < θ0 < π) --------------------------------------------------------


def _arc(s: float, T: float) -> complex:
    h = 0.5 * s * T
    return cmath.exp(1j * h) * (2.0 * math.sin(h) / s)


def _q_same(
    sig: float, T: float, r: float, th: float, w: float
) -> tuple[complex, complex, complex]:
    """Start q_σ(T, r) of the RR (σ=1) / LL (σ=-1) path reaching miss r at T; and ∂/∂T, ∂/∂r."""
    ph = cmath.exp(0.5j * (th + sig * (1.0 + w) * T))
    eth = cmath.exp(1j * th)
    q = -sig * r * ph - eth * _arc(sig * w, T) + _arc(sig, T)
    dT = -0.5j * r * (1.0 + w) * ph - eth * cmath.exp(1j * sig * w * T) + cmath.exp(1j * sig * T)
    dr = -sig * ph
    return q, dT, dr


def _rl_center(th: float, w: float) -> tuple[complex, float]:
    """Centre C of the RL circle of starts (11) and the RL maneuver time θ0/(1 + ω)."""
    T = th / (1.0 + w)
    return _arc(1.0, T) - cmath.exp(1j * th) * _arc(-w, T), T


def _triple_omega_one(th: float) -> tuple[float, float, float]:
    """(T_LL, T_RR, r_T) at the triple point for ω = 1: the closed forms (19)-(20)."""
    s, c = math.sin(0.5 * th), math.cos(0.5 * th)
    r = (1.0 - c) ** 2 / (s + c - 1.0)
    T = math.acos(2.0 * s / (r + 2.0 * s))
    return T, T, r


def rr_ll_time_omega_one(th: float, r: float) -> float:
    """T_LL = T_RR on the RR-LL curve for ω = 1: Proposition 1, (24)."""
    s = math.sin(0.5 * th)
    return math.acos(2.0 * s / (r + 2.0 * s))


def _solve3(J: list[list[float]], F: list[float]) -> list[float]:
    return list(np.linalg.solve(np.array(J), -np.array(F)))


def _newton_triple(th: float, w: float, guess: tuple[float, float, float]):
    TL, TR, r = guess
    C, _ = _rl_center(th, w)
    for _ in range(30):
        qL, dL, rL = _q_same(-1.0, TL, r, th, w)
        qR, dR, rR = _q_same(1.0, TR, r, th, w)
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


def _newton_rr_ll(th: float, w: float, r: float, TL: float, TR: float):
    for _ in range(30):
        qL, dL, _ = _q_same(-1.0, TL, r, th, w)
        qR, dR, _ = _q_same(1.0, TR, r, th, w)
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


def _newton_rl(sig: float, th: float, w: float, r: float, T: float):
    C, _ = _rl_center(th, w)
    for _ in range(30):
        q, dT, _ = _q_same(sig, T, r, th, w)
        D = q - C
        f = abs(D) ** 2 - r * r
        fp = 2.0 * (D.conjugate() * dT).real
        if fp == 0.0:
            return None
        step = -f / fp
        T += step
        if not math.isfinite(T):
            return None
        if abs(step) < NEWTON_TOL:
            break
    if abs(step) >= NEWTON_STALL:
        return None
    return T if T > 0 else None


def _continue(solve_at, start: float, stop: float, state, max_step: float, what: str):
    """Follow ``solve_at(param, guess)`` from ``start`` to ``stop`` with adaptive steps.

    Linear predictor from the last two solutions. A step is accepted only when Newton
    converges and the solution moved smoothly: no component changed by more than
    ``MAX_JUMP`` of its size, and the corrector stayed within ``MAX_JUMP`` of the predictor.
    Otherwise the step halves (this keeps the path on one branch where the triple point moves
    fast, e.g. near θ0 = π); after a success it grows again. Returns the solution at ``stop``.
    """
    p, x = start, state
    prev: tuple[float, Any] | None = None
    h = math.copysign(min(max_step, abs(stop - start)), stop - start) if stop != start else 0.0
    while p != stop:
        nxt = stop if abs(stop - p) <= abs(h) else p + h
        guess = x
        if prev is not None and p != prev[0]:
            k = (nxt - p) / (p - prev[0])
            guess = _extrapolate(prev[1], x, k)
        sol = solve_at(nxt, guess)
        if sol is None and guess is not x:
            sol = solve_at(nxt, x)
        if sol is not None and (_jump(x, sol) > MAX_JUMP or _jump(guess, sol) > MAX_JUMP):
            sol = None
        if sol is None:
            h *= 0.5
            if abs(h) < 1e-9 * max(1.0, abs(stop - start)):
                raise ContinuationError(
                    f"{what}: continuation stalled at {p:.6g} on its way to {stop:.6g}"
                )
            continue
        prev, p, x = (p, x), nxt, sol
        h = math.copysign(min(max_step, abs(h) * 1.5), h)
    return x


def _jump(a, b) -> float:
    """Largest relative change between two continuation states (floats or tuples of them)."""
    pairs = zip(a, b, strict=True) if isinstance(b, tuple) else [(a, b)]
    return max(abs(bi - ai) / max(abs(ai), JUMP_FLOOR) for ai, bi in pairs)


def _extrapolate(a, b, k: float):
    if isinstance(b, tuple):
        return tuple(bi + k * (bi - ai) for ai, bi in zip(a, b, strict=True))
    return b + k * (b - a)


# --- validated public surface ----------------------------------------------------------------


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


def _head_on(th: float) -> bool:
    """Head-on or so close to it that the triple point is beyond ``TRIPLE_MAX`` radii."""
    if abs(th - math.pi) <= HEAD_ON_TOL:
        return True
    return _triple_omega_one(th)[2] > TRIPLE_MAX


def _omega_path(th: float, w: float, start, solver, what: str):
    u_end = math.log(w)
    return _continue(lambda u, g: solver(th, math.exp(u), g), 0.0, u_end, start, 0.1, what)


def _triple_canonical(th: float, w: float) -> tuple[float, float, float]:
    """(T_LL, T_RR, r_T^tp) for 0 < θ0 < π.

    ω ≥ 1: continuation in ω from the closed forms (19)-(20). ω < 1: the same continuation to
    1/ω, then the relabeling-with-mirror symmetry (see ``_swap_omega``), then a Newton polish
    at ω. (Continuing directly below ω = 1 lands, for θ0 below about 0.3, on a second root of
    (17) from which the RL path violates (3); the symmetry gives the true triple point.)
    """
    if _head_on(th):
        raise InvalidInputError(
            f"theta = {th!r} is head-on or within {math.pi - th:.2g} rad of it: the triple point "
            f"lies beyond {TRIPLE_MAX:g} turn radii (r_T^tp -> infinity as theta -> pi); only "
            "the RR-LL curve exists there"
        )
    start = _triple_omega_one(th)
    what = f"triple point for theta={th:.6g}, omega={w:.6g}"
    if w >= 1.0:
        return _omega_path(th, w, start, _newton_triple, what)
    mapped = _swap_omega(1.0 / w, *_omega_path(th, 1.0 / w, start, _newton_triple, what))
    return _newton_triple(th, w, mapped) or mapped


def _swap_omega(w: float, TL: float, TR: float, r: float) -> tuple[float, float, float]:
    """Relabeling (vehicle 2 as reference: ω → 1/ω, θ → 2π - θ, lengths and times × ω) then
    mirroring (θ → 2π - θ, x → -x) maps a solution at (θ0, ω) to one at (θ0, 1/ω) with RR and
    LL exchanged: (T_LL, T_RR, r) → ω (T_RR, T_LL, r)."""
    return w * TR, w * TL, w * r


def _mirror_times(times: dict[Strategy, float], mirrored: bool) -> dict[Strategy, float]:
    return {(s.mirrored() if mirrored else s): t for s, t in times.items()}


def _cross_check(
    th: float,
    w: float,
    q: NDArray[np.complex128],
    r: NDArray[np.float64],
    times: Mapping[Strategy, NDArray[np.float64]],
    what: str,
) -> NDArray[np.float64]:
    """Direct-method check of canonical points; returns the miss residuals, raises on failure."""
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


def _checked_triple(
    th: float, w: float, what: str
) -> tuple[tuple[float, float, float], complex, dict[Strategy, float], float]:
    """Canonical triple point with its start q, times and direct-check residual."""
    TL, TR, r = _triple_canonical(th, w)
    q, _, _ = _q_same(-1.0, TL, r, th, w)
    _, T_rl = _rl_center(th, w)
    times = {Strategy.RR: TR, Strategy.LL: TL, Strategy.RL: T_rl}
    res = _cross_check(
        th, w, np.array([q]), np.array([r]), {s: np.array([t]) for s, t in times.items()}, what
    )
    return (TL, TR, r), q, times, float(res[0])


def triple_point(theta: float, omega: float) -> TriplePoint:
    """The triple point for (θ0, ω) by continuation in ω from (19)-(20), checked directly."""
    th, w, mirrored = _check(float(theta), float(omega))
    (_, _, r), q, times, res = _checked_triple(
        th, w, f"triple point for theta={theta:.6g}, omega={omega:.6g}"
    )
    return _public_triple(float(theta), w, mirrored, q, r, times, res)


def _public_triple(theta, w, mirrored, q, r, times, res) -> TriplePoint:
    return TriplePoint(
        theta=theta,
        omega=w,
        x=-q.imag if mirrored else q.imag,
        y=q.real,
        miss=r,
        times=_mirror_times(times, mirrored),
        residual=res,
    )


def _canonical_curve(curve: Curve, mirrored: bool) -> Curve:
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


def _trace(
    curve: Curve,
    th: float,
    w: float,
    targets: NDArray[np.float64],
    triple: tuple[float, float, float] | None,
) -> tuple[NDArray[np.complex128], dict[Strategy, NDArray[np.float64]]]:
    """Canonical points of ``curve`` at the misses ``targets`` (increasing), by continuation.

    ``triple`` is the canonical (T_LL, T_RR, r_T) of the triple point (None when head-on).
    """
    n = targets.size
    q = np.empty(n, dtype=complex)
    if _head_on(th):
        if curve is not Curve.RR_LL:
            raise InvalidInputError(
                "head-on (or within 1e-3 rad of it): only the RR-LL dispersal curve exists"
            )
        TLs, TRs = np.empty(n), np.empty(n)
        for i, r in enumerate(targets):
            T1 = rr_ll_time_omega_one(th, r)
            TLs[i], TRs[i] = _omega_path(
                th,
                w,
                (T1, T1),
                lambda t, ww, g, r=r: _newton_rr_ll(t, ww, r, *g),
                f"RR-LL point r_T={r:.6g} (head-on)",
            )
            q[i] = _q_same(-1.0, TLs[i], r, th, w)[0]
        return q, {Strategy.RR: TRs, Strategy.LL: TLs}

    assert triple is not None
    TL0, TR0, rtp = triple
    if curve is Curve.RR_LL:
        if targets[-1] > rtp * (1 + 1e-12):
            raise InvalidInputError(
                f"the RR-LL curve holds misses r_T in (0, {rtp:.10g}] (the triple point); "
                f"r_T = {targets[-1]:.10g} lies on rl-ll / rl-rr"
            )
        TLs, TRs = np.empty(n), np.empty(n)
        state = (TL0, TR0)
        p = rtp
        for i in range(n - 1, -1, -1):
            r = float(targets[i])
            state = _continue(
                lambda rr, g: _newton_rr_ll(th, w, rr, *g),
                p,
                r,
                state,
                0.05 * max(rtp, 1.0),
                f"RR-LL curve for theta={th:.6g}, omega={w:.6g}",
            )
            p = r
            TLs[i], TRs[i] = state
            q[i] = _q_same(-1.0, TLs[i], r, th, w)[0]
        return q, {Strategy.RR: TRs, Strategy.LL: TLs}

    sig, other = (-1.0, Strategy.LL) if curve is Curve.RL_LL else (1.0, Strategy.RR)
    if targets[0] < rtp * (1 - 1e-12):
        raise InvalidInputError(
            f"the {curve.value.upper()} curve holds misses r_T >= {rtp:.10g} (the triple point); "
            f"r_T = {targets[0]:.10g} lies on rr-ll"
        )
    Ts = np.empty(n)
    T = TL0 if sig < 0 else TR0
    p = rtp
    for i in range(n):
        r = float(targets[i])
        T = _continue(
            lambda rr, g: _newton_rl(sig, th, w, rr, g),
            p,
            r,
            T,
            0.05 * max(rtp, 1.0),
            f"{curve.value.upper()} curve for theta={th:.6g}, omega={w:.6g}",
        )
        p = r
        Ts[i] = T
        q[i] = _q_same(sig, T, r, th, w)[0]
    _, T_rl = _rl_center(th, w)
    return q, {other: Ts, Strategy.RL: np.full(n, T_rl)}


def _finish(
    curve: Curve,
    theta: float,
    w: float,
    mirrored: bool,
    th: float,
    targets: NDArray[np.float64],
    triple: tuple[float, float, float] | None,
    triple_point: TriplePoint | None = None,
) -> DispersalCurve:
    canon = _canonical_curve(curve, mirrored)
    q, times = _trace(canon, th, w, targets, triple)
    res = _cross_check(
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
        residual=res,
        triple=triple_point,
    )


def _triple_or_none(th: float, w: float, theta: float, mirrored: bool):
    if _head_on(th):
        return None, None
    what = f"triple point for theta={theta:.6g}, omega={w:.6g}"
    canon, q, times, res = _checked_triple(th, w, what)
    return canon, _public_triple(float(theta), w, mirrored, q, canon[2], times, res)


def dispersal_point(curve: Curve | str, theta: float, omega: float, miss: float) -> DispersalPoint:
    """The start on ``curve`` from which its two strategies both reach miss ``miss``."""
    curve = _parse_curve(curve)
    if not (math.isfinite(miss) and miss > 0.0):
        raise InvalidInputError(f"miss must be a finite number > 0, got {miss!r}")
    if miss > RANGE_MAX:
        raise InvalidInputError(f"miss {miss:g} exceeds {RANGE_MAX:g} turn radii")
    th, w, mirrored = _check(float(theta), float(omega))
    _canonical_curve(curve, mirrored)
    canon, _ = _triple_or_none(th, w, theta, mirrored)
    c = _finish(curve, theta, w, mirrored, th, np.array([float(miss)]), canon)
    return next(c.points())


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
    """
    curve = _parse_curve(curve)
    if not (isinstance(points, int) and 2 <= points <= 100_000):
        raise InvalidInputError(f"points must be an integer in [2, 100000], got {points!r}")
    th, w, mirrored = _check(float(theta), float(omega))
    canon_curve = _canonical_curve(curve, mirrored)
    canon, triple = _triple_or_none(th, w, theta, mirrored)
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
    return _finish(curve, theta, w, mirrored, th, targets, canon, triple)


def _parse_curve(curve: Curve | str) -> Curve:
    try:
        return Curve(str(curve).lower())
    except ValueError:
        names = ", ".join(c.value for c in Curve)
        raise InvalidInputError(f"unknown curve {curve!r}: expected one of {names}") from None
