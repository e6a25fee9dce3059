"""Closed-form arcs against direct numerical integration of the equations of motion (1)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from advisor.synthesis.kinematics import range_rate, relative_state, start_from_terminal
from advisor.synthesis.strategies import STRATEGIES

from helpers import integrate_polar, random_converging_states


@pytest.mark.parametrize("seed", range(4))
def test_strategy_arcs_match_solve_ivp_of_equations_1(seed):
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.5, 31)
    for x0, y0, th0, w in random_converging_states(rng, 6, r_max=4.0):
        for s in STRATEGIES:
            x, y, th = relative_state(x0, y0, th0, s.sigma1, w * s.sigma2, t)
            sol = integrate_polar(x0, y0, th0, s.sigma1, s.sigma2, w, t[-1], t_eval=t)
            r, phi, theta = sol.y
            assert np.allclose(np.hypot(x, y), r, rtol=0, atol=1e-9)
            assert np.allclose(x, r * np.sin(phi), rtol=0, atol=1e-9)
            assert np.allclose(y, r * np.cos(phi), rtol=0, atol=1e-9)
            assert np.allclose(th, theta, rtol=0, atol=1e-12)


@pytest.mark.parametrize(("sigma1", "sigma2"), [(0.0, 0.0), (0.0, 0.7), (-0.3, 0.0), (0.5, -0.25)])
def test_intermediate_and_zero_controls_match_solve_ivp(sigma1, sigma2):
    """Straight flight (rate 0) and partial turns use the same closed form, exact at 0."""
    x0, y0, th0, w = -0.7, 2.1, 2.4, 1.7
    t = np.linspace(0.0, 2.0, 21)
    x, y, _ = relative_state(x0, y0, th0, sigma1, w * sigma2, t)
    sol = integrate_polar(x0, y0, th0, sigma1, sigma2, w, t[-1], t_eval=t)
    r, phi, _ = sol.y
    assert np.allclose(x, r * np.sin(phi), atol=1e-9)
    assert np.allclose(y, r * np.cos(phi), atol=1e-9)


def test_range_rate_is_derivative_of_range():
    x0, y0, th0, w = 0.4, 1.3, 2.0, 0.6
    s = STRATEGIES[2]
    t = np.linspace(0.0, 1.0, 11)
    h = 1e-6
    x, y, th = relative_state(x0, y0, th0, s.sigma1, w * s.sigma2, t)
    xp, yp, _ = relative_state(x0, y0, th0, s.sigma1, w * s.sigma2, t + h)
    xm, ym, _ = relative_state(x0, y0, th0, s.sigma1, w * s.sigma2, t - h)
    numeric = (np.hypot(xp, yp) - np.hypot(xm, ym)) / (2 * h)
    assert np.allclose(range_rate(x, y, th), numeric, atol=1e-8)


def test_range_rate_is_papers_first_row():
    """ṙ = cos(θ - φ) - cos φ, (1)."""
    rng = np.random.default_rng(3)
    x, y = rng.normal(size=(2, 50))
    th = rng.uniform(0, 2 * math.pi, 50)
    phi = np.arctan2(x, y)
    assert np.allclose(range_rate(x, y, th), np.cos(th - phi) - np.cos(phi), atol=1e-14)


def test_backward_map_inverts_forward_motion():
    rng = np.random.default_rng(5)
    for x0, y0, th0, w in random_converging_states(rng, 20):
        for s in STRATEGIES:
            T = rng.uniform(0.1, 2.0)
            xT, yT, _ = relative_state(x0, y0, th0, s.sigma1, w * s.sigma2, T)
            q0 = start_from_terminal(yT + 1j * xT, th0, s.sigma1, w * s.sigma2, T)
            assert abs(q0 - (y0 + 1j * x0)) < 1e-12


def test_unit_turn_radius():
    """Lengths are in units of R1: at rate 1 a vehicle flies a circle of radius 1. Two vehicles
    starting together turning in opposite senses (RL, ω = 1) are 4 apart after half a turn;
    turning together (RR) they stay together."""
    x, y, _ = relative_state(0.0, 0.0, 0.0, 1.0, 1.0, math.pi)
    assert abs(x) < 1e-12 and abs(y) < 1e-12
    x, y, _ = relative_state(0.0, 0.0, 0.0, 1.0, -1.0, math.pi)
    assert math.isclose(math.hypot(x, y), 4.0, abs_tol=1e-12)
