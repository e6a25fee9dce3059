"""Independent reference implementations used by the tests (not by the product)."""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp


def polar_rhs(t, s, sigma1, sigma2, omega):
    """The paper's equations of motion (1) in (r, φ, θ)."""
    r, phi, theta = s
    return [
        -math.cos(phi) + math.cos(theta - phi),
        -sigma1 + (math.sin(phi) + math.sin(theta - phi)) / r,
        -sigma1 + omega * sigma2,
    ]


def integrate_polar(
    x0, y0, theta0, sigma1, sigma2, omega, t_end, t_eval=None, events=None, max_step=np.inf
):
    r0 = math.hypot(x0, y0)
    phi0 = math.atan2(x0, y0)
    return solve_ivp(
        polar_rhs,
        (0.0, t_end),
        [r0, phi0, theta0],
        args=(sigma1, sigma2, omega),
        method="DOP853",
        rtol=1e-12,
        atol=1e-13,
        t_eval=t_eval,
        events=events,
        dense_output=False,
        max_step=max_step,
    )


def ivp_first_cpa(x0, y0, theta0, sigma1, sigma2, omega, t_end=60.0):
    """First closest approach by ODE integration of (1) with event location on ṙ = 0.

    Event location only sees sign changes between steps, so the step is capped at 2e-3: a
    thinner bump of ṙ above zero would be skipped (a test found one that the default
    step size skipped; the kernel did not).
    """

    def rdot(t, s, *_):
        return -math.cos(s[1]) + math.cos(s[2] - s[1])

    rdot.terminal = True
    rdot.direction = 1.0
    sol = integrate_polar(x0, y0, theta0, sigma1, sigma2, omega, t_end, events=rdot, max_step=2e-3)
    if not sol.t_events[0].size:
        return None
    return float(sol.t_events[0][0]), float(sol.y_events[0][0][0])


def random_converging_states(rng: np.random.Generator, n: int, r_max: float = 5.0):
    """(x, y, θ, ω) with ṙ(0) < 0, ω log-uniform in [1/4, 4]."""
    out = []
    while len(out) < n:
        r = rng.uniform(0.05, r_max)
        phi = rng.uniform(-math.pi, math.pi)
        th = rng.uniform(0.0, 2.0 * math.pi)
        w = math.exp(rng.uniform(math.log(0.25), math.log(4.0)))
        if math.cos(th - phi) - math.cos(phi) < -1e-3:
            out.append((r * math.sin(phi), r * math.cos(phi), th, w))
    return out


def conflict_states(rng: np.random.Generator, n: int, nu: float, omega_range=(0.25, 4.0)):
    """Converging starts (x, y, θ, ω) 1-6 turn radii R1 apart whose straight-line miss at speed
    ratio ν is below one R1; ω log-uniform in ``omega_range``."""
    out = []
    while len(out) < n:
        r = rng.uniform(1.0, 6.0)
        ph = rng.uniform(-math.pi, math.pi)
        th = rng.uniform(0, 2 * math.pi)
        w = math.exp(rng.uniform(*np.log(omega_range)))
        q = complex(r * math.cos(ph), r * math.sin(ph))
        v = nu * complex(math.cos(th), math.sin(th)) - 1
        t = -(q * v.conjugate()).real / abs(v) ** 2
        if t > 0 and abs(q + v * t) < 1.0:
            out.append((q.imag, q.real, th, w))
    return out
