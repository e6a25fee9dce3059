"""Unequal speeds: what constant max-rate turns are worth there (brute force), and the refusal
beyond. The paper proves them optimal for equal speeds only; ``studies/speed_ratio_shortfall.py``
prints the measured shortfall by speed ratio and crossing angle."""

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


def _never_beaten(states, nu, starts):
    for i, (x, y, th, w) in enumerate(states):
        s = solve(x, y, th, w, speed_ratio=nu)
        bf = best_piecewise_control(x, y, th, w, segments=3, starts=starts, seed=i, nu=nu)
        assert bf.miss <= s.miss + NOISE, (nu, x, y, th, w, bf.miss, s.miss)
        assert bf.miss >= s.miss - 1e-6  # the search found the optimum itself


def test_near_parallel_starts_lose_to_partial_turns():
    """Within the supported range, constant max-rate turns are *not* optimal everywhere: when the
    pair is nearly co-directional (|θ| < 5°) and closes slowly (overtaking), a gentler turn
    reaches the closest approach farther apart. Golden values from the brute-force search."""
    # ν = 0.95: vehicle 1 overtakes the slower vehicle 2 (θ = -0.9°); max-rate LR misses by 1.853,
    # vehicle 2 turning at 11 % of its rate first gives 2.660 (+44 %).
    x, y, th, w, nu = 0.0849, 2.6674, 6.2681, 3.3333, 0.95
    s = solve(x, y, th, w, speed_ratio=nu)
    bf = best_piecewise_control(x, y, th, w, segments=3, starts=10, seed=0, nu=nu)
    assert abs(s.miss - _best_max_rate(x, y, th, w, nu)) < 1e-9
    assert abs(s.miss - 1.8531) < 1e-4
    assert bf.miss > 1.4 * s.miss
    # ν = 1/0.9, θ = 1.7°: vehicle 1 at a constant third of its rate beats LR by 3.3e-4 R1 —
    # small, but not zero (found by the slow test of an earlier version of this file).
    x, y, th, w, nu = 0.028855, -1.988134, 0.029109, 2.306736, SPEED_RATIO_MAX
    s = solve(x, y, th, w, speed_ratio=nu)
    bf = best_piecewise_control(x, y, th, w, segments=1, starts=8, seed=0, nu=nu)
    assert abs(s.miss - _best_max_rate(x, y, th, w, nu)) < 1e-9
    assert bf.miss - s.miss > 3e-4 and abs(bf.controls[0][1]) > 0.999 > abs(bf.controls[0][0])


def test_beyond_the_range_switching_turns_do_better():
    """Why the refusal: at ν = 0.8 (vehicle 2 slower and 3.7 times as agile) a conflict
    geometry where a turn-straight-turn control beats every constant strategy by 8 %."""
    x, y, th, w, nu = -0.1228, 1.8196, 1.7149, 3.7309, 0.8
    from advisor.synthesis.closest_approach import first_cpa

    best = max(first_cpa(x, y, th, a, w * b, nu, 1e7)[1] for a, b in
               ((1, 1), (-1, -1), (1, -1), (-1, 1)))  # fmt: skip
    bf = best_piecewise_control(x, y, th, w, segments=3, starts=10, seed=0, nu=nu)
    assert bf.miss > 1.08 * best
    with pytest.raises(InvalidInputError, match=r"speed ratio 0\.8 is outside"):
        solve(x, y, th, w, speed_ratio=nu)


@pytest.mark.parametrize("nu", [SPEED_RATIO_MIN, SPEED_RATIO_MAX])
def test_range_ends_crossing_fast_subset(nu):
    omega = (1.5, 4.0) if nu < 1 else (0.25, 0.67)  # the slower vehicle is the agile one
    states = _crossing(conflict_states(np.random.default_rng(3), 8, nu, omega))[:2]
    _never_beaten(states, nu, starts=8)


@pytest.mark.slow
@pytest.mark.parametrize("nu", [SPEED_RATIO_MIN, SPEED_RATIO_MAX])
@pytest.mark.parametrize("agile", [True, False])
def test_range_ends_crossing(nu, agile):
    """Crossing at 90° or more, no better control is found at either end of the range (at
    ν = 0.8 one is, at θ = 98°: the test above)."""
    omega = ((1.5, 4.0) if nu < 1 else (0.25, 0.67)) if agile else (0.25, 4.0)
    states = _crossing(conflict_states(np.random.default_rng(int(agile) + 10), 60, nu, omega))
    _never_beaten(states[:20], nu, 10)


def test_ratio_checks():
    for nu in (0.0, -1.0, math.nan, 0.85, 1.2):
        with pytest.raises(InvalidInputError, match=r"speed_ratio|speed ratio"):
            solve(-0.2, 1.5, 2.5, 1.2, speed_ratio=nu)
    s = solve(-0.2, 1.5, 2.5, 1.2, speed_ratio=0.95)
    assert s.speed_ratio == 0.95
