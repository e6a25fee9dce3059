"""The compiled physics step (sim.dynamics_kernel, called by sim.dynamics.VehicleModel.step),
and the interpreted one ``python -m sim`` runs (``dynamics.COMPILED`` False), give the very
same floats as the pure-Python step of before (tests/dynamics_reference.py,
the code before numba, the oracle): compared with ``==`` over a seeded sweep of random states,
targets and steps, for every airframe of the packaged airframe file plus a multirotor with a
lagged yaw (none among the defaults), and over every control path: lag, rate limit reaching its
target inside a sub-step or not, zero error, velocity targets with feed-forward (clamped or
not), a stopped multirotor. And the kernel's ``hypot`` is CPython's ``math.hypot`` bit for bit
(numba's own is the C library's, which differs in the last bit)."""

from __future__ import annotations

import math
import random

import dynamics_reference as ref
import pytest

from sim import dynamics
from sim.dynamics_kernel import hypot
from sim.vehicle_spec import default_specs_text, read_specs

import scene

LAGQUAD = """
[airframes.lagquad]
kind = "multirotor"
max_yaw_rate_dps = 60.0
yaw_time_constant_s = 0.4
max_accel_mps2 = 4.0
"""
SPECS = read_specs(default_specs_text()) | read_specs(LAGQUAD)
#: The fields a step changes (and those it reads, which must not change otherwise).
FIELDS = (
    "north_m", "east_m", "alt_m", "course", "speed_mps", "control", "target", "yaw",
    "vn_mps", "ve_mps", "vel_target", "accel_ff",
)  # fmt: skip
N_CASES = 3000  # per airframe (four airframes, one to three steps each: > 10⁴ states)


def _pair(spec, r: random.Random):
    """The same random state in the new model and in the reference one."""
    fw = spec.is_fixed_wing
    lim = spec.max_control
    speed = r.choice((r.uniform(10.0, 40.0), r.uniform(0.0, 15.0))) if not fw else r.uniform(8, 40)
    # positions near 0 too: far out, a last-bit change of the step's increment is rounded away
    north, east = (r.choice((r.uniform(-5e3, 5e3), r.uniform(-1.0, 1.0), 0.0)) for _ in "ne")
    kw = dict(
        sysid=1, spec=spec, plane=scene.PLANE, north_m=north, east_m=east,
        alt_m=r.uniform(0.0, 1e3),
        course=r.choice((r.uniform(0.0, 2 * math.pi), 0.0, 1e-3)), speed_mps=speed,
        climb_mps=r.uniform(-2, 2),
        control=r.uniform(-lim, lim),
    )  # fmt: skip
    if not fw:
        kw["yaw"] = r.uniform(-10.0, 10.0)
        if r.random() < 0.1:  # stopped
            kw["vn_mps"] = kw["ve_mps"] = 0.0
            kw["speed_mps"] = 0.0
    return dynamics.VehicleModel(**kw), ref.VehicleModel(**kw)


def _command(models, spec, r: random.Random) -> None:
    lim = spec.max_control
    u = models[0].control
    pick = r.random()
    if pick < 0.15:  # zero error (the rate limit's err == 0 path)
        value = u
    elif pick < 0.35:  # reached inside the step: within a sub-step's reach, or a bit more
        rate = spec.control_rate_limit or 1.0
        value = u + r.uniform(-1.0, 1.0) * rate * r.choice((0.002, 0.01, 0.03))
    else:
        value = r.uniform(-1.3 * lim, 1.3 * lim)  # clamped beyond the limit too
    vel = acc = None
    if not spec.is_fixed_wing:
        p = r.random()
        if p < 0.3:
            vel, acc = None, (0.0, 0.0)  # hold the velocity
        elif p < 0.5:
            vel, acc = (0.0, 0.0), (0.0, 0.0)  # stop
        else:
            s = r.uniform(0.0, 30.0)
            vel = (r.uniform(-s, s), r.uniform(-s, s))
            acc = (r.uniform(-4.0, 4.0), r.uniform(-4.0, 4.0))  # clamped at a_max or not
    for m in models:
        m.command(value)
        if vel is not None or acc is not None:
            m.command_velocity(vel, acc)


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "interpreted"])
@pytest.mark.parametrize("name", sorted(SPECS))
def test_the_step_is_the_pure_python_one_of_before_bit_for_bit(monkeypatch, name, compiled):
    monkeypatch.setattr(dynamics, "COMPILED", compiled)
    spec = SPECS[name]
    r = random.Random(f"kernel-{name}")
    paths = set()
    for _ in range(N_CASES):
        new, old = _pair(spec, r)
        for _ in range(r.randint(1, 3)):
            _command((new, old), spec, r)
            dt = r.choice((0.01, 0.01, r.uniform(1e-4, 0.05)))
            err = new.target - new.control
            limit = spec.control_rate_limit
            if limit is None:
                paths.add("lag")
            elif err == 0.0:
                paths.add("zero error")
            elif abs(err) / limit < dt:
                paths.add("reached inside")
            else:
                paths.add("rate limited")
            new.step(dt)
            old.step(dt)
            for f in FIELDS:
                a, b = getattr(new, f), getattr(old, f)
                assert a == b, (name, f, a, b)
                assert type(a) is type(b), (name, f, type(a), type(b))
    expected = {"lag"} if spec.control_rate_limit is None else {"zero error", "reached inside"}
    assert expected <= paths


def test_a_stopped_multirotor_keeps_its_course_as_before():
    spec = SPECS["quad"]
    kw = dict(
        sysid=1, spec=spec, plane=scene.PLANE, north_m=0.0, east_m=0.0, alt_m=100.0,
        course=1.25, speed_mps=0.0, vn_mps=0.0, ve_mps=0.0,
    )  # fmt: skip
    new, old = dynamics.VehicleModel(**kw), ref.VehicleModel(**kw)
    for m in (new, old):
        m.command_velocity((0.0, 0.0))
        m.step(0.01)
    assert new.course == old.course == 1.25
    assert new.speed_mps == old.speed_mps == 0.0


def test_hypot_is_cpythons_bit_for_bit():
    r = random.Random(7)
    cases = [(0.0, 0.0), (-0.0, 3.0), (3.0, 4.0), (math.inf, math.nan), (math.nan, 1.0)]
    cases += [(5e-324, 1e-310), (1e308, 1e308), (-2.5, 1e-20)]
    for _ in range(100_000):
        k = r.choice((1e-3, 1.0, 10.0, 1e3, 1e150, 1e-300))
        cases.append((r.uniform(-k, k), r.uniform(-k, k)))
    for x, y in cases:
        a, b = hypot(x, y), math.hypot(x, y)
        assert a == b or (math.isnan(a) and math.isnan(b)), (x, y, a, b)
