"""Reproducers of the dispersal audit (issue 10): requests refused although the point exists.

Every expected value here is checked from outside the code under test: the paper's equations
of motion (1) are integrated with scipy's ``solve_ivp`` (DOP853) under the constant max-rate
controls of each strategy, with an event at the first ṙ = 0. A dispersal point must have ṙ < 0
at the start (condition (3) then holds up to that first zero), its two strategies' misses equal
to the requested one at the times reported, and no other strategy doing better; at a triple
point all three misses are equal. The start positions the audit quoted are compared as well.

The defects: the continuation (``advisor.synthesis.continuation``) converged to a neighbouring
intersection of the loci (another root of the same equations, a fraction of a percent away,
from which the RL path closes and opens again before T_RL, violating (3)) and the direct
cross-check then refused the request; which root it reached depended on the number of points
asked for.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from advisor import Strategy, dispersal_curve, dispersal_point, triple_point

CONTROLS = {"RR": (1, 1), "LL": (-1, -1), "RL": (1, -1), "LR": (-1, 1)}


def first_closest_approach(x0, y0, theta0, omega, strategy):
    """(ṙ(0), T, r_T) of ``strategy`` from (x0, y0): the paper's (1), first ṙ = 0.

    Independent of the product: polar coordinates (r, φ, θ) with x = r sin φ, y = r cos φ and
    tolerances scaled by the initial range (the triple points here are 1e-7 radii away). The
    integrator's event only sees sign changes of ṙ between its steps, and where ṙ is small it
    can step over a pair of zeros; so ṙ is also sampled densely (the integrator's interpolant)
    up to the event, and the first zero there is refined by brentq.
    """
    s1, s2 = CONTROLS[strategy]
    r0, phi0 = math.hypot(x0, y0), math.atan2(x0, y0)

    def rhs(t, u):
        r, phi, th = u
        return [
            -math.cos(phi) + math.cos(th - phi),
            -s1 + (math.sin(phi) + math.sin(th - phi)) / r,
            -s1 + omega * s2,
        ]

    def rdot(t, u):
        return -math.cos(u[1]) + math.cos(u[2] - u[1])

    rdot.terminal = True
    rdot.direction = 1.0
    sol = solve_ivp(
        rhs,
        (0.0, 8.0 * math.pi * (1.0 + 1.0 / omega)),
        [r0, phi0, theta0],
        method="DOP853",
        rtol=1e-13,
        atol=[1e-15 * r0, 1e-13, 1e-13],
        events=rdot,
        dense_output=True,
    )
    assert sol.t_events[0].size == 1, f"{strategy}: no closest approach found"
    T = float(sol.t_events[0][0])
    ts = np.linspace(0.0, T, 20001)[1:-1]
    u = sol.sol(ts)
    rd = -np.cos(u[1]) + np.cos(u[2] - u[1])
    up = np.flatnonzero(rd >= 0.0)
    if up.size:  # an earlier closest approach, stepped over
        k = int(up[0])
        lo = ts[k - 1] if k else 0.0
        T = brentq(lambda t: rdot(t, sol.sol(t)), lo, ts[k], xtol=1e-16, rtol=1e-15)
    return rdot(0.0, [r0, phi0, theta0]), T, float(sol.sol(T)[0])


def assert_ties(x, y, theta, omega, miss, times, rel=1e-9):
    """The strategies of ``times`` reach ``miss`` at those times from (x, y); none does better.

    Returns the directly integrated results of all four strategies.
    """
    res = {s: first_closest_approach(x, y, theta, omega, s) for s in CONTROLS}
    assert res["RR"][0] < 0.0, "not a converging start: condition (3) fails at t = 0"
    for s, t in times.items():
        _, t_direct, r_direct = res[str(s)]
        assert r_direct == pytest.approx(miss, rel=rel), s
        assert t_direct == pytest.approx(t, rel=rel), s
    for s in CONTROLS:
        assert res[s][2] <= miss * (1.0 + rel), f"{s} does better than the tie"
    return res


# --- 1. RL curves refused, and dependent on the number of points ---------------------------------


def test_rl_ll_point_theta_01_omega_4_exists():
    """The audit's point: refused before, with a message blaming condition (3)."""
    theta, omega, miss = 0.1, 4.0, 0.020113641133
    p = dispersal_point("rl-ll", theta, omega, miss)
    assert p.x == pytest.approx(-0.0011685876307741961, rel=1e-9)
    assert p.y == pytest.approx(0.020152905110291393, rel=1e-9)
    assert p.times[Strategy.RL] == pytest.approx(theta / (1.0 + omega), rel=1e-12)
    assert_ties(p.x, p.y, theta, omega, miss, p.times)


@pytest.mark.parametrize("points", [8, 50, 200, 1000])
def test_rl_ll_curve_theta_02_omega_10_for_any_number_of_points(points):
    """Worked with 8 or 50 points, refused with 200 or 1000; sampled points checked directly,
    including the misses at which 200 and 1000 points were refused."""
    theta, omega = 0.2, 10.0
    c = dispersal_curve("rl-ll", theta, omega, points=points)
    assert len(c) == points and np.all(np.diff(c.miss) > 0)
    steps = np.abs(np.diff(c.x + 1j * c.y))
    assert steps.max() < 10 * np.median(steps) + 1e-12  # one continuous curve
    picks = {0, points // 3, points - 1}
    for bad in (0.02015, 0.00405333):  # where 200 and 1000 points were refused
        picks.add(int(np.argmin(np.abs(c.miss - bad))))
    for i in sorted(picks):
        p = next(q for k, q in enumerate(c.points()) if k == i)
        assert_ties(p.x, p.y, theta, omega, p.miss, p.times)


@pytest.mark.parametrize(
    ("theta", "omega", "curve", "miss"),
    [
        (0.05, 4.0, "rl-ll", None),  # was refused "condition (3)" (tests/test_dispersal.py)
        (0.02, 4.0, "rl-ll", 3.739),  # Newton stalled at the rounding level of (22)
        (0.01, 7.0, "rl-ll", 2.0),
        (0.2, 0.001, "rl-rr", 1.8),
    ],
)
def test_small_theta_rl_curves_exist(theta, omega, curve, miss):
    c = dispersal_curve(curve, theta, omega, points=200)
    picks = {0, 100, 199}
    if miss is not None:
        picks.add(int(np.argmin(np.abs(c.miss - miss))))
    pts = list(c.points())
    for i in sorted(picks):
        p = pts[i]
        assert_ties(p.x, p.y, theta, omega, p.miss, p.times)


# --- 2. the triple point (and RR-LL) at θ0 = 0.02 ------------------------------------------------


@pytest.mark.parametrize("omega", [0.1, 7.0, 10.0])
def test_triple_point_theta_002_exists(omega):
    theta = 0.02
    tp = triple_point(theta, omega)
    assert set(tp.times) == {Strategy.RR, Strategy.LL, Strategy.RL}
    assert tp.times[Strategy.RL] == pytest.approx(theta / (1.0 + omega), rel=1e-12)
    assert_ties(tp.x, tp.y, theta, omega, tp.miss, tp.times, rel=1e-8)
    if omega == 10.0:
        assert tp.x == pytest.approx(-1.82035e-05, rel=1e-5)
        assert tp.y == pytest.approx(1.74728e-07, rel=1e-5)


def test_triple_point_theta_002_relabel_symmetry():
    """(θ0, ω) → (θ0, 1/ω) with RR and LL exchanged scales lengths and times by ω."""
    a, b = triple_point(0.02, 0.1), triple_point(0.02, 10.0)
    assert a.miss == pytest.approx(10.0 * b.miss, rel=1e-9)
    assert a.times[Strategy.LL] == pytest.approx(10.0 * b.times[Strategy.RR], rel=1e-9)
    assert a.times[Strategy.RR] == pytest.approx(10.0 * b.times[Strategy.LL], rel=1e-9)


@pytest.mark.parametrize("omega", [0.1, 7.0, 10.0])
def test_rr_ll_curve_theta_002_exists(omega):
    theta = 0.02
    c = dispersal_curve("rr-ll", theta, omega, points=30)
    assert c.triple is not None and c.miss[-1] == c.triple.miss
    pts = list(c.points())
    for p in (pts[0], pts[14], pts[-1]):
        assert_ties(p.x, p.y, theta, omega, p.miss, p.times, rel=1e-8)


@pytest.mark.parametrize(("theta", "omega"), [(0.02, 10.0), (0.1, 4.0), (0.2, 10.0), (2.0, 0.5)])
@pytest.mark.parametrize("curve", ["rr-ll", "rl-ll", "rl-rr"])
def test_curves_do_not_depend_on_the_number_of_points(theta, omega, curve):
    """Nested samplings give the same points: 8 and 50 on the RL curves (every 7th), 8 and 48
    on RR-LL (every 6th), and a single point asked for agrees.

    "The same" to 1e-6 in the times: the neighbouring roots the continuation used to reach are
    0.4 % to 3 % away. Far out on the RL curves at θ0 = 0.02 the spiral meets the RL circle
    almost tangentially, and double precision fixes the times there only to a few 1e-8
    relative (the misses of both strategies to 1e-14), so closer agreement is not a property of
    the computation.
    """
    few = dispersal_curve(curve, theta, omega, points=8)
    many = dispersal_curve(curve, theta, omega, points=50 if curve != "rr-ll" else 48)
    sub = slice(None, None, 7) if curve != "rr-ll" else slice(5, None, 6)
    assert np.allclose(few.miss, many.miss[sub], rtol=1e-14, atol=0)
    for s, t in few.times.items():
        assert np.allclose(t, many.times[s][sub], rtol=1e-6, atol=0), s
    p = dispersal_point(curve, theta, omega, float(few.miss[3]))
    for s, t in p.times.items():
        assert t == pytest.approx(float(few.times[s][3]), rel=1e-6), s
