"""Encounters flown by real ArduPilot SITL vehicles: where each takes off, which way, and the
mission that puts the pair on a collision course.

Each vehicle takes off in AUTO from its own home towards the other's track (NAV_TAKEOFF to
``ALT_M``) and then flies one long waypoint leg, so the encounter happens in level cruise
flight; the two legs are offset sideways by ``offset_m`` so the straight-line miss is small
but the tie-break is not an exact one. Head-on geometries meet at the middle whatever the
take-off timing; crossings rely on the two vehicles being armed in the same instant and
flying equal distances. Positions are given in metres north/east of the first vehicle's home
(the CMAC field, the SITL default) and converted with the project's WGS-84 tangent plane.

Parameters: each vehicle starts from ArduPilot's own SITL defaults for its model (the files
``sim_vehicle.py`` uses, found in the user's ArduPilot tree), plus the few set here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from advisor.physical.geodesy import TangentPlane
from link.vehicle_setup import MissionItem

HOME_LAT_DEG = -35.363261
HOME_LON_DEG = 149.165230
HOME_ALT_M = 584.0
ALT_M = 100.0
_TAKEOFF, _WAYPOINT = 22, 16


@dataclass(frozen=True)
class SitlVehicle:
    """One vehicle of a SITL encounter.

    :param sysid: its MAVLink system id.
    :param kind: "plane" (ArduPlane) or "copter" (ArduCopter).
    :param home_ne_m: its home, (north, east) m from the first vehicle's home.
    :param course_deg: the leg's course, degrees from north (its home heading too).
    :param leg_m: the leg's length from home, m.
    :param lateral_m: the leg's sideways offset, m (positive: to the right of the course).
    :param params: ArduPilot parameters set before flight, by name.
    """

    sysid: int
    kind: str
    home_ne_m: tuple[float, float]
    course_deg: float
    leg_m: float
    lateral_m: float = 0.0
    params: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class SitlScenario:
    """A SITL encounter: its ``name``, ``vehicles`` (two), the ``duration_s`` of the advisory
    run from the arming (s), and a one-line ``description``."""

    name: str
    vehicles: tuple[SitlVehicle, SitlVehicle]
    duration_s: float
    description: str

    def geodetic(self, ne_m: tuple[float, float]) -> tuple[float, float]:
        """(lat, lon) in degrees of the point ``ne_m`` (north, east, m from vehicle 1's home)."""
        plane = TangentPlane(math.radians(HOME_LAT_DEG), math.radians(HOME_LON_DEG), 0.0)
        lat, lon, _ = plane.from_ned([ne_m[0], ne_m[1], 0.0])
        return math.degrees(lat), math.degrees(lon)

    def home(self, v: SitlVehicle) -> str:
        """SITL's ``--home`` value for vehicle ``v``: "lat,lon,alt,heading"."""
        lat, lon = self.geodetic(v.home_ne_m)
        return f"{lat:.7f},{lon:.7f},{HOME_ALT_M:g},{v.course_deg % 360:g}"

    def mission(self, v: SitlVehicle) -> list[MissionItem]:
        """Vehicle ``v``'s mission: home, take-off to ``ALT_M``, the leg's end."""
        c = math.radians(v.course_deg)
        n0, e0 = v.home_ne_m
        side = (-math.sin(c) * v.lateral_m, math.cos(c) * v.lateral_m)
        end = (n0 + v.leg_m * math.cos(c) + side[0], e0 + v.leg_m * math.sin(c) + side[1])
        home = self.geodetic(v.home_ne_m)
        lat, lon = self.geodetic(end)
        pitch = 15.0 if v.kind == "plane" else 0.0
        return [
            MissionItem(_WAYPOINT, home[0], home[1], 0.0),
            MissionItem(_TAKEOFF, 0.0, 0.0, ALT_M, pitch),
            MissionItem(_WAYPOINT, lat, lon, ALT_M),
        ]


#: ArduCopter parameters for a copter that cruises like a slow plane: AUTO may arm and take
#: off without throttle (AUTO_OPTIONS 3), 15 m/s legs (it flew 15.2 m/s; asked for 17 it still
#: flew 15.2), 5 m/s climb, 5 m/s² horizontal acceleration (the limit of its path's turn: a/V).
_COPTER = {
    "AUTO_OPTIONS": 3,
    "WPNAV_SPEED": 1500,
    "WPNAV_SPEED_UP": 500,
    "WPNAV_ACCEL": 500,
    "ANGLE_MAX": 4500,
}
#: ArduPlane slow enough to fly with that copter: at AIRSPEED_CRUISE 16 it flew 17.0 m/s over
#: the ground, a speed ratio of 0.89 that is refused until the synthesis covers unequal speeds.
_SLOW_PLANE = {"AIRSPEED_CRUISE": 14}

SCENARIOS: dict[str, SitlScenario] = {
    s.name: s
    for s in (
        SitlScenario(
            "head_on",
            (
                SitlVehicle(1, "plane", (0.0, 0.0), 0.0, 6000.0, -5.0),
                SitlVehicle(2, "plane", (3000.0, 0.0), 180.0, 6000.0, -5.0),
            ),
            150.0,
            "two ArduPlanes head-on from homes 3 km apart, legs 10 m apart",
        ),
        SitlScenario(
            "crossing_90",
            (
                SitlVehicle(1, "plane", (0.0, 0.0), 0.0, 5000.0),
                SitlVehicle(2, "plane", (1800.0, 1800.0), 270.0, 5000.0),
            ),
            150.0,
            "two ArduPlanes crossing at 90 degrees, 1.8 km from the crossing each",
        ),
        SitlScenario(
            "plane_copter",
            (
                SitlVehicle(1, "plane", (0.0, 0.0), 0.0, 6000.0, -5.0, _SLOW_PLANE),
                SitlVehicle(2, "copter", (2200.0, 0.0), 180.0, 6000.0, -5.0, _COPTER),
            ),
            170.0,
            "an ArduPlane at 14 m/s airspeed head-on with an ArduCopter at 15 m/s",
        ),
    )
}
