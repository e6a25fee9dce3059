"""The certified first-root search: against ODE event location, mpmath, and adversarial cases
where a fixed-step search would skip the first closest approach."""

from __future__ import annotations

import math

import mpmath as mp
import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from advisor.synthesis.closest_approach import NO_ROOT, NOT_CONVERGING, OK, first_cpa
from advisor.synthesis.kinematics import relative_position_inertial, relative_state
from advisor.synthesis.strategies import STRATEGIES

from helpers import ivp_first_cpa, random_converging_states


def g_dense(x0, y0, th0, s1, s2, t):
    """r ṙ on a grid, from the closed form (independent of the kernel's phasor algebra)."""
    d = relative_position_inertial(x0, y0, th0, s1, s2, t)
    v = np.exp(1j * (th0 + s2 * t)) - np.exp(1j * s1 * t)
    return (d * np.conj(v)).real


@pytest.mark.parametrize("seed", range(3))
def test_matches_event_location_on_equations_1(seed):
    rng = np.random.default_rng(100 + seed)
    for x0, y0, th0, w in random_converging_states(rng, 8):
        for s in STRATEGIES:
            T, r, st = first_cpa(x0, y0, th0, s.sigma1, w * s.sigma2, 1.0, 1e6)
            ref = ivp_first_cpa(x0, y0, th0, s.sigma1, s.sigma2, w)
            assert st == OK and ref is not None
            assert abs(T - ref[0]) < 1e-8, (x0, y0, th0, w, s)
            assert abs(r - ref[1]) < 1e-9


def test_converges_to_1e12_against_mpmath():
    mp.mp.dps = 40
    rng = np.random.default_rng(7)
    worst_t = worst_r = 0.0
    for x0, y0, th0, w in random_converging_states(rng, 25):
        for s in STRATEGIES:
            s1, s2 = float(s.sigma1), w * s.sigma2
            T, r, st = first_cpa(x0, y0, th0, s1, s2, 1.0, 1e6)
            assert st == OK

            def g(t, s1=s1, s2=s2, x0=x0, y0=y0, th0=th0):
                d = (
                    mp.mpc(y0, x0)
                    + mp.expj(th0) * (mp.expj(s2 * t) - 1) / (1j * s2)
                    - (mp.expj(s1 * t) - 1) / (1j * s1)
                )
                v = mp.expj(th0 + s2 * t) - mp.expj(s1 * t)
                return mp.re(d * mp.conj(v)), abs(d)

            t_true = mp.findroot(lambda t, g=g: g(t)[0], (T - 1e-7, T + 1e-7), solver="anderson")
            worst_t = max(worst_t, abs(float(t_true) - T))
            worst_r = max(worst_r, abs(float(g(t_true)[1]) - r))
    assert worst_t < 1e-12
    assert worst_r < 1e-14


def test_first_root_is_first_on_a_dense_grid():
    """No sign change of r ṙ before the returned T, on a grid 1000 times finer than T."""
    rng = np.random.default_rng(11)
    for x0, y0, th0, w in random_converging_states(rng, 60, r_max=8.0):
        for s in STRATEGIES:
            s1, s2 = float(s.sigma1), w * s.sigma2
            T, _, st = first_cpa(x0, y0, th0, s1, s2, 1.0, 1e6)
            assert st == OK
            t = np.linspace(0.0, T * (1 - 1e-9), 4000)
            assert np.all(g_dense(x0, y0, th0, s1, s2, t) < 0.0)
            # and it is a root: just after T the range opens
            assert g_dense(x0, y0, th0, s1, s2, np.array([T * (1 + 1e-7) + 1e-12]))[0] > 0.0


def _find_bump(rng):
    """A state whose r ṙ has a local maximum (a bump) before its first root."""
    while True:
        x0, y0, th0, w = random_converging_states(rng, 1, r_max=6.0)[0]
        s = STRATEGIES[rng.integers(4)]
        s1, s2 = float(s.sigma1), w * s.sigma2
        t = np.linspace(0.0, 12.0, 4001)
        g = g_dense(x0, y0, th0, s1, s2, t)
        first = int(np.argmax(g >= 0.0))
        seg = g[: first + 1]
        inner = np.flatnonzero((seg[1:-1] > seg[:-2]) & (seg[1:-1] >= seg[2:])) + 1
        if first > 0 and inner.size:
            return x0, y0, th0, s1, s2, t[inner[0]], t[first]


def _bump_peak(x0, y0, th0, s1, s2, t_bump, half_width):
    t = np.linspace(max(0.0, t_bump - half_width), t_bump + half_width, 4001)
    g = g_dense(x0, y0, th0, s1, s2, t)
    k = int(np.argmax(g))
    if k in (0, t.size - 1):
        return None, None  # no interior maximum any more
    # refine: the true peak may lie between samples (and be above zero when they are not)
    res = minimize_scalar(
        lambda tt: -g_dense(x0, y0, th0, s1, s2, np.array([tt]))[0],
        bounds=(t[k - 1], t[k + 1]),
        method="bounded",
        options={"xatol": 1e-13},
    )
    return float(-res.fun), float(res.x)


PEAK = 1e-10


def test_near_tangency_is_neither_skipped_nor_invented():
    """Adversarial: r ṙ rises to just below (or just above) zero and falls back before the
    real closest approach. Shift the start until the bump's peak is at ∓1e-10, then check
    that the kernel returns the late root below and the thin early root above. A search
    stepping on the fastest frequency alone skips such a root (so did scipy's event location
    at its default step, see helpers.ivp_first_cpa)."""
    rng = np.random.default_rng(2)
    done = 0
    for _ in range(200):
        x0, y0, th0, s1, s2, t_bump, t_root = _find_bump(rng)
        hw = 0.25 * (t_root - t_bump)
        p0, _ = _bump_peak(x0, y0, th0, s1, s2, t_bump, hw)
        if p0 is None:
            continue
        hi = None
        for k in (0.01, 0.03, 0.1, 0.3):
            for dx, dy in ((k, 0), (-k, 0), (0, k), (0, -k)):
                p, _ = _bump_peak(x0 + dx, y0 + dy, th0, s1, s2, t_bump, hw)
                if p is not None and p > 0:
                    hi = (dx, dy)
                    break
            if hi:
                break
        if hi is None:
            continue

        def crossing(target, hi=hi, x0=x0, y0=y0, th0=th0, s1=s1, s2=s2, t_bump=t_bump, hw=hw):
            """Offset fraction where the bump's peak crosses ``target`` (bisection)."""
            lo_f, hi_f = 0.0, 1.0
            for _ in range(80):
                mid = 0.5 * (lo_f + hi_f)
                p, _ = _bump_peak(x0 + mid * hi[0], y0 + mid * hi[1], th0, s1, s2, t_bump, hw)
                if p is None:
                    return None
                if p < target:
                    lo_f = mid
                else:
                    hi_f = mid
            return lo_f, hi_f

        # peaks at about ∓1e-10: far above rounding (~1e-15), yet a bump only ~1e-5 wide
        cb, ca = crossing(-PEAK), crossing(PEAK)
        if cb is None or ca is None:
            continue
        xb, yb = x0 + cb[0] * hi[0], y0 + cb[0] * hi[1]
        xa, ya = x0 + ca[1] * hi[0], y0 + ca[1] * hi[1]
        p_b, t_pb = _bump_peak(xb, yb, th0, s1, s2, t_bump, hw)
        p_a, t_pa = _bump_peak(xa, ya, th0, s1, s2, t_bump, hw)
        if p_b is None or p_a is None or not (-2 * PEAK < p_b < 0 < p_a < 2 * PEAK):
            continue
        zero = np.zeros(1)
        g0 = max(g_dense(xb, yb, th0, s1, s2, zero)[0], g_dense(xa, ya, th0, s1, s2, zero)[0])
        if g0 >= 0:
            continue  # the shift carried the start out of the converging half-plane
        below = first_cpa(xb, yb, th0, s1, s2, 1.0, 1e6)
        above = first_cpa(xa, ya, th0, s1, s2, 1.0, 1e6)
        # just below: no early root; the kernel passes the bump and finds the late root
        assert below[2] == OK and below[0] > t_pb + 1e-3
        t = np.linspace(0.0, below[0] * (1 - 1e-9), 20001)
        assert np.all(g_dense(xb, yb, th0, s1, s2, t) < 0)
        # just above: the early root, within the thin bump, is the one returned
        assert above[2] == OK and abs(above[0] - t_pa) < 1e-2
        done += 1
        if done >= 3:
            break
    assert done >= 3, "could not construct near-tangent cases"


def test_diverging_start_is_not_admissible():
    # vehicle 2 behind-right, flying away: ṙ(0) > 0
    assert first_cpa(1.0, -1.0, 0.5, 1.0, 1.0, 1.0, 1e6)[2] == NOT_CONVERGING
    # on the zero range-rate line (ṙ = 0 exactly): not converging either
    th = 2.0
    phi = th / 2
    assert first_cpa(math.sin(phi), math.cos(phi), th, 1.0, -1.0, 1.0, 1e6)[2] == NOT_CONVERGING


def test_horizon_reports_no_root():
    x0, y0, th0 = -0.2, 3.0, 3.0
    T, _, st = first_cpa(x0, y0, th0, 1.0, 1.0, 1.0, 1e6)
    assert st == OK
    assert first_cpa(x0, y0, th0, 1.0, 1.0, 1.0, 0.5 * T)[2] == NO_ROOT


def test_straight_flight_has_the_textbook_closest_approach():
    """Both straight (rates 0): t* = -Re(d0 v̄)/|v|², exactly."""
    rng = np.random.default_rng(4)
    for _ in range(50):
        x0, y0 = rng.uniform(-5, 5, 2)
        th0 = rng.uniform(0.1, 2 * math.pi - 0.1)
        d0 = y0 + 1j * x0
        v = np.exp(1j * th0) - 1.0
        t_star = -(d0 * np.conj(v)).real / abs(v) ** 2
        T, r, st = first_cpa(x0, y0, th0, 0.0, 0.0, 1.0, 1e6)
        if t_star <= 0:
            assert st == NOT_CONVERGING
            continue
        assert st == OK
        assert abs(T - t_star) < 1e-12 * max(1.0, t_star)
        assert abs(r - abs(d0 + v * t_star)) < 1e-12


@pytest.mark.parametrize(("s1", "s2"), [(0.0, 1.3), (-1.0, 0.0), (0.0, -0.4)])
def test_one_vehicle_straight_matches_solve_ivp(s1, s2):
    rng = np.random.default_rng(9)
    for x0, y0, th0, _ in random_converging_states(rng, 10):
        T, r, st = first_cpa(x0, y0, th0, s1, s2, 1.0, 1e6)
        ref = ivp_first_cpa(x0, y0, th0, s1, s2, 1.0)
        assert st == OK and ref is not None
        assert abs(T - ref[0]) < 1e-8 and abs(r - ref[1]) < 1e-9


def test_unequal_speed_matches_closed_form_minimum():
    """With a speed ratio ν the kernel's miss is the first local minimum of |d(t)|."""
    x0, y0, th0 = -0.5, 2.0, 2.6
    for nu in (0.5, 0.8, 1.25, 2.0):
        T, r, st = first_cpa(x0, y0, th0, 1.0, 0.7, nu, 1e6)
        assert st == OK
        t = np.linspace(0, T * 1.5, 300_001)
        d = relative_position_inertial(x0, y0, th0, 1.0, 0.7, t, nu)
        k = int(np.argmax(np.diff(np.abs(d)) > 0))
        assert abs(t[k] - T) < 2 * (t[1] - t[0])
        assert abs(abs(d[k]) - r) < 1e-9


def test_body_frame_and_inertial_frame_give_the_same_range():
    x0, y0, th0 = 0.3, 1.5, 2.2
    t = np.linspace(0, 2, 9)
    x, y, _ = relative_state(x0, y0, th0, -1.0, 0.6, t)
    d = relative_position_inertial(x0, y0, th0, -1.0, 0.6, t)
    assert np.allclose(np.hypot(x, y), np.abs(d), atol=1e-14)


@pytest.mark.parametrize("tiny", [1e-17, 1e-14, 1e-12, 1e-9, 1e-6, -1e-13])
@pytest.mark.parametrize(("s1", "which"), [(1.0, 2), (-0.6, 2), (1.3, 1)])
def test_a_tiny_turn_rate_is_searched_as_well_as_straight_flight(tiny, s1, which):
    """A rate of 1e-14 (a roll-out's tail) put the other vehicle's turn on the trigonometric
    bound with amplitudes ~1/|s|: 200 000 tiny steps (14 ms) and a false NO_ROOT. Against the
    ODE integration of (1): the same closest approach as the integrator finds, within its
    accuracy, in well under a millisecond."""
    import time

    rng = np.random.default_rng(31)
    for x0, y0, th0, _ in random_converging_states(rng, 6):
        a, b = (s1, tiny) if which == 2 else (tiny, s1)
        first_cpa(x0, y0, th0, a, b, 1.0, 1e7)
        t0 = time.perf_counter()
        T, r, st = first_cpa(x0, y0, th0, a, b, 1.0, 1e7)
        dt = time.perf_counter() - t0
        ref = ivp_first_cpa(x0, y0, th0, a, b, 1.0)
        assert st == OK and ref is not None
        assert abs(T - ref[0]) < 1e-8 and abs(r - ref[1]) < 1e-9
        assert dt < 5e-3, dt
