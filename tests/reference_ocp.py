"""A general numerical optimal-control solve of the same problem, independent of ``advisor``.

Controls: K piecewise-constant segments (σ1_k, σ2_k) ∈ [-1, 1]², K - 1 free switch times; the
last segment lasts until the closest approach. The miss of a control is r at the first t > 0
with ṙ = 0 (conditions (2)-(3)), found by sampling r ṙ on a fine grid along exact arcs and
refining the first sign change with Brent's method. The best control is searched with
Nelder-Mead from many starts (random, and the four constant strategies perturbed).

Used by the brute-force tests and as the baseline of ``benchmarks/bench_synthesis.py``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, minimize

HORIZON = 25.0  # non-dimensional time searched for a closest approach after the last switch
GRID = 2e-3  # sampling step of r ṙ (roots closer than this to each other may be missed)


def _arc(s: float, t: np.ndarray) -> np.ndarray:
    h = 0.5 * s * t
    return np.exp(1j * h) * t * np.sinc(h / np.pi)


def _segment(p, psi1, psi2, s1, s2, w, t, nu=1.0):
    """Relative position d and velocity v along one constant-control segment (inertial);
    ``nu`` is vehicle 2's speed over vehicle 1's."""
    d = p + nu * np.exp(1j * psi2) * _arc(w * s2, t) - np.exp(1j * psi1) * _arc(s1, t)
    v = nu * np.exp(1j * (psi2 + w * s2 * t)) - np.exp(1j * (psi1 + s1 * t))
    return d, v


def miss_of_controls(x0, y0, theta0, omega, controls, durations, nu=1.0) -> float:
    """Miss distance of a piecewise-constant control; 0 if no closest approach is found."""
    p = complex(y0, x0)
    psi1, psi2 = 0.0, theta0
    n = len(controls)
    for k, (s1, s2) in enumerate(controls):
        last = k == n - 1
        dur = HORIZON if last else durations[k]
        if dur <= 0.0:
            continue
        t = np.linspace(0.0, dur, max(3, math.ceil(dur / GRID) + 1))
        d, v = _segment(p, psi1, psi2, s1, s2, omega, t, nu)
        g = (d * np.conj(v)).real
        if k == 0 and g[0] >= 0.0:
            return float(abs(p))  # not converging: the maneuver ends at once
        hit = np.flatnonzero(g >= 0.0)
        if hit.size:
            j = hit[0]
            if j == 0:
                return float(abs(d[0]))

            def gf(tt, p=p, psi1=psi1, psi2=psi2, s1=s1, s2=s2):
                dd, vv = _segment(p, psi1, psi2, s1, s2, omega, np.array([tt]), nu)
                return float((dd * np.conj(vv)).real[0])

            tr = brentq(gf, t[j - 1], t[j], xtol=1e-14, rtol=1e-14)
            dd, _ = _segment(p, psi1, psi2, s1, s2, omega, np.array([tr]), nu)
            return float(abs(dd[0]))
        p = d[-1]
        psi1 += s1 * dur
        psi2 += omega * s2 * dur
    return 0.0


@dataclass
class OcpResult:
    miss: float
    controls: list[tuple[float, float]]
    durations: list[float]
    evaluations: int


def _decode(z: np.ndarray, segments: int, t_scale: float):
    u = np.tanh(z[: 2 * segments]).reshape(segments, 2)
    durations = t_scale * (1.0 + np.tanh(z[2 * segments :]))  # each in (0, 2 t_scale)
    return [tuple(map(float, c)) for c in u], list(map(float, durations))


def best_piecewise_control(
    x0: float,
    y0: float,
    theta0: float,
    omega: float,
    *,
    segments: int = 3,
    starts: int = 24,
    seed: int = 0,
    max_evals: int = 600,
    corners: bool = True,
    nu: float = 1.0,
) -> OcpResult:
    """Largest miss over piecewise-constant controls with ``segments`` segments.

    ``corners`` adds the four constant max-rate strategies (and perturbations) to the starts.
    """
    rng = np.random.default_rng(seed)
    n_dur = segments - 1
    t_scale = 0.5
    evals = 0

    def f(z):
        nonlocal evals
        evals += 1
        controls, durations = _decode(z, segments, t_scale)
        return -miss_of_controls(x0, y0, theta0, omega, controls, durations, nu)

    inits = []
    big = 3.0  # tanh(3) ≈ 0.995: near the max-rate corners
    for s1, s2 in ((1, 1), (-1, -1), (1, -1), (-1, 1)) if corners else ():
        base = np.concatenate([np.tile([s1 * big, s2 * big], segments), np.zeros(n_dur)])
        inits.append(base)
        inits.append(base + rng.normal(0, 0.5, base.size))
    while len(inits) < starts:
        inits.append(rng.normal(0, 1.5, 2 * segments + n_dur))
    best = None
    for z0 in inits:
        res = minimize(
            f,
            z0,
            method="Nelder-Mead",
            options={"maxfev": max_evals, "xatol": 1e-8, "fatol": 1e-12},
        )
        if best is None or res.fun < best.fun:
            best = res
    controls, durations = _decode(best.x, segments, t_scale)
    return OcpResult(-float(best.fun), controls, durations, evals)
