"""The simulator's truth (sim.dynamics, sim.vehicle_spec) against the advisor's model and against
scipy: it is computed independently (own reader, own g, own equations integrated by RK4), so
these comparisons are what ties the closed-loop tests to the paper's kinematics.

(a) steady turns against the closed-form arc (advisor.synthesis.kinematics.arc);
(b) roll-in from a steady turn to the maximum turn against the advisor's prediction
    (advisor.physical.roll_in.profile flown by advisor.physical.paths.fly);
(c) the RK4 integration itself against scipy's DOP853 on the same ODE, with command changes.

A multirotor's path is its velocity's (ArduCopter's GUIDED velocity does not follow the yaw):
its yaw is checked against the closed form and the advisor's yaw response, its path against
the straight line it holds and, with velocity targets that saturate its acceleration, scipy.
"""

from __future__ import annotations

import cmath
import math
import tomllib

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from advisor.formats.airframe_file import parse_config
from advisor.physical.airframes import G
from advisor.physical.encounter import Track
from advisor.physical.paths import fly
from advisor.physical.roll_in import profile
from advisor.synthesis.kinematics import arc
from sim import dynamics
from sim.dynamics import VehicleModel
from sim.vehicle_spec import VehicleSpecError, read_specs, spec_from_table

import scene

#: The test airframes plus a multirotor with a first-order yaw response (not among the
#: defaults), so that all four responses are covered.
TEXT = (
    scene.CONFIG_TEXT
    + """
[airframes.lagquad]
kind = "multirotor"
max_yaw_rate_dps = 60.0
yaw_time_constant_s = 0.4
max_accel_mps2 = 4.0
command = "yaw_rate"
"""
)
ADVISOR = parse_config(tomllib.loads(TEXT), "test_sim_dynamics.toml").airframes
SIM = read_specs(TEXT)
NAMES = ("trainer", "surveyor", "quad", "lagquad")  # rate-limited / lagged wing, quad, quad
WINGS, QUADS = NAMES[:2], NAMES[2:]
DT = 0.01  # s, the simulator's physics step


def _model(name: str, speed: float, course: float, control: float = 0.0) -> VehicleModel:
    m = VehicleModel(1, SIM[name], scene.PLANE, 100.0, -50.0, 500.0, course, speed, control=control)
    m.target = control
    return m


def _fly(m: VehicleModel, steps: int, every: int, target=None) -> np.ndarray:
    """North + i east of ``m`` every ``every`` physics steps (``steps`` steps in all, t = 0
    included); ``target(k)`` is the command at step k, if given."""
    out = [complex(m.north_m, m.east_m)]
    for k in range(steps):
        if target is not None:
            m.command(target(k))
        m.step(DT)
        if (k + 1) % every == 0:
            out.append(complex(m.north_m, m.east_m))
    return np.array(out)


def test_sim_reader_agrees_with_the_advisor_reader():
    """Two independent readers of the same file: same limits and responses in SI units."""
    for name in NAMES:
        a, s = ADVISOR[name], SIM[name]
        assert s.is_fixed_wing == a.is_fixed_wing
        assert s.max_control == pytest.approx(a.max_control, rel=1e-15)
        for got, want in (
            (s.control_rate_limit, a.response.rate_limit),
            (s.control_time_constant_s, a.response.time_constant_s),
        ):
            assert (got is None) == (want is None)
            assert want is None or got == pytest.approx(want, rel=1e-15)
        assert s.max_turn_rate(17.0) == pytest.approx(a.max_turn_rate(17.0), rel=1e-15)
        assert s.max_turn_rate(1.0) == pytest.approx(a.max_turn_rate(1.0), rel=1e-15)
        if not s.is_fixed_wing:
            assert s.max_accel_mps2 == a.max_accel_mps2


def test_sim_multirotor_accel_defaults_to_wpnav_accel():
    """Without max_accel_mps2 the simulator's multirotor has ArduCopter's default WPNAV_ACCEL,
    250 cm/s²; its path then turns at most at min(yaw-rate limit, 2.5/V)."""
    s = spec_from_table("q", {"kind": "multirotor", "max_yaw_rate_dps": 45, "yaw_accel_dps2": 90})
    assert s.max_accel_mps2 == 2.5
    assert s.max_turn_rate(10.0) == pytest.approx(0.25)  # 2.5 / 10 < 45°/s
    assert s.max_turn_rate(2.0) == pytest.approx(math.radians(45.0))  # 1.25 > 45°/s


@pytest.mark.parametrize(
    "table",
    [
        {"kind": "fixed_wing", "max_bank_deg": 30.0},  # no response
        {"kind": "fixed_wing", "max_bank_deg": 30.0, "roll_rate_dps": 60, "yaw_accel_dps2": 9},
        {"kind": "multirotor", "max_yaw_rate_dps": 45.0, "yaw_time_constant_s": -1.0},
        {"kind": "fixed_wing", "max_bank_deg": 95.0, "roll_rate_dps": 60.0},
        {"kind": "rocket", "max_bank_deg": 30.0, "roll_rate_dps": 60.0},
        {"kind": "fixed_wing", "max_bank_deg": "30", "roll_rate_dps": 60.0},
        {"kind": "multirotor", "max_yaw_rate_dps": 45, "yaw_accel_dps2": 9, "max_accel_mps2": 0},
        {"kind": "multirotor", "max_yaw_rate_dps": 45, "yaw_accel_dps2": 9, "max_accel_mps2": "2"},
    ],
)
def test_sim_reader_rejects_what_it_cannot_fly(table):
    with pytest.raises(VehicleSpecError, match="bad"):
        spec_from_table("bad", table)


# (a) RK4 at 2 ms sub-steps on a steady turn: the global error is ~V T (ω h)^4 ≈ 1e-9 m and
# rounding over 15 000 sub-steps ~1e-10 m, so 1e-6 m leaves room for neither a wrong g
# (9.81 instead of 9.80665 moves the trainer ~0.2 m in 30 s) nor a wrong sign.
STEADY_TOL_M = 1e-6


def _steady_error(name: str, frac: float, speed: float = 17.0, course_deg: float = 35.0):
    a = ADVISOR[name]
    control = frac * a.max_control
    rate = a.turn_rate_of(control, speed)  # the advisor's model (its own g)
    m = _model(name, speed, math.radians(course_deg), control)
    start = complex(m.north_m, m.east_m)
    got = _fly(m, 3000, 100)  # 30 s, sampled every second
    t = np.arange(31.0)
    want = start + speed * np.exp(1j * math.radians(course_deg)) * arc(rate, t)
    course_err = (m.course - math.radians(course_deg) - rate * 30.0 + math.pi) % (2 * math.pi)
    return np.abs(got - want).max(), abs(course_err - math.pi)


@pytest.mark.parametrize("name", WINGS)
@pytest.mark.parametrize("frac", [1.0, -0.55, 0.0])
def test_steady_turn_is_the_closed_form_arc(name, frac):
    pos_err, course_err = _steady_error(name, frac)
    assert pos_err < STEADY_TOL_M, pos_err
    assert course_err < 1e-9, course_err


@pytest.mark.parametrize("name", QUADS)
@pytest.mark.parametrize("frac", [1.0, -0.55])
def test_multirotor_yaws_at_its_rate_while_its_path_holds_its_velocity(name, frac):
    """A multirotor at a steady yaw rate with its velocity held: the nose turns at the rate
    (closed form), the path is the straight line (ArduCopter's velocity ignores the yaw)."""
    speed, course = 15.5, math.radians(35.0)
    rate = frac * SIM[name].max_control
    m = _model(name, speed, course, rate)
    m.command_velocity(None)
    start = complex(m.north_m, m.east_m)
    got = _fly(m, 3000, 100)
    want = start + speed * np.exp(1j * course) * np.arange(31.0)
    assert np.abs(got - want).max() < STEADY_TOL_M
    yaw_err = (m.yaw - course - rate * 30.0 + math.pi) % (2 * math.pi) - math.pi
    assert abs(yaw_err) < 1e-9
    assert m.course == pytest.approx(course, abs=1e-12) and m.speed_mps == pytest.approx(speed)


def test_steady_turn_check_catches_a_wrong_g(monkeypatch):
    monkeypatch.setattr(dynamics, "G_MPS2", 9.81)
    pos_err, _ = _steady_error("trainer", 1.0)
    assert pos_err > 100 * STEADY_TOL_M


# (b) The advisor's roll-in profile replaces the continuous response by constant pieces
# (roll_in's docstring: positions differ from the continuous response by centimetres). With a
# rate limit the pieces' mean rates are exact and 5 cm over 10 s (~180 m of path) is ample
# (measured ≤ 3.4 cm). With a first-order lag the 14 Simpson pieces cut off at 7τ leave a
# position offset that grows with the rate change Δr and τ², measured 0.022 V |Δr| τ² (4.9 cm
# for the surveyor's reversal, 10 cm for the brisker lagquad's): allowed 0.03 V |Δr| τ².
ROLL_IN_TOL_M = 0.05


def _roll_in_tol(name: str, speed: float, r0: float, sense: int) -> float:
    tau = SIM[name].control_time_constant_s
    if tau is None:
        return ROLL_IN_TOL_M
    dr = abs(sense * ADVISOR[name].max_turn_rate(speed) - r0)
    return max(ROLL_IN_TOL_M, 0.03 * speed * dr * tau**2)


@pytest.mark.parametrize("name", WINGS)
@pytest.mark.parametrize(("r0_frac", "sense"), [(0.0, 1), (0.0, -1), (0.6, -1), (-0.3, 1)])
def test_roll_in_follows_the_advisor_prediction(name, r0_frac, sense):
    a, speed, course = ADVISOR[name], 18.0, math.radians(-20.0)
    r0 = r0_frac * a.max_turn_rate(speed)
    m = _model(name, speed, course, a.control_of(r0, speed))
    track = Track(1, 0.0, m.north_m, m.east_m, m.alt_m, 0.0, speed, course, r0, a)
    n, e = fly(track, profile(a, speed, r0, sense, 0.0), np.arange(0.0, 10.05, 0.1))
    got = _fly(m, 1000, 10, target=lambda k: sense * SIM[name].max_control)
    err = np.abs(got - (n + 1j * e)).max()
    assert err < _roll_in_tol(name, speed, r0, sense), err
    # settled: a lag leaves e^(-10 s / τ) ≤ e^-20 ≈ 2e-9 of the change, a rate limit nothing
    assert m.turn_rate == pytest.approx(sense * a.max_turn_rate(speed), rel=1e-8)


@pytest.mark.parametrize("name", QUADS)
@pytest.mark.parametrize(("r0_frac", "sense"), [(0.0, 1), (0.0, -1), (0.6, -1), (-0.3, 1)])
def test_yaw_response_follows_the_advisor_prediction(name, r0_frac, sense):
    """The multirotor's yaw (its nose) against the advisor's yaw-response profile, at 2 m/s
    where the yaw-rate limit, not the acceleration, bounds the turn: headings agree to the
    profile's accuracy (exact mean rates for a rate limit; the lag's Simpson pieces)."""
    a, speed, course = ADVISOR[name], 2.0, math.radians(-20.0)
    assert a.max_turn_rate(speed) == a.max_yaw_rate  # the yaw limit binds at this speed
    r0 = r0_frac * a.max_yaw_rate
    m = _model(name, speed, course, r0)
    prof = profile(a, speed, r0, sense, 0.0)
    for _ in range(1000):
        m.command(sense * SIM[name].max_control)
        m.step(DT)
    heading, left = course, 10.0
    for d, w in zip(prof.durations, prof.rates, strict=True):
        heading += w * min(d, left)
        left -= min(d, left)
    err = (m.yaw - heading + math.pi) % (2 * math.pi) - math.pi
    tau = SIM[name].control_time_constant_s
    assert abs(err) < (1e-9 if tau is None else 1e-3), err
    assert m.turn_rate == pytest.approx(sense * a.max_yaw_rate, rel=1e-8)


# (c) The same ODE integrated by scipy (DOP853, rtol 1e-12), cut at every command change and,
# for a rate limit, where the control reaches its target (the right-hand side is smooth
# between those instants). Both integrators are accurate to ~1e-10 m here (measured
# ≤ 5e-11 m); 1e-6 m leaves room for neither a command applied one 10 ms step early or late
# nor a wrong g (the reference uses the advisor's) nor a wrong sign.
SCIPY_TOL_M = 1e-6


def _schedule(k: int) -> float:
    """Fraction of the maximum control commanded at physics step k (changes at 3 s and 8 s)."""
    return 1.0 if k < 300 else (-0.5 if k < 800 else 0.0)


def _reference(name: str, speed: float, course: float, t_eval: np.ndarray) -> np.ndarray:
    """North + i east by scipy: the fixed wing's course rate is g tan(φ)/V with the advisor's g
    (not the simulator's), the multirotor's is its yaw rate."""
    s = SIM[name]
    y = np.array([100.0, -50.0, course, 0.0])
    rate_limit, tau = s.control_rate_limit, s.control_time_constant_s
    cuts = [(0.0, 3.0, 1.0), (3.0, 8.0, -0.5), (8.0, t_eval[-1], 0.0)]
    pieces = []
    for t0, t1, frac in cuts:
        target = frac * s.max_control
        spans = [(t0, t1, None)]
        if rate_limit is not None:
            reach = t0 + abs(target - y[3]) / rate_limit
            slope = math.copysign(rate_limit, target - y[3])
            spans = [(t0, min(reach, t1), slope), (min(reach, t1), t1, 0.0)]
        for a, b, slope in spans:
            if b <= a:
                continue

            def rhs(t, x, slope=slope, target=target):
                turn = G * math.tan(x[3]) / speed if s.is_fixed_wing else x[3]
                cdot = (target - x[3]) / tau if slope is None else slope
                return [speed * math.cos(x[2]), speed * math.sin(x[2]), turn, cdot]

            inside = t_eval[(t_eval >= a) & (t_eval < b)]
            sol = solve_ivp(
                rhs, (a, b), y, method="DOP853", t_eval=[*inside, b], rtol=1e-12, atol=1e-12
            )
            pieces.append(sol.y[0, :-1] + 1j * sol.y[1, :-1])
            y = sol.y[:, -1]
    pieces.append(np.array([y[0] + 1j * y[1]]))
    return np.concatenate(pieces)


@pytest.mark.parametrize("name", WINGS)
def test_integration_against_scipy_dop853(name):
    speed, course = 16.0, math.radians(120.0)
    m = _model(name, speed, course)
    got = _fly(m, 1200, 10, target=lambda k: _schedule(k) * SIM[name].max_control)
    want = _reference(name, speed, course, np.round(np.arange(0.0, 12.05, 0.1), 9))
    err = np.abs(got - want).max()
    assert err < SCIPY_TOL_M, err


def _velocity_schedule(t: float, c0: float, v: float) -> tuple[complex, complex]:
    """The multirotor's velocity target and feed-forward (north + i east, m/s and m/s²) at
    ``t`` s: a 30° step of its direction (its acceleration saturates), a target turning at
    0.1 rad/s projected by its centripetal acceleration (1.6 m/s²) from 3 s, zero from 8 s
    (it decelerates at its limit and stops)."""
    if t < 3.0:
        return v * cmath.exp(1j * (c0 + math.radians(30.0))), 0j
    if t < 8.0:
        v0 = v * cmath.exp(1j * (c0 + math.radians(30.0)))
        a = 1j * 0.1 * v0
        return v0 + a * (t - 3.0), a
    return 0j, 0j


def _multirotor_reference(name: str, speed: float, course: float, t_eval: np.ndarray):
    """North + i east and the final yaw by scipy: v̇ = a* + (v*(t) - v)/τv clamped to
    |v̇| ≤ a_max, the yaw rate as the fixed wing's control (rate limit or lag)."""
    s = SIM[name]
    tau_v, a_max = dynamics.VELOCITY_TIME_CONSTANT_S, s.max_accel_mps2
    v0 = speed * cmath.exp(1j * course)
    y = np.array([100.0, -50.0, course, 0.0, v0.real, v0.imag])
    rate_limit, tau = s.control_rate_limit, s.control_time_constant_s
    pieces = []
    for t0, t1, frac in [(0.0, 3.0, 1.0), (3.0, 8.0, -0.5), (8.0, t_eval[-1], 0.0)]:
        target = frac * s.max_control
        spans = [(t0, t1, None)]
        if rate_limit is not None:
            reach = t0 + abs(target - y[3]) / rate_limit
            slope = math.copysign(rate_limit, target - y[3])
            spans = [(t0, min(reach, t1), slope), (min(reach, t1), t1, 0.0)]
        for a, b, slope in spans:
            if b <= a:
                continue

            def rhs(t, x, slope=slope, target=target):
                vt, ff = _velocity_schedule(t, course, speed)
                acc = ff + (vt - complex(x[4], x[5])) / tau_v
                if abs(acc) > a_max:
                    acc *= a_max / abs(acc)
                rdot = (target - x[3]) / tau if slope is None else slope
                return [x[4], x[5], x[3], rdot, acc.real, acc.imag]

            inside = t_eval[(t_eval >= a) & (t_eval < b)]
            sol = solve_ivp(
                rhs, (a, b), y, method="DOP853", t_eval=[*inside, b], rtol=1e-12, atol=1e-12
            )
            pieces.append(sol.y[0, :-1] + 1j * sol.y[1, :-1])
            y = sol.y[:, -1]
    pieces.append(np.array([y[0] + 1j * y[1]]))
    return np.concatenate(pieces), y[2]


@pytest.mark.parametrize("name", QUADS)
def test_multirotor_integration_against_scipy_dop853(name):
    """The velocity loop (saturating, projected, stopping) and the yaw against scipy; the
    simulator is given the target of each physics step's start, as ``SimVehicle`` does."""
    speed, course = 16.0, math.radians(120.0)
    m = _model(name, speed, course)
    out = [complex(m.north_m, m.east_m)]
    for k in range(1200):
        vt, ff = _velocity_schedule(k * DT, course, speed)
        m.command(_schedule(k) * SIM[name].max_control)
        m.command_velocity((vt.real, vt.imag), (ff.real, ff.imag))
        m.step(DT)
        if (k + 1) % 10 == 0:
            out.append(complex(m.north_m, m.east_m))
    want, yaw = _multirotor_reference(name, speed, course, np.round(np.arange(0.0, 12.05, 0.1), 9))
    err = np.abs(np.array(out) - want).max()
    assert err < SCIPY_TOL_M, err
    assert abs((m.yaw - yaw + math.pi) % (2 * math.pi) - math.pi) < 1e-9
    # stopping at its limit: the projected target left it at 16 √(1 + 0.5²) m/s at 8 s, and
    # while the error exceeds a_max τv the deceleration is a_max (2.5 or 4 m/s²) for 4 s
    assert m.speed_mps == pytest.approx(
        16.0 * math.sqrt(1.25) - 4.0 * SIM[name].max_accel_mps2, abs=0.05
    )
