"""The unequal-speed family: the slower vehicle's switch to straight flight (``best_switch``),
its symmetries, ν = 1 unchanged, and the audit's near-formation reproducer."""

from __future__ import annotations

import cmath
import math

import numpy as np
import pytest

from advisor import Strategy, solve, solve_batch
from advisor.synthesis import closest_approach as ca
from advisor.synthesis import switching as sw

from helpers import conflict_states

T_MAX = 1e7
PAIRS = ((1.0, 1.0), (-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0))


def _states(seed, n, ratios=(0.25, 0.5, 0.8, 1.25, 2.0, 4.0), omegas=(0.125, 1.0, 3.0, 8.0)):
    rng = np.random.default_rng(seed)
    out = []
    for nu in ratios:
        for w in omegas:
            for x, y, th, _ in conflict_states(rng, n, nu):
                out.append((float(x), float(y), float(th), w, nu))
    return out


def test_best_switch_beats_a_fine_grid_of_switch_times():
    """Over the switch time, nothing on a 1500-point grid beats the closed-form stationary times,
    t_s = 0 and the located jumps (the first closest approach jumps where a tangency appears:
    the largest miss is then on the tangency)."""
    buf = np.empty(sw.MAX_SWITCH_CANDIDATES)
    worst, n = 0.0, 0
    for x, y, th, w, nu in _states(5, 3):
        vehicle = 2 if nu < 1 else 1
        for s1, p2 in PAIRS:
            s2 = w * p2
            T0, m0, code = ca.first_cpa(x, y, th, s1, s2, nu, T_MAX)
            if code != ca.OK:
                continue
            v, ts, T, r = sw.best_switch(x, y, th, s1, s2, nu, T0, m0, T_MAX, buf)
            assert v in (0, vehicle)
            if v == 0:  # no switch beats the constant pair: the grid must not find one
                r, ts, T = m0, 0.0, T0
            assert 0.0 <= ts < T0 and ts <= T
            if v:  # the reported outcome is the switched maneuver's own
                assert (T, r) == sw.switched_cpa(x, y, th, s1, s2, nu, v, ts, T_MAX)[:2]
            grid = np.linspace(0.0, T0, 1501)[:-1]
            best = max(sw.switched_cpa(x, y, th, s1, s2, nu, v, t, T_MAX)[1] for t in grid)
            worst = max(worst, (best - max(r, m0)) / best)
            n += 1
    assert n > 200
    assert worst < 1e-9


def test_only_the_slower_vehicle_has_stationary_switch_times():
    """The stationarity condition needs cos(ψ_b - ψ_a) = v_a / v_b at the closest approach: at
    ν = 1 there are none, and the candidates are those of the slower vehicle."""
    buf = np.empty(sw.MAX_SWITCH_CANDIDATES)
    assert sw.switch_times(0.3, 2.0, 2.5, 1.0, -2.0, 1.0, 10.0, buf) == 0
    assert sw.best_switch(0.3, 2.0, 2.5, 1.0, -2.0, 1.0, 5.0, 0.0, T_MAX, buf)[0] == 0
    assert sw.best_switch(0.3, 2.0, 2.5, 1.0, -2.0, 0.5, 5.0, 0.0, T_MAX, buf)[0] == 2
    assert sw.best_switch(0.3, 2.0, 2.5, 1.0, -2.0, 2.0, 5.0, 0.0, T_MAX, buf)[0] == 1


def test_stationary_switch_has_the_relative_position_along_the_straight_track():
    """At an interior optimum of the switch time (not a jump) the relative position at the
    closest approach lies along the straight-flying vehicle's track (the derivation in
    ``switch_times``), checked from the trajectory itself."""
    buf = np.empty(sw.MAX_SWITCH_CANDIDATES)
    checked = 0
    for x, y, th, w, nu in _states(11, 2, ratios=(0.5, 0.8)):
        for s1, p2 in PAIRS:
            s2 = w * p2
            T0, _, code = ca.first_cpa(x, y, th, s1, s2, nu, T_MAX)
            if code != ca.OK:
                continue
            n = sw.switch_times(x, y, th, s1, s2, nu, T0, buf)
            for ts in buf[:n]:
                T, _r, c = sw.switched_cpa(x, y, th, s1, s2, nu, 2, ts, T_MAX)
                h = 1e-6
                rm = sw.switched_cpa(x, y, th, s1, s2, nu, 2, ts - h, T_MAX)[1]
                rp = sw.switched_cpa(x, y, th, s1, s2, nu, 2, ts + h, T_MAX)[1]
                Tm = sw.switched_cpa(x, y, th, s1, s2, nu, 2, ts - h, T_MAX)[0]
                Tp = sw.switched_cpa(x, y, th, s1, s2, nu, 2, ts + h, T_MAX)[0]
                if c != ca.OK or abs(Tp - Tm) > 1e-3 or T - ts < 1e-3:
                    continue  # a jump nearby, or the closest approach at the switch
                # stationary: the centred difference of r_T vanishes to O(h^2)
                assert abs(rp - rm) / (2 * h) < 1e-4
                # and D(T) along vehicle 2's straight track (heading θ0 + s2 t_s)
                xs, ys, ths = ca.propagate(x, y, th, s1, s2, nu, ts)
                xT, yT, _ = ca.propagate(xs, ys, ths, s1, 0.0, nu, T - ts)
                q = complex(yT, xT)  # body frame of vehicle 1 at T
                psi2_rel = ths - s1 * (T - ts)  # vehicle 2's heading in that frame
                assert abs((q * cmath.exp(-1j * psi2_rel)).imag) < 1e-7 * max(1.0, abs(q))
                checked += 1
    assert checked > 20


def test_equal_speeds_never_switch():
    """At ν = 1 the family is the paper's four constant strategies: no switch, and every
    candidate is ``first_cpa`` at the constant rates."""
    rng = np.random.default_rng(2)
    for x, y, th, _ in conflict_states(rng, 40, 1.0):
        w = float(rng.choice([0.3, 1.0, 4.0]))
        s = solve(x, y, th, w)
        assert s.switch is None
        for k, (s1, p2) in enumerate(PAIRS):
            c = s.candidates[list(s.candidates)[k]]
            T, r, code = ca.first_cpa(x, y, th % (2 * math.pi), s1, w * p2, 1.0, T_MAX)
            if c is None:
                assert code != ca.OK
            else:
                # the same computation; compiled inside the batch kernel it may round the
                # last bit differently (seen at ω = 1 exactly), hence 2 ulp
                assert c.switch is None
                assert c.miss == pytest.approx(r, rel=5e-16) and c.time == pytest.approx(
                    T, rel=5e-16
                )


def test_relabeling_with_nu_to_one_over_nu():
    """Vehicle 2 as the reference: q' = -(ω/ν) q e^{-iθ}, θ' = 2π - θ, ω' = 1/ω, ν' = 1/ν;
    misses scale by ω/ν, times by ω, the letters swap and so does the switching vehicle."""
    for x, y, th, w, nu in _states(8, 2):
        a = solve(x, y, th, w, speed_ratio=nu)
        q2 = -(w / nu) * complex(y, x) * cmath.exp(-1j * th)
        b = solve(q2.imag, q2.real, 2 * math.pi - th, 1.0 / w, speed_ratio=1.0 / nu)
        for s, c in a.candidates.items():
            m = b.candidates[s.relabeled()]
            if c is None:
                continue
            assert m.miss == pytest.approx(w / nu * c.miss, rel=1e-7)
            assert (m.switch is None) == (c.switch is None)
            if c.switch is not None:
                assert m.switch.vehicle == 3 - c.switch.vehicle
                assert m.switch.time == pytest.approx(w * c.switch.time, rel=1e-6, abs=1e-9)


def test_mirror_symmetry():
    """(x, θ) → (-x, 2π - θ): R and L swap, misses and switches unchanged."""
    for x, y, th, w, nu in _states(9, 2):
        a = solve(x, y, th, w, speed_ratio=nu)
        b = solve(-x, y, 2 * math.pi - th, w, speed_ratio=nu)
        for s, c in a.candidates.items():
            m = b.candidates[s.mirrored()]
            if c is None:
                continue
            assert m.miss == pytest.approx(c.miss, rel=1e-9)
            assert (m.switch is None) == (c.switch is None)


def test_batch_is_the_scalar_solve():
    states = _states(4, 2)
    x, y, th, w, nu = (np.array(c) for c in zip(*states, strict=True))
    b = solve_batch(x, y, th, w, speed_ratio=nu)
    for i, st in enumerate(states):
        s = solve(*st[:4], speed_ratio=st[4])
        row = b.row(i)
        assert row["strategy"] == s.strategy.value and row["miss"] == s.miss
        assert row["switch"] == (None if s.switch is None else s.switch.to_dict())
        assert row["candidates"] == {
            k.value: (None if c is None else c.to_dict()) for k, c in s.candidates.items()
        }


def test_audit_near_formation_at_equal_turn_rates():
    """The audit's reproducer: ω = 1 (to 1e-9) with θ below 5e-10 gave RR and LL no closest
    approach after 20-80 ms (the step bound treated the two equal-frequency terms apart).
    Truth from the audit: RR T = 2.0344439, LL T = 1.1071487, both miss 1.1180339886."""
    s = solve(-1.0, 0.5, 1e-10, 1.0)
    rr, ll = s.candidates[Strategy.RR], s.candidates[Strategy.LL]
    assert rr.time == pytest.approx(2.0344439, abs=1e-7)
    assert ll.time == pytest.approx(1.1071487, abs=1e-7)
    assert rr.miss == pytest.approx(1.1180339886, abs=1e-9)
    assert ll.miss == pytest.approx(1.1180339886, abs=1e-9)
    for th in (1e-12, 1e-14, 1e-8):
        s = solve(-1.0, 0.5, th, 1.0)
        rr, ll = s.candidates[Strategy.RR], s.candidates[Strategy.LL]
        assert rr.time == pytest.approx(2.0344439, abs=2e-7)
        assert ll.time == pytest.approx(1.1071487, abs=2e-7)
    for w in (1.0 + 1e-9, 1.0 - 1e-9):
        s = solve(-1.0, 0.5, 1e-10, w)
        assert all(c is not None for c in list(s.candidates.values())[:2])


def test_audit_fragile_candidate_is_flagged():
    """The audit's fragile case: LR's first ṙ = 0 is a near-tangency (g = r ṙ peaks at
    +2.25e-9, found here on a dense grid of the closed-form trajectory), so its miss is 0.920
    or, with the bump gone, the later 0.47: flagged, the others not."""
    from advisor.synthesis.kinematics import relative_position_inertial

    x, y, th, w = (-0.1260560751078589, 1.2045984962213045, 2.7088279258002963, 12.48153977686563)
    s = solve(x, y, th, w)
    assert s.candidates[Strategy.LR].fragile is True
    assert [s.candidates[k].fragile for k in (Strategy.RR, Strategy.LL, Strategy.RL)] == [False] * 3
    t = np.linspace(0.0, 1.0, 200_001)
    d = relative_position_inertial(x, y, th, -1.0, w, t)
    g = (d * np.conj(np.exp(1j * (th + w * t)) - np.exp(-1j * t))).real
    first = int(np.argmax(g >= 0.0))
    peak = g[first : first + 200].max()
    assert 0.0 < peak < 1e-8 and g[first + 400] < 0.0  # it opens by a hair, then closes
    assert abs(np.abs(d[first]) - s.candidates[Strategy.LR].miss) < 1e-4
    # later the real closest approach of that maneuver, far closer
    later = first + 400 + int(np.argmax(g[first + 400 :] >= 0.0))
    assert np.abs(d[later]) < 0.5


def test_the_advisory_prefers_a_firm_choice():
    """Engagement: a fragile best strategy gives way to a firm one that still has the miss
    needed (paper's rule among the firm), and stays when none has."""
    from advisor.physical.choice import engagement_choice
    from advisor.physical.outcomes import Outcome

    def o(s, miss, fragile=False):
        return Outcome(s, miss, 10.0, miss, 10.0, None, fragile)

    outs = {
        Strategy.RR: o(Strategy.RR, 90.0, fragile=True),
        Strategy.LL: o(Strategy.LL, 80.0),
        Strategy.RL: o(Strategy.RL, 70.0),
        Strategy.LR: o(Strategy.LR, 60.0, fragile=True),
    }
    assert engagement_choice(outs, 1.0, 5.0)[0] is Strategy.RR  # no need given: as before
    assert engagement_choice(outs, 1.0, 5.0, 75.0)[0] is Strategy.LL
    assert engagement_choice(outs, 1.0, 5.0, 85.0)[0] is Strategy.RR  # none firm enough
