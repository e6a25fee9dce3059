"""Roll-in profiles against scipy's integration of the continuous response, and the piecewise
closest-approach kernel against a dense search of those integrated paths."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from advisor.physical.airframes import G
from advisor.physical.roll_in import merge, profile
from advisor.synthesis import closest_approach as ca

import scene


def continuous_rate(airframe, speed, r0, sense, delay):
    """Turn rate as a function of time for the continuous response (the truth)."""
    resp = airframe.response
    if airframe.is_fixed_wing:
        b0 = airframe.control_of(r0, speed)
        bt = sense * airframe.max_bank

        def bank(t):
            if t < delay:
                return b0
            s = t - delay
            if resp.rate_limit is not None:
                step = resp.rate_limit * s
                return bt if abs(bt - b0) <= step else b0 + math.copysign(step, bt - b0)
            return bt + (b0 - bt) * math.exp(-s / resp.time_constant_s)

        return lambda t: G * math.tan(bank(t)) / speed
    # a multirotor's path turns at most at its yaw-rate limit or max_accel/V (the
    # centripetal acceleration it can give), whichever is smaller
    limit = airframe.max_yaw_rate
    if airframe.max_accel_mps2 is not None:
        limit = min(limit, airframe.max_accel_mps2 / speed)
    rt = sense * limit

    def rate(t):
        if t < delay:
            return r0
        s = t - delay
        if resp.rate_limit is not None:
            step = resp.rate_limit * s
            return rt if abs(rt - r0) <= step else r0 + math.copysign(step, rt - r0)
        return rt + (r0 - rt) * math.exp(-s / resp.time_constant_s)

    return rate


def integrate_path(rate, speed, t_end, t_eval):
    sol = solve_ivp(
        lambda t, s: [speed * math.cos(s[2]), speed * math.sin(s[2]), rate(t)],
        (0, t_end),
        [0.0, 0.0, 0.0],
        t_eval=t_eval,
        rtol=1e-11,
        atol=1e-11,
        max_step=1e-3,
    )
    return sol.y


def piecewise_path(prof, speed, t_eval):
    out = []
    for t in t_eval:
        n = e = psi = 0.0
        left = t
        for d, w in zip(prof.durations, prof.rates, strict=True):
            dt = min(d, left)
            h = 0.5 * w * dt
            chord = speed * dt * (math.sin(h) / h if h else 1.0)
            n += chord * math.cos(psi + h)
            e += chord * math.sin(psi + h)
            psi += w * dt
            left -= dt
            if left <= 0:
                break
        out.append((n, e, psi))
    return np.array(out).T


@pytest.mark.parametrize("sysid", [1, 2, 3])  # rate-limited wing, lagged wing, multirotor
@pytest.mark.parametrize(("r0_frac", "sense"), [(0.0, 1), (0.0, -1), (0.6, -1), (-0.3, 1)])
def test_profile_follows_the_continuous_response(sysid, r0_frac, sense):
    cfg = scene.config()
    af = cfg.airframe_of(sysid)
    speed = 18.0
    r0 = r0_frac * af.max_turn_rate(speed)
    prof = profile(af, speed, r0, sense, 0.3)
    t = np.linspace(0.0, 6.0, 61)
    ref = integrate_path(continuous_rate(af, speed, r0, sense, 0.3), speed, 6.0, t)
    got = piecewise_path(prof, speed, t)
    pos_err = np.hypot(got[0] - ref[0], got[1] - ref[1]).max()
    assert pos_err < 0.05, pos_err  # metres, over 6 s and ~100 m of path
    assert abs(got[2][-1] - ref[2][-1]) < 0.01  # heading error, rad, after settling
    assert prof.rates[-1] == pytest.approx(sense * af.max_turn_rate(speed))


def test_piecewise_kernel_against_dense_search_of_integrated_paths():
    """Two vehicles with roll-in: the kernel's miss equals the minimum distance found on a
    dense grid of the scipy-integrated continuous paths, to a few centimetres."""
    cfg = scene.config()
    a, b = cfg.airframe_of(1), cfg.airframe_of(3)
    va, vb = 18.0, 16.0
    for sense_a, sense_b in ((1, 1), (-1, 1), (1, -1), (-1, -1)):
        pa = profile(a, va, 0.0, sense_a, 0.3)
        pb = profile(b, vb, 0.0, sense_b, 0.3)
        # b starts 120 m ahead, 15 m right, heading back towards a (course 200°)
        n0, e0, c0 = 120.0, 15.0, math.radians(200.0)
        w1 = a.max_turn_rate(va)
        R1 = va / w1
        x, y, th = e0 / R1, n0 / R1, c0
        durs, r1, r2 = merge(pa, pb, 1.0 / w1, w1)
        T, r, st = ca.first_cpa_piecewise(x, y, th, vb / va, durs, r1, r2)
        assert st == ca.OK
        t = np.linspace(0.0, 8.0, 80_001)
        A = integrate_path(continuous_rate(a, va, 0.0, sense_a, 0.3), va, 8.0, t)
        B = integrate_path(continuous_rate(b, vb, 0.0, sense_b, 0.3), vb, 8.0, t)
        bn = n0 + B[0] * math.cos(c0) - B[1] * math.sin(c0)
        be = e0 + B[0] * math.sin(c0) + B[1] * math.cos(c0)
        dist = np.hypot(bn - A[0], be - A[1])
        k = int(np.argmax(np.diff(dist) > 0))  # first local minimum
        assert r * R1 == pytest.approx(dist[k], abs=0.05)
        assert T / w1 == pytest.approx(t[k], abs=0.01)


def test_remembered_profiles_are_the_computed_ones_and_shared_arrays_are_read_only():
    """``profile`` and ``merge`` are remembered (a last-moment search asks for the same roll-ins
    ~26 times): what comes from the cache is what the function computes, and the merged arrays,
    shared between callers, cannot be changed by one of them."""
    from advisor.formats.airframe_file import default_config

    cfg = default_config({1: "trainer", 2: "quad"})
    a1, a2 = cfg.airframe_of(1), cfg.airframe_of(2)
    for airframe, speed, rate in ((a1, 17.0, 0.05), (a2, 10.0, -0.2)):
        for sense in (-1, 0, 1):
            fresh = profile.__wrapped__(airframe, speed, rate, sense, 0.3)
            assert profile(airframe, speed, rate, sense, 0.3) == fresh
            assert profile(airframe, speed, rate, sense, 0.3) == fresh  # from the cache
    p1, p2 = profile(a1, 17.0, 0.0, 1, 0.3), profile(a2, 10.0, 0.0, -1, 0.3)
    got = merge(p1, p2, 2.0, 0.5)
    want = merge.__wrapped__(p1, p2, 2.0, 0.5)
    for g, w in zip(got, want, strict=True):
        assert np.array_equal(g, w)
        with pytest.raises(ValueError):
            g[0] = 0.0
    assert merge(p1, p2, 2.0, 0.5) is got
