"""Encounters for the advisory tests: two simulated vehicles (sim.dynamics) flown in closed
loop with an Advisor, at a fixed update rate, with optional seeded GPS noise."""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field

import numpy as np

from advisor.formats.airframe_file import default_config, default_file_text, parse_config
from advisor.physical.advisory import Advisor, AlertState
from advisor.physical.airframes import Airframe, Config, Response
from advisor.physical.geodesy import TangentPlane
from sim.dynamics import VehicleModel
from sim.vehicle_spec import read_specs

#: The packaged default airframes with four vehicles (the tests' encounters).
CONFIG_TEXT = default_file_text({1: "trainer", 2: "surveyor", 3: "quad", 4: "trainer"})

#: The simulator's own reading of the same airframes (its truth does not use the advisor's).
SPECS = read_specs(CONFIG_TEXT)

PLANE = TangentPlane(math.radians(47.3), math.radians(8.5), 0.0)

_DEFAULTS = default_config({1: "trainer", 2: "quad"})
#: An airframe of every roll-in kind: fixed wings with a roll-rate limit (trainer) or a time
#: constant (surveyor), multirotors with a yaw-acceleration limit (quad) or a time constant.
ROLL_IN_AIRFRAMES = [
    _DEFAULTS.airframes["trainer"],
    _DEFAULTS.airframes["surveyor"],
    _DEFAULTS.airframes["quad"],
    Airframe(
        "lag_quad",
        "multirotor",
        "yaw_rate",
        Response(time_constant_s=0.4),
        max_yaw_rate=math.radians(40.0),
    ),
]


def config(**alerting) -> Config:
    data = tomllib.loads(CONFIG_TEXT)
    data["alerting"].update(alerting)
    return parse_config(data, "scene.toml")


def vehicle(cfg: Config, sysid, north, east, course_deg, speed, alt=500.0, control=0.0):
    """Simulated vehicle ``sysid`` flying airframe ``cfg.vehicles[sysid]`` (the simulator's
    own spec of it), at (north, east, alt) m, course in degrees, speed m/s, initial control
    (bank rad or yaw rate rad/s)."""
    return VehicleModel(
        sysid,
        SPECS[cfg.vehicles[sysid]],
        PLANE,
        north,
        east,
        alt,
        math.radians(course_deg),
        speed,
        control=control,
    )


@dataclass
class Run:
    advisories: list = field(default_factory=list)
    min_separation_m: float = math.inf
    time_of_min_s: float = 0.0

    @property
    def states(self) -> list[AlertState]:
        """The sequence of distinct alerting states."""
        out: list[AlertState] = []
        for a in self.advisories:
            if not out or out[-1] is not a.state:
                out.append(a.state)
        return out

    def first(self, state: AlertState):
        return next(a for a in self.advisories if a.state is state)


def fly(
    cfg: Config,
    v1: VehicleModel,
    v2: VehicleModel,
    duration_s: float,
    *,
    rate_hz: float = 10.0,
    dt: float = 0.01,
    gps_sigma_m: float = 0.0,
    seed: int = 0,
    reference: int | None = None,
) -> Run:
    """Closed loop: truth at ``dt``, the advisor at ``rate_hz``; commands go to the truth."""
    advisor = Advisor(cfg, reference_sysid=reference)
    rng = np.random.default_rng(seed)
    run = Run()
    t = 0.0
    every = round(1.0 / (rate_hz * dt))
    k = 0
    while t < duration_s:
        if k % every == 0:
            states = [v.state(t, rng, gps_sigma_m) for v in (v1, v2)]
            adv = advisor.update(states, t)
            run.advisories.append(adv)
            for v in (v1, v2):
                c = adv.commands.get(v.sysid)
                if c is not None:
                    v.command(c.value)
                elif adv.state is not AlertState.RESOLUTION:
                    v.command(0.0)  # recovery: wings level / no yaw
        sep = math.hypot(v1.north_m - v2.north_m, v1.east_m - v2.east_m)
        if sep < run.min_separation_m:
            run.min_separation_m, run.time_of_min_s = sep, t
        v1.step(dt)
        v2.step(dt)
        t += dt
        k += 1
    return run


def meeting(
    cfg: Config,
    a: int,
    b: int,
    crossing_deg: float,
    va: float,
    vb: float,
    t_meet: float = 40.0,
    miss_m: float = 10.0,
):
    """Vehicle a heads north from the origin; vehicle b crosses its track at ``crossing_deg``
    (180 = head-on) so that, flying straight, they pass ``miss_m`` apart after ``t_meet``."""
    c = math.radians(crossing_deg)
    pn, pe = va * t_meet, miss_m  # where b should be at t_meet
    bn, be = pn - vb * t_meet * math.cos(c), pe - vb * t_meet * math.sin(c)
    return vehicle(cfg, a, 0.0, 0.0, 0.0, va), vehicle(cfg, b, bn, be, crossing_deg, vb)
