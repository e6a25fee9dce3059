"""Brute force: piecewise-constant controls with switches, optimised numerically from many
starts, never beat the chosen constant strategy by more than solver noise (Section IV's claim
that the synthesis is optimal). The search is independent of ``advisor`` (reference_ocp)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from advisor import dispersal_point, solve, triple_point

from helpers import random_converging_states
from reference_ocp import best_piecewise_control, miss_of_controls

NOISE = 1e-9


def _check(x, y, th, w, *, starts, seed=0, segments=3):
    s = solve(x, y, th, w)
    bf = best_piecewise_control(x, y, th, w, segments=segments, starts=starts, seed=seed)
    assert bf.miss <= s.miss + NOISE, (x, y, th, w, bf)
    # the search is real: it reaches the optimum on its own
    assert bf.miss >= s.miss - 1e-6, (x, y, th, w, bf.miss, s.miss)
    return s, bf


def test_reference_miss_agrees_with_solver_for_constant_controls():
    """The brute force's own evaluation of a constant strategy is the solver's."""
    rng = np.random.default_rng(8)
    for x, y, th, w in random_converging_states(rng, 10):
        s = solve(x, y, th, w)
        for strat, c in s.candidates.items():
            m = miss_of_controls(x, y, th, w, [(strat.sigma1, strat.sigma2)], [])
            assert m == pytest.approx(c.miss, abs=1e-12)


def test_fast_subset():
    _check(-0.6, 1.4, 2.3, 1.8, starts=8)
    p = dispersal_point("rr-ll", 5 * math.pi / 6, 4.0, 0.6)
    _check(p.x, p.y, 5 * math.pi / 6, 4.0, starts=8)


def test_brute_force_would_catch_a_wrong_choice():
    """Negative control: with a clear gap, the search beats the second-best strategy, so a
    solver that returned it would fail the check above."""
    x, y, th, w = -0.6, 1.4, 2.3, 1.8
    s = solve(x, y, th, w)
    second = sorted(c.miss for c in s.candidates.values())[-2]
    assert s.miss - second > 1e-3
    bf = best_piecewise_control(x, y, th, w, starts=8)
    assert bf.miss > second + 1e-3


@pytest.mark.slow
def test_random_converging_states():
    rng = np.random.default_rng(2024)
    for i, (x, y, th, w) in enumerate(random_converging_states(rng, 24, r_max=3.0)):
        _check(x, y, th, w, starts=20, seed=i)


@pytest.mark.slow
@pytest.mark.parametrize(("theta", "omega"), [(2.0, 0.5), (2.6, 3.0), (1.2, 1.0)])
def test_near_dispersal_curves(theta, omega):
    r_tp = triple_point(theta, omega).miss
    for frac in (0.3, 0.8):
        p = dispersal_point("rr-ll", theta, omega, frac * r_tp)
        for dx in (-1e-3 * r_tp, 0.0, 1e-3 * r_tp):
            _check(p.x + dx, p.y, theta, omega, starts=16)


@pytest.mark.slow
def test_random_starts_only_find_the_optimum():
    """Without the constant strategies among the starts, five switches, the optimum found is
    still the synthesis's (and never above it)."""
    rng = np.random.default_rng(5)
    for i, (x, y, th, w) in enumerate(random_converging_states(rng, 6, r_max=2.5)):
        s = solve(x, y, th, w)
        bf = best_piecewise_control(x, y, th, w, segments=6, starts=40, seed=100 + i, corners=False)
        assert bf.miss <= s.miss + NOISE
        assert bf.miss >= s.miss - 1e-3
