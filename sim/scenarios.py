"""Named encounters for the simulated pair, and seeded random ones for Monte-Carlo; and
encounters of three and four vehicles (``MANY_NAMES``).

Every scenario is a pair of airframes (its own airframe file, written by ``pairadvisor sim
--airframes-out``) and initial states set so that the encounter is real: flying straight, the
pair would pass closer than the required miss. Vehicles start in AUTO on a mission leg along
their initial course, which is what they return to afterwards.

Two scenarios start *on* a feature of the synthesis, placed so that when a command sent at
t = 0 takes effect (after the configured latency, flying straight) the pair sits on it:
``tie_break`` on an RR-LL dispersal point (RR and LL give the same miss; the paper's rule
names the shorter one) and ``near_triple`` at the triple point. Their first advisory cycle
is at t = 0 in the lockstep mode, where the simulator waits for the advisor before moving.

More than two vehicles (``sim.options.MANY_NAMES``; system ids 1 to N, one airframe each):
``three_way`` (three fixed wings converging from 120° apart), ``third_party`` (a head-on pair
beside a third vehicle that the pair's own turn, LL as in ``head_on``, would run into) and
``four_way`` (four vehicles converging from four sides, one of them a quadcopter). Flying
straight, some pair of each passes closer than the required miss.
"""

from __future__ import annotations

import functools
import math
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, replace

from advisor.formats.airframe_file import default_config, default_file_text, parse_config
from advisor.physical.airframes import Config
from advisor.physical.geodesy import TangentPlane

from .dynamics import VehicleModel
from .options import MANY_NAMES, NAMES
from .vehicle import SimVehicle, Waypoint
from .vehicle_spec import read_specs

#: ArduPilot SITL's default home (CMAC, Canberra).
HOME_LAT_DEG = -35.363261
HOME_LON_DEG = 149.165230
ALT_M = 584.0 + 100.0
#: How long the first two vehicles have been up at simulator time 0 (s); a vehicle k > 2 has
#: been up ``BOOT_STEP_S`` longer than vehicle k - 1.
BOOT_OFFSETS_S = (37.0, 123.0)
BOOT_STEP_S = 86.0


def boot_offsets(n: int) -> tuple[float, ...]:
    """A distinct boot offset (s) for each of ``n`` vehicles: ``BOOT_OFFSETS_S`` for the first
    two (every two-vehicle run repeats as before), then ``BOOT_STEP_S`` apart."""
    more = tuple(BOOT_OFFSETS_S[-1] + BOOT_STEP_S * k for k in range(1, n - 1))
    return (BOOT_OFFSETS_S + more)[:n]


@dataclass(frozen=True)
class Start:
    """One vehicle's start: system id, airframe name, position (m from the home point, north
    and east), course (degrees clockwise from north), ground speed (m/s), altitude (m)."""

    sysid: int
    airframe: str
    north_m: float
    east_m: float
    course_deg: float
    speed_mps: float
    alt_m: float = ALT_M


@dataclass(frozen=True)
class Scenario:
    """A named encounter: the vehicles' starts (two, or more for ``MANY_NAMES``; distinct
    system ids), how long to fly (s) and, where the scenario is built on the paper's
    tie-break rule, the strategy it expects."""

    name: str
    description: str
    starts: tuple[Start, ...]
    duration_s: float = 90.0
    expect_strategy: str | None = None  # the paper's rule, where the scenario is built on it
    uncontrolled: tuple[int, ...] = ()  # ``controlled = false`` in its airframe file

    def __post_init__(self) -> None:
        ids = [s.sysid for s in self.starts]
        if len(ids) < 2 or len(set(ids)) != len(ids):
            raise ValueError(f"scenario {self.name}: two or more distinct system ids, got {ids}")

    def airframe_toml(self) -> str:
        """The advisor's airframe file for this scenario: the packaged defaults and its
        vehicles, those it may not command marked ``controlled = false``."""
        text = default_file_text({s.sysid: s.airframe for s in self.starts})
        for s in self.starts:
            if s.sysid in self.uncontrolled:
                line = f'{s.sysid} = "{s.airframe}"'
                text = text.replace(
                    line, f'{s.sysid} = {{ airframe = "{s.airframe}", controlled = false }}'
                )
        return text

    def config(self) -> Config:
        """The advisor's configuration for this scenario (its airframe file, parsed by the
        advisor; the simulator's vehicles read the same text with ``sim.vehicle_spec``)."""
        return parse_config(tomllib.loads(self.airframe_toml()), f"scenario {self.name}")

    def plane(self) -> TangentPlane:
        """The tangent plane at the home point (ArduPilot SITL's default), sea level."""
        return TangentPlane(math.radians(HOME_LAT_DEG), math.radians(HOME_LON_DEG), 0.0)

    def vehicles(self, epoch_s: float = 0.0, boot_offsets_s=None) -> list[SimVehicle]:
        """The vehicles as simulated in AUTO on their mission legs, their dynamics from the
        simulator's own reading of the scenario's airframe file (``sim.vehicle_spec``), in
        the order of ``starts``. ``epoch_s`` is the unix time at simulator time 0,
        ``boot_offsets_s`` how long (s) each vehicle has been up at simulator time 0, one per
        start (default ``boot_offsets``: 37 and 123 s for the first two)."""
        specs, plane = read_specs(self.airframe_toml()), self.plane()
        if boot_offsets_s is None:
            boot_offsets_s = boot_offsets(len(self.starts))
        out = []
        for s, boot in zip(self.starts, boot_offsets_s, strict=True):
            m = VehicleModel(
                s.sysid,
                specs[s.airframe],
                plane,
                s.north_m,
                s.east_m,
                s.alt_m,
                math.radians(s.course_deg),
                s.speed_mps,
            )
            c = m.course
            leg = [Waypoint(s.north_m + 6000.0 * math.cos(c), s.east_m + 6000.0 * math.sin(c))]
            out.append(SimVehicle(m, leg, boot_time_s=-boot, epoch_s=epoch_s))
        return out


def _meeting(name, desc, a, b, crossing_deg, va, vb, t_meet=40.0, miss_m=12.0, **kw):
    """Vehicle a flies north from the origin; b crosses its track at ``crossing_deg`` so that,
    flying straight, they would pass ``miss_m`` apart after ``t_meet`` seconds."""
    c = math.radians(crossing_deg)
    pn, pe = va * t_meet, miss_m
    bn, be = pn - vb * t_meet * math.cos(c), pe - vb * t_meet * math.sin(c)
    return Scenario(
        name, desc, (Start(1, a, 0.0, 0.0, 0.0, va), Start(2, b, bn, be, crossing_deg, vb)), **kw
    )


def _converging(name, desc, legs, t_meet=40.0, **kw):
    """Vehicles 1, 2, … on ``legs`` = (airframe, course deg, speed m/s, north m, east m): each
    placed so that, flying straight, it is at that point (m from home) after ``t_meet`` s."""
    starts = []
    for sysid, (airframe, course_deg, v, n, e) in enumerate(legs, start=1):
        c = math.radians(course_deg)
        bn, be = n - v * t_meet * math.cos(c), e - v * t_meet * math.sin(c)
        starts.append(Start(sysid, airframe, bn, be, course_deg, v))
    return Scenario(name, desc, tuple(starts), **kw)


def _third_party() -> Scenario:
    """``head_on``'s pair (the same starts) and a surveyor flying south 130 m west of the
    pair's axis, abeam of the trainer when its LL turn (``head_on``'s advisory, from 34.4 s)
    has carried it some 95 m west: that turn brings the two within the required miss (33 m
    with LL at the bank limit from 34.4 to 37.6 s and AUTO after; RR keeps every pair clear).
    Flying straight it passes 130 m from the trainer (and flies 211 m from the surveyor)."""
    pair = _named("head_on").starts
    third = Start(3, _FQ, 1596.0, -130.0, 180.0, 18.0)
    desc = (
        "head-on pair (as head_on) and a surveyor flying the other way 130 m to the west: "
        "the pair's own LL turn runs the trainer into it"
    )
    return Scenario("third_party", desc, (*pair, third))


def _rates(a: str, b: str, speed: float) -> tuple[float, float]:
    cfg = default_config({1: a, 2: b})
    return cfg.airframe_of(1).max_turn_rate(speed), cfg.airframe_of(2).max_turn_rate(speed)


def _on_synthesis_point(name, desc, theta_deg, miss_m=None, triple=False, **kw):
    """Trainer (1) and surveyor (2) at 18 m/s placed on the RR-LL curve (or the triple point)
    at the moment a command sent at t = 0 takes effect."""
    from advisor import Curve, dispersal_point, triple_point

    V = 18.0
    w1, w2 = _rates("trainer", "surveyor", V)
    R1, omega = V / w1, w2 / w1
    theta = math.radians(theta_deg)
    if triple:
        p = triple_point(theta, omega)
        x, y = p.x, p.y
    else:
        p = dispersal_point(Curve.RR_LL, theta, omega, miss_m / R1)
        x, y = p.x, p.y
    lat = default_config({1: "trainer"}).alerting.latency_s
    back = V * lat
    n2 = y * R1 - back * math.cos(theta)
    e2 = x * R1 - back * math.sin(theta)
    return Scenario(
        name,
        desc,
        (Start(1, "trainer", -back, 0.0, 0.0, V), Start(2, "surveyor", n2, e2, theta_deg, V)),
        **kw,
    )


_TS, _FQ = "trainer", "surveyor"

#: How each named scenario is built (two of them run the dispersal continuation, so building
#: waits until a scenario is asked for).
_BUILDERS: dict[str, Callable[[], Scenario]] = {
    "head_on": lambda: _meeting(
        "head_on", "trainer and surveyor head-on, 12 m apart", _TS, _FQ, 180.0, 18.0, 18.0
    ),
    "crossing_90": lambda: _meeting(
        "crossing_90", "trainer and surveyor crossing at 90°", _TS, _FQ, 90.0, 18.0, 18.0
    ),
    "crossing_120": lambda: _meeting(
        "crossing_120", "crossing at 120°, the surveyor from the right", _TS, _FQ, 240.0, 18.0, 18.0
    ),
    "overtaking": lambda: Scenario(
        "overtaking",
        "the surveyor (19.8 m/s) overtakes the trainer (18 m/s) 8 m to its side",
        (Start(1, _TS, 0.0, 0.0, 0.0, 18.0), Start(2, _FQ, -150.0, 8.0, 0.0, 19.8)),
        duration_s=150.0,
    ),
    "fixed_wing_quad": lambda: _meeting(
        "fixed_wing_quad",
        "surveyor (16 m/s, 20°/s) and a quadcopter (15.5 m/s, its path 9.2°/s = 2.5 m/s² / V: "
        "ω ≈ 0.46) crossing at 100°",
        _FQ,
        "quad",
        100.0,
        16.0,
        15.5,
    ),
    "trainer_quad": lambda: _meeting(
        "trainer_quad",
        "the example file's pair at their own speeds: trainer (17 m/s) and quadcopter "
        "(10 m/s, ν = 0.59) crossing at 120°",
        _TS,
        "quad",
        120.0,
        17.0,
        10.0,
    ),
    "fast_slow_wing": lambda: _meeting(
        "fast_slow_wing",
        "a fast and a slow fixed wing: surveyor (26 m/s) meeting the trainer (14 m/s, "
        "ν = 1.86) at 150°",
        _TS,
        _FQ,
        150.0,
        14.0,
        26.0,
    ),
    "quad_switch": lambda: _meeting(
        "quad_switch",
        "the trainer (17 m/s) overtaking-crossing the quadcopter (10 m/s) at 10°, 30 m to its "
        "side: LR, the quad (the slower) switching to straight flight",
        _TS,
        "quad",
        10.0,
        17.0,
        10.0,
        miss_m=30.0,
    ),
    "tie_break": lambda: _on_synthesis_point(
        "tie_break",
        "on an RR-LL dispersal point (θ0 = 150°, ω = 0.58): "
        "RR and LL tie, the shorter maneuver (LL) wins",
        150.0,
        miss_m=78.0,
        expect_strategy="LL",
        duration_s=60.0,
    ),
    "near_triple": lambda: _on_synthesis_point(
        "near_triple",
        "at the triple point (θ0 = 145°, ω = 0.58): RR, LL and RL within a metre",
        145.0,
        triple=True,
        duration_s=60.0,
    ),
    "intruder": lambda: _meeting(
        "intruder",
        "head_on with the surveyor not controlled (controlled = false): the trainer turns alone",
        _TS,
        _FQ,
        180.0,
        18.0,
        18.0,
        uncontrolled=(2,),
    ),
}


#: How each scenario of more than two vehicles is built (``MANY_NAMES`` order).
_MANY_BUILDERS: dict[str, Callable[[], Scenario]] = {
    "three_way": lambda: _converging(
        "three_way",
        "three fixed wings (trainer, surveyor, trainer, 18 m/s) converging from 120° apart, "
        "all within 12 m of one point at t = 40 s",
        [
            (_TS, 0.0, 18.0, 720.0, 0.0),
            (_FQ, 120.0, 18.0, 726.0, 10.0),
            (_TS, 240.0, 18.0, 712.0, 8.0),
        ],
    ),
    "third_party": _third_party,
    "four_way": lambda: _converging(
        "four_way",
        "four vehicles from four sides, each passing 8 m to its right of one point at t = 40 s: "
        "trainer north, surveyor west, trainer south (18 m/s), a quadcopter east (10 m/s)",
        [
            (_TS, 0.0, 18.0, 720.0, 0.0),
            (_FQ, 270.0, 18.0, 728.0, -8.0),
            (_TS, 180.0, 18.0, 720.0, -16.0),
            ("quad", 90.0, 10.0, 712.0, -8.0),
        ],
    ),
}


@functools.cache
def _named(name: str) -> Scenario:
    return (_BUILDERS.get(name) or _MANY_BUILDERS[name])()


def _check_names() -> None:
    if tuple(_BUILDERS) != NAMES:
        raise RuntimeError(f"sim.options.NAMES {NAMES} does not list {tuple(_BUILDERS)}")
    if tuple(_MANY_BUILDERS) != MANY_NAMES:
        raise RuntimeError(f"sim.options.MANY_NAMES {MANY_NAMES} != {tuple(_MANY_BUILDERS)}")


def scenarios() -> dict[str, Scenario]:
    """Every named pair scenario, in ``NAMES`` order, built on first use."""
    _check_names()
    return {name: _named(name) for name in NAMES}


def many_scenarios() -> dict[str, Scenario]:
    """Every named scenario of more than two vehicles, in ``MANY_NAMES`` order."""
    _check_names()
    return {name: _named(name) for name in MANY_NAMES}


def random_scenario(seed: int, altitudes: bool = False) -> Scenario:
    """The encounter model's draw for ``seed`` (``sim.encounter_model``, which documents the
    distributions): airframes, crossing angle, speeds, straight-line miss below the required
    one, meeting 35-50 s after the start; named ``random_SEED``. ``altitudes``: the same, with
    vehicle 2 at its drawn altitude offset (``draw_altitude_offset``), named ``random3d_SEED``.

    ``seed``: the seed of numpy's generator (the same seed, the same scenario)."""
    from .encounter_model import draw, draw_altitude_offset

    d = draw(seed)
    kind = "random3d" if altitudes else "random"
    desc = f"random encounter (seed {seed}{', altitude offset' if altitudes else ''})"
    sc = _meeting(
        f"{kind}_{seed}", desc, d.a, d.b, d.crossing_deg, d.va, d.vb, t_meet=d.t_meet,
        miss_m=d.miss_m,
    )  # fmt: skip
    if not altitudes:
        return sc
    b = sc.starts[1]
    b = replace(b, alt_m=b.alt_m + draw_altitude_offset(seed))
    return replace(sc, starts=(sc.starts[0], b))


def get(name: str) -> Scenario:
    """The named scenario ``name`` (``NAMES``, ``MANY_NAMES``), ``random_SEED`` or
    ``random3d_SEED``; KeyError otherwise."""
    if name in _BUILDERS or name in _MANY_BUILDERS:
        return _named(name)
    kind, _, seed = name.partition("_")
    if kind in ("random", "random3d") and seed.lstrip("-").isdigit():
        return random_scenario(int(seed), altitudes=kind == "random3d")
    known = ", ".join(NAMES + MANY_NAMES)
    raise KeyError(
        f"unknown scenario {name!r}: choose one of {known}, random_SEED or random3d_SEED"
    )


__all__ = [
    "MANY_NAMES",
    "NAMES",
    "Scenario",
    "Start",
    "boot_offsets",
    "get",
    "many_scenarios",
    "random_scenario",
    "scenarios",
]
