"""solve / solve_batch: the contract, the tie-break, exact batch = scalar, symmetries, bad input."""

from __future__ import annotations

import cmath
import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from advisor import (
    DivergingStartError,
    InvalidInputError,
    Strategy,
    dispersal_point,
    solve,
    solve_batch,
)
from advisor.synthesis.optimal import E_DIVERGING, E_NONFINITE, E_OK, E_OMEGA, E_ZERO_RANGE

from helpers import random_converging_states

angles = st.floats(0.0, 2 * math.pi, allow_nan=False)
omegas = st.floats(0.25, 4.0)
coords = st.floats(-6.0, 6.0, allow_nan=False)


def _converging(x, y, th):
    r = math.hypot(x, y)
    return r > 1e-3 and (x * math.sin(th) + y * (math.cos(th) - 1.0)) / r < -1e-6


def test_result_contract():
    s = solve(-0.5, 1.2, 2.0, 1.5)
    assert s.strategy in set(Strategy)
    assert s.miss == s.candidates[s.strategy].miss
    assert s.time == s.candidates[s.strategy].time
    assert s.miss == max(c.miss for c in s.candidates.values() if c is not None)
    assert s.tie_break is False and s.time_advantage is None and s.miss_deficit == 0.0
    d = s.to_dict()
    assert set(d) >= {"strategy", "miss", "time", "tie_break", "candidates"}
    assert set(d["candidates"]) == {"RR", "LL", "RL", "LR"}
    assert all(set(c) == {"miss", "time", "switch", "fragile"} for c in d["candidates"].values())
    assert d["switch"] is None and all(c["switch"] is None for c in d["candidates"].values())


def test_chosen_is_the_best_miss_off_the_curves():
    rng = np.random.default_rng(1)
    for x, y, th, w in random_converging_states(rng, 200):
        s = solve(x, y, th, w)
        best = max(c.miss for c in s.candidates.values())
        if not s.tie_break:
            assert s.miss == best


@pytest.mark.parametrize("theta", [math.pi / 4, math.pi / 2, 2 * math.pi / 3, 5 * math.pi / 6])
@pytest.mark.parametrize("omega", [0.25, 0.5, 0.8, 1.25, 2.0, 4.0])
def test_tie_break_on_rr_ll_curve_follows_the_paper(theta, omega):
    """Section VI: on the RR-LL curve RR is shorter for ω > 1, LL for ω < 1 (0 < θ0 < π);
    the mirror image (θ0 > π) swaps them."""
    for theta0, rule in ((theta, "RR" if omega > 1 else "LL"), (2 * math.pi - theta, None)):
        p = dispersal_point("rr-ll", theta0, omega, 0.3 * _rtp(theta, omega))
        s = solve(p.x, p.y, theta0, omega)
        assert s.tie_break
        expected = rule or ("LL" if omega > 1 else "RR")
        assert s.strategy.value == expected
        assert s.miss_deficit <= 1e-9
        assert s.time_advantage > 0
        # just off the curve, the tie disappears
        assert not solve(p.x + 1e-5, p.y, theta0, omega).tie_break


def _rtp(theta, omega):
    from advisor import triple_point

    return triple_point(theta, omega).miss


def test_equal_times_keep_rr_first():
    """ω = 1 on the RR-LL curve and head-on: equal times by symmetry → RR (turn right)."""
    p = dispersal_point("rr-ll", 2 * math.pi / 3, 1.0, 0.3)
    s = solve(p.x, p.y, 2 * math.pi / 3, 1.0)
    assert s.tie_break and s.strategy is Strategy.RR and abs(s.time_advantage) < 1e-12
    s = solve(0.0, 2.0, math.pi, 2.5)
    assert s.tie_break and s.strategy is Strategy.RR
    assert s.candidates["RR"].time == pytest.approx(s.candidates["LL"].time, abs=1e-12)


def test_tie_tolerance_is_settable():
    x, y, th, w = -0.45, 1.2, 5 * math.pi / 6, 4.0
    s0 = solve(x, y, th, w)
    gap = s0.miss - sorted(c.miss for c in s0.candidates.values())[-2]
    assert gap > 0
    s1 = solve(x, y, th, w, tie_tol=2 * gap)
    assert s1.tie_break
    fastest = min((c.time, k) for k, c in s1.candidates.items() if c.miss >= s0.miss - 2 * gap)[1]
    assert s1.strategy == fastest
    assert s1.miss_deficit <= 2 * gap


def test_deterministic():
    a = solve(-0.3, 1.1, 2.6, 4.0)
    b = solve(-0.3, 1.1, 2.6, 4.0)
    assert a == b


def test_batch_equals_scalar_exactly():
    rng = np.random.default_rng(3)
    n = 2000
    x = rng.uniform(-5, 5, n)
    y = rng.uniform(-5, 5, n)
    th = rng.uniform(0, 2 * math.pi, n)
    w = np.exp(rng.uniform(-1.5, 1.5, n))
    b = solve_batch(x, y, th, w)
    for i in range(n):
        try:
            s = solve(x[i], y[i], th[i], w[i])
        except DivergingStartError:
            assert b.error[i] == E_DIVERGING and b.strategy[i] == ""
            continue
        assert b.error[i] == E_OK
        assert b.strategy[i] == s.strategy.value and b.code[i] == s.strategy.code
        assert b.miss[i] == s.miss and b.time[i] == s.time  # bitwise
        assert bool(b.tie_break[i]) == s.tie_break
        for k, c in s.candidates.items():
            assert b.candidates[k].miss[i] == c.miss and b.candidates[k].time[i] == c.time


def test_threaded_batch_is_bitwise_the_serial_one():
    rng = np.random.default_rng(12)
    x, y = rng.uniform(-4, 4, (2, 20_000))
    th = rng.uniform(0, 2 * math.pi, 20_000)
    a = solve_batch(x, y, th, 2.5, threads=False)
    b = solve_batch(x, y, th, 2.5, threads=True)
    for f in ("miss", "time", "code", "tie_break", "error"):
        assert np.array_equal(getattr(a, f), getattr(b, f), equal_nan=f in ("miss", "time"))
    for k in a.candidates:
        assert np.array_equal(a.candidates[k].time, b.candidates[k].time, equal_nan=True)


def test_batch_broadcasts_like_numpy():
    x = np.linspace(-1, 1, 5)[:, None]
    y = np.array([0.5, 1.0, 2.0])[None, :]
    b = solve_batch(x, y, 2.5, 1.5)
    assert b.strategy.shape == b.miss.shape == b.candidates["RL"].time.shape == (5, 3)
    s = solve(float(x[1, 0]), float(y[0, 2]), 2.5, 1.5)
    assert b.miss[1, 2] == s.miss
    scalar = solve_batch(-0.2, 1.0, 2.5, 1.5)
    assert scalar.miss.shape == ()


def test_batch_flags_bad_rows_without_raising():
    b = solve_batch(
        [0.0, np.nan, -0.2, 1.0, -0.2], [0.0, 1.0, 1.0, -1.0, 1.0], 2.5, [1.0, 1.0, 0.0, 1.0, 1.0]
    )
    assert list(b.error) == [E_ZERO_RANGE, E_NONFINITE, E_OMEGA, E_DIVERGING, E_OK]
    assert b.row(1)["error"] and b.row(4)["strategy"] in {"RR", "LL", "RL", "LR"}


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        ((math.nan, 1.0, 2.0, 1.0), "x must be a finite"),
        ((0.1, math.inf, 2.0, 1.0), "y must be a finite"),
        ((0.1, 1.0, math.nan, 1.0), "theta"),
        ((0.1, 1.0, 2.0, 0.0), "omega"),
        ((0.1, 1.0, 2.0, -1.0), "omega"),
        ((0.1, 1.0, 2.0, 1e9), "omega"),
        ((0.0, 0.0, 2.0, 1.0), "r = 0"),
        ((1e9, 1.0, 2.0, 1.0), "exceeds"),
    ],
)
def test_bad_input_is_a_clear_error(args, fragment):
    with pytest.raises(InvalidInputError, match=fragment):
        solve(*args)


def test_diverging_start_is_a_clear_error():
    with pytest.raises(DivergingStartError, match="diverging start"):
        solve(1.0, -1.0, 0.5, 1.0)
    with pytest.raises(InvalidInputError, match="tie tolerance"):
        solve(-0.2, 1.0, 2.5, 1.5, tie_tol=-1.0)


@given(coords, coords, angles, omegas)
def test_mirror_symmetry(x, y, th, w):
    """(x, θ) → (-x, 2π - θ) swaps R and L for both vehicles."""
    assume(_converging(x, y, th))
    a = solve(x, y, th, w)
    b = solve(-x, y, 2 * math.pi - th, w)
    for s, c in a.candidates.items():
        m = b.candidates[s.mirrored()]
        assert m.miss == pytest.approx(c.miss, abs=1e-12)
        assert m.time == pytest.approx(c.time, abs=1e-10)
    if not a.tie_break:
        assert b.strategy is a.strategy.mirrored()


@given(coords, coords, angles, omegas)
def test_relabeling_symmetry(x, y, th, w):
    """Vehicle 2 as the reference: q' = -ω q e^{-iθ}, θ' = 2π - θ, ω' = 1/ω; misses and times
    scale by ω and the letters of a strategy swap places."""
    assume(_converging(x, y, th))
    a = solve(x, y, th, w)
    q = complex(y, x)
    q2 = -w * q * cmath.exp(-1j * th)
    b = solve(q2.imag, q2.real, 2 * math.pi - th, 1.0 / w)
    for s, c in a.candidates.items():
        m = b.candidates[s.relabeled()]
        assert m.miss == pytest.approx(w * c.miss, rel=1e-10, abs=1e-11)
        assert m.time == pytest.approx(w * c.time, rel=1e-9, abs=1e-10)
    if not a.tie_break:
        assert b.strategy is a.strategy.relabeled()


@given(coords, coords, angles, omegas)
def test_theta_is_periodic(x, y, th, w):
    assume(_converging(x, y, th))
    a = solve(x, y, th, w)
    b = solve(x, y, th + 2 * math.pi, w)
    assert b.strategy is a.strategy
    assert b.miss == pytest.approx(a.miss, abs=1e-12)
