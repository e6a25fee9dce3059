"""The physical advisory: the state machine in closed loop with simulated vehicles, relabeling
and mirror invariance in physical units, hysteresis near a dispersal curve, stale and bad data."""

from __future__ import annotations

import itertools
import math

import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from advisor import Curve, dispersal_point
from advisor.physical.advisory import Advisor, AlertState
from advisor.physical.encounter import VehicleState
from advisor.synthesis.optimal import SPEED_RATIO_MAX

import scene

S = AlertState


def test_scripted_approach_runs_clear_to_clear_of_conflict():
    cfg = scene.config()
    v1 = scene.vehicle(cfg, 1, 0.0, 0.0, 0.0, 18.0)
    v2 = scene.vehicle(cfg, 2, 1500.0, 40.0, 180.0, 18.0)  # head-on, 40 m offset, 42 s apart
    run = scene.fly(cfg, v1, v2, 70.0)
    assert run.states == [S.CLEAR, S.TRAFFIC, S.RESOLUTION, S.CLEAR_OF_CONFLICT, S.CLEAR]
    traffic = run.first(S.TRAFFIC)
    assert 0 < traffic.time_to_cpa_s <= 30.0 and traffic.unresolved_miss_m < 50.0
    assert traffic.last_moment_s > 2.0 and not traffic.commands
    eng = run.first(S.RESOLUTION)
    assert "engage" in eng.events and eng.last_moment_s <= 2.0
    assert set(eng.commands) == {1, 2}
    # each vehicle's half of the strategy at its own limit
    c1, c2 = eng.commands[1], eng.commands[2]
    assert c1.kind == "bank" and abs(c1.value) == pytest.approx(math.radians(45.0))
    assert c2.kind == "bank" and abs(c2.value) == pytest.approx(math.radians(30.0))
    assert math.copysign(1, c1.value) == eng.strategy.sigma1
    # measured from the truth: above the required miss, and the prediction was honest
    assert run.min_separation_m >= 50.0
    assert run.min_separation_m >= 0.9 * eng.predicted_miss_m
    assert eng.predicted_miss_m <= eng.ideal_miss_m + 1e-6
    rel = run.first(S.CLEAR_OF_CONFLICT)
    assert "release" in rel.events and rel.recovery is not None and not rel.commands
    assert rel.time_s > run.time_of_min_s


def test_multirotor_gets_a_yaw_rate_command():
    cfg = scene.config()
    v1, v3 = scene.meeting(cfg, 1, 3, 90.0, 16.0, 15.0)
    run = scene.fly(cfg, v1, v3, 60.0)
    eng = run.first(S.RESOLUTION)
    c = eng.commands[3]
    # the quad's path limit at 15 m/s, by hand: min(45°/s, 2.5 m/s² / 15 m/s = 0.166667 rad/s)
    # = 9.5493°/s (its packaged max_accel_mps2 = 2.5, ArduCopter's WPNAV_ACCEL)
    assert c.kind == "yaw_rate" and abs(c.value) == pytest.approx(0.166667, abs=1e-6)
    assert c.to_dict() == {
        "kind": "yaw_rate",
        "yaw_rate_dps": pytest.approx(math.copysign(9.5493, c.value), abs=1e-4),
    }
    assert run.min_separation_m >= 50.0


def _advise(cfg, states, now, reference=None):
    return Advisor(cfg, reference_sysid=reference).update(states, now)


@given(
    st.floats(200.0, 1200.0),
    st.floats(-math.pi, math.pi),
    st.floats(0.0, 360.0),
    st.floats(0.0, 360.0),
    st.floats(14.0, 20.0),
    st.floats(0.91, 1.09),
    st.sampled_from([(1, 2), (1, 3), (2, 3), (1, 4)]),
)
def test_advisory_does_not_depend_on_the_reference(rng_m, bearing, c1, c2, v1, ratio, pair):
    cfg = scene.config(look_ahead_s=60.0)
    a, b = pair
    va = scene.vehicle(cfg, a, 0.0, 0.0, c1, v1)
    vb = scene.vehicle(cfg, b, rng_m * math.cos(bearing), rng_m * math.sin(bearing), c2, v1 * ratio)
    states = [va.state(0.0), vb.state(0.0)]
    x = _advise(cfg, states, 0.0, reference=a)
    y = _advise(cfg, states, 0.0, reference=b)
    assert x.state is y.state
    if x.outcomes:
        ideal = sorted(o.ideal_miss_m or 0 for o in x.outcomes.values())
        assume(ideal[-1] - ideal[-2] > 1.0 + 1e-6 or ideal[-1] - ideal[-2] < 1.0 - 1e-6)
        for s, o in x.outcomes.items():
            p = y.outcomes[s.relabeled()]
            assert p.ideal_miss_m == pytest.approx(o.ideal_miss_m, rel=1e-9)
            assert p.predicted_miss_m == pytest.approx(o.predicted_miss_m, rel=1e-7)
    assert (x.strategy is None) == (y.strategy is None)
    if x.strategy is not None:
        assert y.strategy is x.strategy.relabeled()
        for sysid in (a, b):
            assert x.commands[sysid] == y.commands[sysid]
    assert x.last_moment_s == pytest.approx(y.last_moment_s, abs=0.02) if x.last_moment_s else True


@given(
    st.floats(200.0, 1200.0),
    st.floats(-math.pi, math.pi),
    st.floats(0.0, 360.0),
    st.floats(0.0, 360.0),
    st.floats(14.0, 20.0),
)
def test_mirror_image_turns_the_other_way(rng_m, bearing, c1, c2, v):
    """Reflect the scene east↔west: every command changes sign, nothing else changes."""
    cfg = scene.config(look_ahead_s=60.0)
    n, e = rng_m * math.cos(bearing), rng_m * math.sin(bearing)
    s = [
        scene.vehicle(cfg, 1, 0, 0, c1, v).state(0.0),
        scene.vehicle(cfg, 2, n, e, c2, v).state(0.0),
    ]
    m = [
        scene.vehicle(cfg, 1, 0, 0, -c1, v).state(0.0),
        scene.vehicle(cfg, 2, n, -e, -c2, v).state(0.0),
    ]
    x, y = _advise(cfg, s, 0.0), _advise(cfg, m, 0.0)
    assert x.state is y.state
    if x.outcomes:
        best = sorted(o.ideal_miss_m or 0 for o in x.outcomes.values())
        assume(abs((best[-1] - best[-2]) - 1.0) > 1e-3)
    if x.strategy is not None:
        assert y.strategy is x.strategy.mirrored()
        for k in (1, 2):
            assert y.commands[k].value == pytest.approx(-x.commands[k].value)
        assert y.predicted_miss_m == pytest.approx(x.predicted_miss_m, rel=1e-6)


def _on_rr_ll_curve(cfg, theta, r_frac=1.3):
    """Trainer (1) and surveyor (2) at equal speed placed so that, when a command sent at t = 0
    takes effect (after the latency, flying straight), they sit on an RR-LL dispersal point of
    the paper for their ω, with a miss of ``r_frac`` (required + margin)."""
    a1, a2 = cfg.airframe_of(1), cfg.airframe_of(2)
    V = 18.0
    w = a2.max_turn_rate(V) / a1.max_turn_rate(V)
    R1 = V / a1.max_turn_rate(V)
    need = (cfg.alerting.required_miss_m + cfg.alerting.engage_margin_m) * r_frac / R1
    p = dispersal_point(Curve.RR_LL, theta, w, need)
    back = V * cfg.alerting.latency_s
    v1 = scene.vehicle(cfg, 1, -back, 0.0, 0.0, V)
    n2, e2 = p.y * R1 - back * math.cos(theta), p.x * R1 - back * math.sin(theta)
    v2 = scene.vehicle(cfg, 2, n2, e2, math.degrees(theta), V)
    return p, v1, v2


@pytest.mark.parametrize("seed", range(6))
def test_noise_near_a_dispersal_curve_switches_at_most_once(seed):
    """Start on the RR-LL curve (RR and LL give the same miss), with 3 m GPS noise at 10 Hz:
    the pair commits and does not flip between RR and LL."""
    cfg = scene.config()
    _, v1, v2 = _on_rr_ll_curve(cfg, 5 * math.pi / 6)
    run = scene.fly(cfg, v1, v2, 25.0, gps_sigma_m=3.0, seed=seed)
    res = [a for a in run.advisories if a.state is S.RESOLUTION]
    assert res, "the pair never engaged"
    assert res[-1].switches <= 1
    picks = [a.strategy for a in res]
    flips = sum(1 for u, v in itertools.pairwise(picks) if u is not v)
    assert flips <= 1
    assert run.min_separation_m >= 50.0


def test_the_tie_break_picks_the_papers_strategy_on_the_curve():
    """No noise, wings level, on the RR-LL curve when the command takes effect, with ω < 1
    (the surveyor, vehicle 2, turns slower than the trainer): the paper's rule names LL."""
    cfg = scene.config()
    p, v1, v2 = _on_rr_ll_curve(cfg, 5 * math.pi / 6)
    assert p.times["LL"] < p.times["RR"]
    adv = _advise(cfg, [v1.state(0.0), v2.state(0.0)], 0.0)
    assert adv.nondimensional.omega < 1
    rr, ll = adv.outcomes["RR"].ideal_miss_m, adv.outcomes["LL"].ideal_miss_m
    assert rr == pytest.approx(ll, abs=1e-3)
    assert adv.state is S.RESOLUTION
    assert adv.strategy.value == "LL" and adv.tie_break and "tie-break" in adv.events


def test_stale_state_gives_no_command_and_holds_the_state():
    cfg = scene.config()
    v1 = scene.vehicle(cfg, 1, 0.0, 0.0, 0.0, 18.0)
    v2 = scene.vehicle(cfg, 2, 150.0, 20.0, 180.0, 18.0)  # 4 s apart: past the last moment
    adv = Advisor(cfg)
    first = adv.update([v1.state(0.0), v2.state(0.0)], 0.0)
    assert first.state is S.RESOLUTION and first.commands
    late = adv.update([v1.state(1.0), v2.state(0.0)], 1.2)  # vehicle 2's state is 1.2 s old
    assert late.state is S.RESOLUTION and 2 not in late.commands
    assert late.stale == (2,) and "stale" in late.reason and "limit 1 s" in late.reason
    # vehicle 1, whose data is fresh, keeps its half of the committed strategy
    assert late.commands[1] == first.commands[1]
    both = adv.update([v1.state(0.0), v2.state(0.0)], 1.2)
    assert not both.commands and both.stale == (1, 2)
    fresh = adv.update([v1.state(1.3), v2.state(1.3)], 1.3)
    assert fresh.commands


def test_states_are_extrapolated_from_their_own_timestamps():
    """The same truth reported 0.4 s late gives (almost) the same advisory as reported on time."""
    cfg = scene.config()
    v1 = scene.vehicle(cfg, 1, 0.0, 0.0, 0.0, 18.0)
    v2 = scene.vehicle(cfg, 2, 700.0, 30.0, 180.0, 18.0)
    old = v2.state(0.0)
    for _ in range(40):
        v1.step(0.01)
        v2.step(0.01)
    now = 0.4
    on_time = Advisor(cfg).update([v1.state(now), v2.state(now)], now)
    late = Advisor(cfg).update([v1.state(now), old], now)
    assert late.unresolved_miss_m == pytest.approx(on_time.unresolved_miss_m, abs=0.05)
    assert late.time_to_cpa_s == pytest.approx(on_time.time_to_cpa_s, abs=0.01)


def test_vertically_separated_pair_is_clear():
    cfg = scene.config()
    v1 = scene.vehicle(cfg, 1, 0.0, 0.0, 0.0, 18.0, alt=500.0)
    v2 = scene.vehicle(cfg, 2, 500.0, 10.0, 180.0, 18.0, alt=540.0)
    adv = _advise(cfg, [v1.state(0.0), v2.state(0.0)], 0.0)
    assert adv.state is S.CLEAR and "vertically" in adv.reason
    v2 = scene.vehicle(cfg, 2, 500.0, 10.0, 180.0, 18.0, alt=520.0)
    assert _advise(cfg, [v1.state(0.0), v2.state(0.0)], 0.0).state is not S.CLEAR


def _state(**kw):
    base = dict(
        sysid=1,
        time_s=0.0,
        lat_rad=0.8,
        lon_rad=0.15,
        alt_m=500.0,
        vn_mps=18.0,
        ve_mps=0.0,
        vd_mps=0.0,
    )
    base.update(kw)
    return VehicleState(**base)


@pytest.mark.parametrize(
    ("bad", "fragment"),
    [
        (dict(lat_rad=math.nan), "lat_rad must be a finite"),
        (dict(lat_rad=math.radians(95.0)), "latitude 95 deg is outside"),
        (dict(lon_rad=math.radians(200.0)), "longitude"),
        (dict(alt_m=-5000.0), "altitude"),
        (dict(vn_mps=900.0), "not plausible"),
        (dict(sysid=9), "no airframe for system id 9"),
        (dict(sysid=2), "both vehicles have system id 2"),
    ],
)
def test_bad_input_gives_an_error_and_no_command(bad, fragment):
    cfg = scene.config()
    good = _state(sysid=2, lat_rad=0.80001)
    adv = Advisor(cfg).update([_state(**bad), good], 0.0)
    assert adv.error and fragment in adv.error and not adv.commands


def test_speed_ratio_outside_the_supported_range_is_refused():
    cfg = scene.config()
    v1 = scene.vehicle(cfg, 1, 0.0, 0.0, 0.0, 10.0)
    v2 = scene.vehicle(cfg, 2, 400.0, 10.0, 180.0, 10.0 * SPEED_RATIO_MAX * 1.2)
    adv = _advise(cfg, [v1.state(0.0), v2.state(0.0)], 0.0)
    assert adv.error and "speed ratio" in adv.error and not adv.commands
    assert adv.state is S.TRAFFIC  # the conflict is still reported


def test_nondimensional_state_by_hand():
    """Vehicle 1 heading north at 20 m/s (trainer, 45°: ω1 = g/20 = 0.4903 rad/s, R1 = 40.79 m),
    vehicle 2 (surveyor, 30°) 600 m north and 20 m east heading south at 20 m/s."""
    cfg = scene.config(latency_s=0.0)
    s = [
        scene.vehicle(cfg, 1, 0, 0, 0, 20.0).state(0.0),
        scene.vehicle(cfg, 2, 600.0, 20.0, 180.0, 20.0).state(0.0),
    ]
    nd = _advise(cfg, s, 0.0).nondimensional
    R1 = 20.0 / (9.80665 / 20.0)
    assert nd.length_scale_m == pytest.approx(R1, rel=1e-12)
    assert nd.x == pytest.approx(20.0 / R1, abs=1e-6) and nd.y == pytest.approx(
        600.0 / R1, abs=1e-6
    )
    assert nd.theta == pytest.approx(math.pi, abs=1e-9)
    assert nd.omega == pytest.approx(math.tan(math.radians(30.0)), rel=1e-12)
    assert nd.speed_ratio == pytest.approx(1.0, abs=1e-12)
