"""Dispersal curves and the triple point: the paper's closed forms and Figure 4, its Section VI
claims over a grid, and every point re-checked by the direct method."""

from __future__ import annotations

import math

import numpy as np
import pytest

from advisor import (
    Curve,
    InvalidInputError,
    Strategy,
    dispersal_curve,
    dispersal_point,
    solve,
    solve_batch,
    triple_point,
)
from advisor.synthesis import continuation, loci

THETAS = [k * math.pi / 12 for k in range(1, 12)]
OMEGAS = [0.25, 0.4, 0.6, 0.8, 0.95, 1.0, 1.05, 1.25, 1.6, 2.5, 4.0]


def closed_form_triple(theta):
    """(19)-(20): the triple point for identical participants."""
    s, c = math.sin(theta / 2), math.cos(theta / 2)
    r = (1 - c) ** 2 / (s + c - 1)
    return math.acos(2 * s / (r + 2 * s)), r


def closed_form_rrll_time(theta, r):
    """(24)."""
    s = math.sin(theta / 2)
    return math.acos(2 * s / (r + 2 * s))


# --- ω = 1: closed forms and Figure 4 ---------------------------------------------------------


def test_figure_4_values():
    """Caption of Figure 4 (θ0 = 2π/3, ω = 1): r_T^tp = 0.683, T_LL = T_RR = 0.771,
    T_RL = 1.047 at the triple point; T_LL = T_RR = 0.55 at the RR-LL point with r_T = 0.3."""
    tp = triple_point(2 * math.pi / 3, 1.0)
    assert tp.miss == pytest.approx(0.683, abs=5e-4)
    assert tp.times["RR"] == pytest.approx(0.771, abs=5e-4)
    assert tp.times["LL"] == pytest.approx(0.771, abs=5e-4)
    assert tp.times["RL"] == pytest.approx(1.047, abs=5e-4)
    p = dispersal_point("rr-ll", 2 * math.pi / 3, 1.0, 0.3)
    assert p.times["RR"] == pytest.approx(0.55, abs=5e-3)
    assert p.times["LL"] == pytest.approx(0.55, abs=5e-3)


@pytest.mark.parametrize("theta", THETAS[1:])
def test_closed_forms_19_20_checked_by_the_direct_method(theta):
    """Start the three strategies at the point (19)-(20) describe: the direct method (exact arcs,
    certified root search) must give the miss (20) for all three, the times (19) for RR and LL,
    and θ0/2 for RL, with nothing better."""
    T, r = closed_form_triple(theta)
    q, _, _ = loci.same_turn_start(-1.0, T, r, theta, 1.0)
    s = solve(q.imag, q.real, theta, 1.0)
    for k in ("RR", "LL", "RL"):
        assert s.candidates[k].miss == pytest.approx(r, rel=1e-10, abs=1e-13)
    assert s.candidates["RR"].time == pytest.approx(T, abs=1e-10)
    assert s.candidates["LL"].time == pytest.approx(T, abs=1e-10)
    assert s.candidates["RL"].time == pytest.approx(theta / 2, abs=1e-10)
    assert s.candidates["LR"].miss <= r + 1e-12
    # and the point is the same on the three loci (the derived (17) at ω = 1)
    qr, _, _ = loci.same_turn_start(1.0, T, r, theta, 1.0)
    C, _ = loci.rl_center(theta, 1.0)
    assert abs(q - qr) < 1e-13 and abs(abs(q - C) - r) < 1e-13


def test_scalar_locus_is_the_backward_solution_of_9():
    """The Newton correctors' scalar q_σ(T, r) (with partials) is the same map as the curves'
    vectorised one, which is ``kinematics.start_from_terminal`` from the terminal point (5)."""
    rng = np.random.default_rng(7)
    for _ in range(50):
        sigma = rng.choice([-1.0, 1.0])
        T, r, theta = rng.uniform(0.01, 3.0, size=3)
        omega = rng.uniform(0.25, 4.0)
        q, _, _ = loci.same_turn_start(sigma, T, r, theta, omega)
        qv = loci.same_turn_starts(np.array([sigma]), np.array([T]), np.array([r]), theta, omega)
        assert abs(q - qv[0]) < 1e-14 * max(1.0, abs(q))


@pytest.mark.parametrize("theta", THETAS)
@pytest.mark.parametrize("frac", [0.05, 0.3, 0.7, 0.99])
def test_rr_ll_times_match_24_at_omega_1(theta, frac):
    r = frac * closed_form_triple(theta)[1]
    p = dispersal_point("rr-ll", theta, 1.0, r)
    T = closed_form_rrll_time(theta, r)
    assert p.times["RR"] == pytest.approx(T, abs=1e-10)
    assert p.times["LL"] == pytest.approx(T, abs=1e-10)


@pytest.mark.parametrize("theta", THETAS)
def test_rl_longest_at_the_triple_point_for_identical_participants(theta):
    """Proposition 1, second part; and the transcription's (26) holds on (0, π)."""
    tp = triple_point(theta, 1.0)
    assert tp.times["RR"] == pytest.approx(tp.times["LL"], abs=1e-12)
    assert tp.times["RL"] > tp.times["RR"]
    s, c = math.sin(theta / 2), math.cos(theta / 2)
    assert (1 - c) / ((s + c - 1) - 2 * math.tan(theta / 2)) < 0


# --- Section VI over a grid ---------------------------------------------------------------------


@pytest.mark.parametrize("theta", THETAS)
def test_section_vi_maneuver_times_on_rr_ll_curve(theta):
    """LL longer than RR for ω > 1, shorter for ω < 1, equal at ω = 1, at every point of the
    RR-LL curve (r_T in (0, r_T^tp]) over θ0 ∈ (0, π) × ω ∈ [1/4, 4]."""
    for w in OMEGAS:
        c = dispersal_curve("rr-ll", theta, w, points=25)
        dT = c.times[Strategy.LL] - c.times[Strategy.RR]
        if w > 1:
            assert np.all(dT > 0), (theta, w)
        elif w < 1:
            assert np.all(dT < 0), (theta, w)
        else:
            assert np.all(np.abs(dT) < 1e-10)


# --- every point against the direct method ---------------------------------------------------


CASES = [
    (2 * math.pi / 3, 1.0),
    (5 * math.pi / 6, 4.0),
    (5 * math.pi / 6, 0.5),
    (math.pi / 3, 2.0),
    (2.9, 0.3),
    (1.0, 0.8),
]


@pytest.mark.parametrize(("theta", "omega"), CASES)
@pytest.mark.parametrize("curve", ["rr-ll", "rl-ll", "rl-rr"])
def test_every_curve_point_is_a_dispersal_point(theta, omega, curve):
    c = dispersal_curve(curve, theta, omega, points=40)
    a, b = Curve(curve).strategies
    sol = solve_batch(c.x, c.y, theta, omega)
    assert np.all(sol.error == 0)
    for s in (a, b):
        assert np.allclose(sol.candidates[s].miss, c.miss, rtol=1e-9, atol=1e-12)
        assert np.allclose(sol.candidates[s].time, c.times[s], atol=1e-9)
    best = np.nanmax(np.stack([k.miss for k in sol.candidates.values()]), axis=0)
    assert np.all(best <= c.miss + 1e-9)
    assert np.all(sol.tie_break)
    # the two sides of the curve belong to its two strategies
    q = c.y + 1j * c.x
    tangent = np.gradient(q)
    normal = 1j * tangent / np.abs(tangent)
    eps = 1e-4 * np.maximum(1.0, np.abs(q))
    sides = set()
    for sign in (1.0, -1.0):
        p = q + sign * eps * normal
        sb = solve_batch(p.imag, p.real, theta, omega)
        inner = slice(2, -2)  # away from the ends, where a third region is near
        codes = set(sb.strategy[inner])
        assert len(codes) == 1, codes
        sides |= codes
    assert sides == {a.value, b.value}


@pytest.mark.parametrize(("theta", "omega"), CASES)
def test_triple_point_joins_the_three_curves(theta, omega):
    tp = triple_point(theta, omega)
    rr_ll = dispersal_curve("rr-ll", theta, omega, points=10)
    for name in ("rl-ll", "rl-rr"):
        c = dispersal_curve(name, theta, omega, points=10)
        assert abs(complex(c.x[0], c.y[0]) - complex(tp.x, tp.y)) < 1e-9
        assert c.miss[0] == tp.miss
    assert abs(complex(rr_ll.x[-1], rr_ll.y[-1]) - complex(tp.x, tp.y)) < 1e-9
    s = solve(tp.x, tp.y, theta, omega)
    for k in ("RR", "LL", "RL"):
        assert s.candidates[k].miss == pytest.approx(tp.miss, rel=1e-9)
        assert s.candidates[k].time == pytest.approx(tp.times[k], abs=1e-9)


def test_curves_are_continuous_and_ordered():
    for curve in ("rr-ll", "rl-ll", "rl-rr"):
        c = dispersal_curve(curve, 5 * math.pi / 6, 4.0, points=200)
        assert np.all(np.diff(c.miss) > 0)
        steps = np.abs(np.diff(c.x + 1j * c.y))
        assert steps.max() < 10 * np.median(steps)


def test_omega_below_one_symmetry_agrees_with_direct_continuation():
    """Where continuing directly below ω = 1 stays on the right root (θ0 = 2π/3), it must
    agree with the relabel+mirror route the code uses."""
    th, w = 2 * math.pi / 3, 0.5
    direct = continuation.omega_path(th, w, loci.triple_omega_one(th), loci.newton_triple, "test")
    tp = triple_point(th, w)
    assert direct[2] == pytest.approx(tp.miss, rel=1e-11)
    assert direct[0] == pytest.approx(tp.times["LL"], abs=1e-11)
    assert direct[1] == pytest.approx(tp.times["RR"], abs=1e-11)


def test_small_theta_below_one_is_the_image_of_above_one():
    """θ0 = 0.2, ω = 0.9: the triple point equals the relabel+mirror image of ω = 1/0.9's."""
    th, w = 0.2, 0.9
    a = triple_point(th, w)
    b = triple_point(th, 1 / w)
    assert a.miss == pytest.approx(b.miss / w, rel=1e-10)
    assert a.times["LL"] == pytest.approx(b.times["RR"] / w, rel=1e-10)
    assert a.times["RL"] == pytest.approx(th / (1 + w), abs=1e-12)


# --- symmetries, head-on, bad requests -------------------------------------------------------


@pytest.mark.parametrize("omega", [0.5, 1.0, 3.0])
def test_mirror_half_plane(omega):
    th = 2.2
    for curve, image in (("rr-ll", "rr-ll"), ("rl-ll", "lr-rr"), ("rl-rr", "lr-ll")):
        a = dispersal_curve(curve, th, omega, points=15)
        b = dispersal_curve(image, 2 * math.pi - th, omega, points=15)
        assert np.allclose(a.x, -b.x, atol=1e-12) and np.allclose(a.y, b.y, atol=1e-12)
        for s, t in a.times.items():
            assert np.allclose(t, b.times[s.mirrored()], atol=1e-12)
    tp = triple_point(2 * math.pi - th, omega)
    assert set(tp.times) == {Strategy.RR, Strategy.LL, Strategy.LR}


@pytest.mark.parametrize("omega", [0.25, 1.0, 4.0])
def test_head_on_rr_ll_is_the_y_axis_with_equal_times(omega):
    c = dispersal_curve("rr-ll", math.pi, omega, points=12, miss_max=3.0)
    assert np.all(np.abs(c.x) < 1e-9) and np.all(c.y > 0)
    assert np.allclose(c.times[Strategy.RR], c.times[Strategy.LL], atol=1e-10)
    with pytest.raises(InvalidInputError, match="triple point"):
        triple_point(math.pi, omega)
    with pytest.raises(InvalidInputError, match="only the RR-LL"):
        dispersal_curve("rl-ll", math.pi, omega)


@pytest.mark.parametrize(
    ("call", "fragment"),
    [
        (lambda: triple_point(0.0, 1.0), "equal headings"),
        (lambda: triple_point(2 * math.pi - 1e-9, 1.0), "equal headings"),
        (lambda: triple_point(math.nan, 1.0), "theta must be"),
        (lambda: triple_point(2.0, 0.0), "omega must be"),
        (lambda: dispersal_point("rr-xx", 2.0, 1.0, 0.1), "unknown curve"),
        (lambda: dispersal_point("rr-ll", 2.0, 1.0, 5.0), "holds misses"),
        (lambda: dispersal_point("rl-ll", 2.0, 1.0, 0.01), "holds misses"),
        (lambda: dispersal_point("lr-ll", 2.0, 1.0, 1.0), "does not exist"),
        (lambda: dispersal_point("rl-ll", 4.0, 1.0, 1.0), "does not exist"),
        (lambda: dispersal_point("rr-ll", 2.0, 1.0, -1.0), "miss must be"),
        (lambda: dispersal_point("rr-ll", 2.0, 1.0, math.nan), "miss must be"),
        (lambda: dispersal_curve("rr-ll", 2.0, 1.0, points=1), "points"),
    ],
)
def test_bad_requests_are_clear_errors(call, fragment):
    with pytest.raises(InvalidInputError, match=fragment):
        call()


def test_small_theta_rl_ll_curve_is_returned():
    """θ0 = 0.05, ω = 4: this curve used to be refused for condition (3) — the continuation had
    jumped to a neighbouring root (the audit of issue 10). On the true branch every point holds
    (3) and ties RL with LL; ``test_dispersal_audit`` checks such curves by direct integration."""
    c = dispersal_curve("rl-ll", 0.05, 4.0, points=50)
    assert len(c) == 50
    for q in list(c.points())[::10]:
        s = solve(q.x, q.y, 0.05, 4.0)
        assert s.candidates[Strategy.RL].miss == pytest.approx(
            s.candidates[Strategy.LL].miss, abs=1e-9
        )
