"""Unequal speeds: where constant max-rate turns stay optimal (brute force), and the refusal
beyond. The paper proves optimality for equal speeds only."""

from __future__ import annotations

import math

import numpy as np
import pytest

from advisor import InvalidInputError, solve
from advisor.optimal import SPEED_RATIO_MAX, SPEED_RATIO_MIN

from reference_ocp import best_piecewise_control

NOISE = 1e-9


def conflict_states(rng, n, nu, omega_range):
    """Converging starts 1-6 turn radii away whose straight-line miss is below one radius."""
    out = []
    while len(out) < n:
        r, ph, th = (
            rng.uniform(1.0, 6.0),
            rng.uniform(-math.pi, math.pi),
            rng.uniform(0, 2 * math.pi),
        )
        w = math.exp(rng.uniform(*np.log(omega_range)))
        q = complex(r * math.cos(ph), r * math.sin(ph))
        v = nu * complex(math.cos(th), math.sin(th)) - 1
        t = -(q * v.conjugate()).real / abs(v) ** 2
        if t > 0 and abs(q + v * t) < 1.0:
            out.append((q.imag, q.real, th, w))
    return out


def _never_beaten(states, nu, starts):
    for i, (x, y, th, w) in enumerate(states):
        s = solve(x, y, th, w, speed_ratio=nu)
        bf = best_piecewise_control(x, y, th, w, segments=3, starts=starts, seed=i, nu=nu)
        assert bf.miss <= s.miss + NOISE, (nu, x, y, th, w, bf.miss, s.miss)
        assert bf.miss >= s.miss - 1e-6  # the search found the optimum itself


def test_beyond_the_range_switching_turns_do_better():
    """Why the refusal: at ν = 0.8 (vehicle 2 slower and 3.7 times as agile) a conflict
    geometry where a turn-straight-turn control beats every constant strategy by 8 %."""
    x, y, th, w, nu = -0.1228, 1.8196, 1.7149, 3.7309, 0.8
    from advisor.closest_approach import first_cpa

    best = max(first_cpa(x, y, th, a, w * b, nu, 1e7)[1] for a, b in
               ((1, 1), (-1, -1), (1, -1), (-1, 1)))  # fmt: skip
    bf = best_piecewise_control(x, y, th, w, segments=3, starts=10, seed=0, nu=nu)
    assert bf.miss > 1.08 * best
    with pytest.raises(InvalidInputError, match=r"speed ratio 0\.8 is outside"):
        solve(x, y, th, w, speed_ratio=nu)


@pytest.mark.parametrize("nu", [SPEED_RATIO_MIN, SPEED_RATIO_MAX])
def test_range_ends_fast_subset(nu):
    omega = (1.5, 4.0) if nu < 1 else (0.25, 0.67)  # the slower vehicle is the agile one
    _never_beaten(conflict_states(np.random.default_rng(3), 2, nu, omega), nu, starts=8)


@pytest.mark.slow
@pytest.mark.parametrize("nu", [SPEED_RATIO_MIN, SPEED_RATIO_MAX])
@pytest.mark.parametrize("agile", [True, False])
def test_range_ends(nu, agile):
    omega = ((1.5, 4.0) if nu < 1 else (0.25, 0.67)) if agile else (0.25, 4.0)
    _never_beaten(conflict_states(np.random.default_rng(int(agile) + 10), 20, nu, omega), nu, 10)


def test_ratio_checks():
    for nu in (0.0, -1.0, math.nan, 0.85, 1.2):
        with pytest.raises(InvalidInputError, match=r"speed_ratio|speed ratio"):
            solve(-0.2, 1.5, 2.5, 1.2, speed_ratio=nu)
    s = solve(-0.2, 1.5, 2.5, 1.2, speed_ratio=0.95)
    assert s.speed_ratio == 0.95
