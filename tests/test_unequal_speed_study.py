"""The family evaluation of ``studies/unequal_speed_controls.py``, checked where it can be
checked by hand: at ν = 1 its no-switch members are the paper's constant strategies and must
give the project's misses and times; where a switch to straight flight wins, the switched
trajectory is integrated with scipy's ODE solver from the equations of motion themselves."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from advisor import Strategy, solve

_PATH = Path(__file__).resolve().parents[1] / "studies" / "unequal_speed_controls.py"
_SPEC = importlib.util.spec_from_file_location("unequal_speed_controls", _PATH)
study = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(study)


@pytest.mark.parametrize(
    "x, y, theta, omega",
    [
        (0.7, 3.0, 2.5, 0.5),
        (-1.2, 2.2, 4.0, 2.0),
        (0.3, 4.5, 3.0, 8.0),
        (1.5, 1.0, 5.0, 0.125),
    ],
)
def test_no_switch_members_at_equal_speeds_are_the_paper_strategies(x, y, theta, omega):
    sol = solve(x, y, theta, omega, speed_ratio=1.0)
    for name in ("RR", "LL", "RL", "LR"):
        cand = sol.candidates[Strategy(name)]
        miss, t = study.family_member(x, y, theta, omega, 1.0, name, 0, 0.0)
        assert cand is not None
        assert miss == pytest.approx(cand.miss, abs=1e-9)
        assert t == pytest.approx(cand.time, abs=1e-9)


def _integrate(x, y, theta, omega, nu, s1, s2, vehicle, ts):
    """(miss, T) by DOP853 on the inertial equations of both vehicles: vehicle 1 at speed 1
    turning at σ1, vehicle 2 at ν turning at ω σ2; ``vehicle`` goes straight from ``ts``."""

    def rhs(t, s, a1, a2):
        return [math.cos(s[2]), math.sin(s[2]), a1, nu * math.cos(s[5]), nu * math.sin(s[5]), a2]

    def rrdot(t, s, *_):  # r ṙ, in the (north, east) plane
        dn, de = s[3] - s[0], s[4] - s[1]
        vn = nu * math.cos(s[5]) - math.cos(s[2])
        ve = nu * math.sin(s[5]) - math.sin(s[2])
        return dn * vn + de * ve

    rrdot.terminal, rrdot.direction = True, 1.0
    opts = dict(method="DOP853", rtol=1e-12, atol=1e-13, max_step=2e-3, events=rrdot)
    s0 = [0.0, 0.0, 0.0, y, x, theta]  # north = body y, east = body x at t = 0
    a1, a2 = s1, omega * s2
    t0 = 0.0
    if vehicle:
        first = solve_ivp(rhs, (0.0, ts), s0, args=(a1, a2), **opts)
        assert not first.t_events[0].size  # the switch comes before the closest approach
        s0, t0 = first.y[:, -1], ts
        a1, a2 = (0.0, a2) if vehicle == 1 else (a1, 0.0)
    sol = solve_ivp(rhs, (t0, t0 + 60.0), s0, args=(a1, a2), **opts)
    te, se = sol.t_events[0][0], sol.y_events[0][0]
    return math.hypot(se[3] - se[0], se[4] - se[1]), te


# The slower vehicle 2 (ν = 0.5) with eight times vehicle 1's turn rate: LL, then vehicle 2
# straight. A state of the study's own sample (cell ν = 0.5, ω = 8).
SWITCH_CASE = (-0.1080251960695954, 4.658105811744609, 2.465260198284365, 8.0, 0.5)


@pytest.fixture(scope="module")
def switch_family():
    return study.family(*SWITCH_CASE)


def test_switch_to_straight_beats_every_constant_pair_and_matches_integration(switch_family):
    x, y, theta, omega, nu = SWITCH_CASE
    members = switch_family
    best = study.best_of(members)
    no_switch = study.best_of([m for m in members if m["vehicle"] == 0])
    assert (best["pair"], best["vehicle"]) == ("LL", 2)
    assert 0.0 < best["ts"] < best["T"]
    assert best["miss"] > 1.05 * no_switch["miss"]  # clearly better (about 10 %)
    s1, s2 = study.PAIRS["LL"]
    miss, t = _integrate(x, y, theta, omega, nu, s1, s2, 2, best["ts"])
    assert miss == pytest.approx(best["miss"], abs=1e-8)
    assert t == pytest.approx(best["T"], abs=1e-7)
    # the optimised switch time is a maximum: a little earlier or later is worse
    for dt in (-0.02, 0.02):
        m, _ = study.family_member(x, y, theta, omega, nu, "LL", 2, best["ts"] + dt)
        assert m < best["miss"]
    # and the no-switch members agree with integration too, at this ν
    for m in members:
        if m["vehicle"] == 0:
            a, b = study.PAIRS[m["pair"]]
            mi, ti = _integrate(x, y, theta, omega, nu, a, b, 0, 0.0)
            assert mi == pytest.approx(m["miss"], abs=1e-8)
            assert ti == pytest.approx(m["T"], abs=1e-7)


def test_vehicle_one_switch_matches_integration():
    # ν = 2: vehicle 1 is the slower one; LR with vehicle 1 straight from a fixed time
    x, y, theta, omega, nu = 0.4, 3.0, 3.3, 1.0, 2.0
    ts = 0.15
    m, t = study.family_member(x, y, theta, omega, nu, "LR", 1, ts)
    mi, ti = _integrate(x, y, theta, omega, nu, -1.0, 1.0, 1, ts)
    assert m == pytest.approx(mi, abs=1e-8)
    assert t == pytest.approx(ti, abs=1e-7)
    assert np.isfinite(t)


def test_brute_force_start_flies_the_family_member_exactly(switch_family):
    # the brute force's seeded start is the family's best member, on 6 segments
    x, y, theta, omega, nu = SWITCH_CASE
    best = study.best_of(switch_family)
    t_scale = max(0.5, 0.4 * best["T"])
    u, d = study._decode(study._encode_member(best, omega, t_scale), t_scale)
    assert set(np.unique(u[:, 0])) == {-1.0}  # LL: vehicle 1 turns left throughout
    assert set(np.unique(u[:, 1])) == {-1.0, 0.0}  # vehicle 2 turns left, then flies straight
    miss, t = study.controls_miss(x, y, theta, omega, nu, u, d)
    assert miss == pytest.approx(best["miss"], abs=1e-9)
    assert t == pytest.approx(best["T"], abs=1e-9)
