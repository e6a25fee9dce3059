"""Unequal speeds: the family (max-rate pairs, the slower vehicle optionally switching to
straight flight) against an independent brute force, and the refusal beyond [0.25, 4]. The
paper proves constant max-rate turns optimal for equal speeds only; what they leave on the table
at ν ≠ 1 (``studies/speed_ratio_shortfall.py``) is what the switch recovers; the wide evidence
is ``studies/unequal_speed_controls.py`` and ``docs/unequal_speeds.md``."""

from __future__ import annotations

import math

import numpy as np
import pytest

from advisor import InvalidInputError, solve
from advisor.synthesis.optimal import SPEED_RATIO_MAX, SPEED_RATIO_MIN

from helpers import conflict_states
from reference_ocp import best_piecewise_control, miss_of_controls

NOISE = 1e-9


def _crossing(states, min_deg=90.0):
    """The states whose heading difference |θ| is at least ``min_deg``."""
    return [s for s in states if abs(math.remainder(s[2], 2 * math.pi)) >= math.radians(min_deg)]


def _best_max_rate(x, y, th, w, nu):
    """The best of RR, LL, RL, LR by the independent reference evaluation."""
    return max(miss_of_controls(x, y, th, w, [(a, b)], [], nu) for a in (-1, 1) for b in (-1, 1))


def _reference_miss(x, y, th, w, nu, s):
    """The solution's maneuver (with its switch) scored by the independent reference code."""
    a, b = s.strategy.sigma1, s.strategy.sigma2
    if s.switch is None:
        return miss_of_controls(x, y, th, w, [(a, b)], [], nu)
    after = (0, b) if s.switch.vehicle == 1 else (a, 0)
    return miss_of_controls(x, y, th, w, [(a, b), after], [s.switch.time], nu)


def _never_beaten(states, nu, starts):
    for i, (x, y, th, w) in enumerate(states):
        s = solve(x, y, th, w, speed_ratio=nu)
        bf = best_piecewise_control(x, y, th, w, segments=3, starts=starts, seed=i, nu=nu)
        assert bf.miss <= s.miss + NOISE, (nu, x, y, th, w, bf.miss, s.miss)
        # the miss is that of a real maneuver, by code that shares nothing with the solver
        assert abs(_reference_miss(x, y, th, w, nu, s) - s.miss) < 1e-7


def test_near_parallel_starts_need_the_switch():
    """Constant max-rate turns are *not* optimal everywhere at ν ≠ 1: when the pair is nearly
    co-directional and closes slowly (overtaking) the best constant pair falls far short of the
    brute force; the slower vehicle's switch to straight flight recovers all of it."""
    # ν = 0.95: vehicle 1 overtakes the slower vehicle 2 (θ = -0.9°); max-rate LR misses by 1.853,
    # the 3-segment brute force reaches 2.660 (+44 %), so does LR with vehicle 2 going straight.
    x, y, th, w, nu = 0.0849, 2.6674, 6.2681, 3.3333, 0.95
    s = solve(x, y, th, w, speed_ratio=nu)
    bf = best_piecewise_control(x, y, th, w, segments=3, starts=10, seed=0, nu=nu)
    assert abs(_best_max_rate(x, y, th, w, nu) - 1.8531) < 1e-4
    assert bf.miss > 1.4 * 1.8531
    assert s.switch is not None and s.switch.vehicle == 2  # the slower one
    assert bf.miss <= s.miss + NOISE and s.miss - bf.miss < 1e-3 * s.miss
    assert abs(_reference_miss(x, y, th, w, nu, s) - s.miss) < 1e-7
    # ν = 1/0.9, θ = 1.7°: vehicle 1 (now the slower) at a constant third of its rate beats the
    # best constant pair by 3.3e-4 R1; vehicle 1 going straight after a short turn does better.
    x, y, th, w, nu = 0.028855, -1.988134, 0.029109, 2.306736, 1.0 / 0.9
    s = solve(x, y, th, w, speed_ratio=nu)
    bf = best_piecewise_control(x, y, th, w, segments=1, starts=8, seed=0, nu=nu)
    assert bf.miss - _best_max_rate(x, y, th, w, nu) > 3e-4
    assert s.switch is not None and s.switch.vehicle == 1
    assert s.miss >= bf.miss - NOISE


def test_switching_turn_at_a_crossing():
    """ν = 0.8 (vehicle 2 slower and 3.7 times as agile), θ = 98°: the brute force's
    turn-straight control beats every constant strategy by 8 % (the reason [0.9, 1.111] was the
    old supported range); the family now finds it."""
    x, y, th, w, nu = -0.1228, 1.8196, 1.7149, 3.7309, 0.8
    bf = best_piecewise_control(x, y, th, w, segments=3, starts=10, seed=0, nu=nu)
    assert bf.miss > 1.08 * _best_max_rate(x, y, th, w, nu)
    s = solve(x, y, th, w, speed_ratio=nu)
    assert s.switch is not None and s.switch.vehicle == 2
    assert bf.miss <= s.miss + NOISE and s.miss - bf.miss < 1e-3 * s.miss
    assert abs(_reference_miss(x, y, th, w, nu, s) - s.miss) < 1e-7


@pytest.mark.parametrize("nu", [SPEED_RATIO_MIN, SPEED_RATIO_MAX])
def test_range_ends_crossing_fast_subset(nu):
    omega = (1.5, 4.0) if nu < 1 else (0.25, 0.67)  # the slower vehicle is the agile one
    states = _crossing(conflict_states(np.random.default_rng(3), 8, nu, omega))[:2]
    _never_beaten(states, nu, starts=8)


@pytest.mark.slow
@pytest.mark.parametrize("nu", [SPEED_RATIO_MIN, SPEED_RATIO_MAX])
@pytest.mark.parametrize("agile", [True, False])
def test_range_ends_crossing(nu, agile):
    """Crossing at 90° or more, no better control than the family's is found at either end of
    the range."""
    omega = ((1.5, 4.0) if nu < 1 else (0.25, 0.67)) if agile else (0.25, 4.0)
    states = _crossing(conflict_states(np.random.default_rng(int(agile) + 10), 60, nu, omega))
    _never_beaten(states[:20], nu, 10)


def test_ratio_checks():
    for nu in (0.0, -1.0, math.nan, 0.2, 4.5):
        with pytest.raises(InvalidInputError, match=r"speed_ratio|speed ratio"):
            solve(-0.2, 1.5, 2.5, 1.2, speed_ratio=nu)
    for nu in (0.25, 0.59, 0.95, 4.0):
        assert solve(-0.2, 1.5, 2.5, 1.2, speed_ratio=nu).speed_ratio == nu
