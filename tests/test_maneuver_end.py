"""Two defects found flying ArduPlane SITL (crossing_90), held here on the project's own
simulator and on hand-made states.

1. The maneuver ends at its first closest approach: from then on both fly straight
   (commands 0) until released. Holding the max-rate turn instead kept the pair in GUIDED
   and turning; a switch later reversed one turn and the planes passed 31 m apart.
2. The tangent plane follows the vehicles: ArduPilot reports positions near (0, 0) before its
   first GPS fix, and a plane anchored there put SITL's encounter 15 000 km from its origin
   (courses 20° off, speeds 13 % low).
"""

from __future__ import annotations

import itertools
import math

import pytest

from advisor.physical.advisory import ANCHOR_RANGE_M, Advisor
from advisor.physical.advisory import AlertState as S
from advisor.physical.encounter import VehicleState

import scene


@pytest.mark.parametrize("crossing_deg", [60.0, 90.0, 120.0])
def test_past_the_closest_approach_both_fly_straight_and_are_released(crossing_deg):
    """Two trainers (65° bank, 16 m/s) crossing: after the engagement the commands are the
    strategy's turns until the range opens, then 0 (wings level) with one
    ``maneuver_complete`` event, and the pair is released; the range never closes again
    while straight (the truth: sim.dynamics)."""
    cfg = scene.config()
    v1, v4 = scene.meeting(cfg, 1, 4, crossing_deg, 16.0, 16.0, t_meet=30.0, miss_m=2.0)
    run = scene.fly(cfg, v1, v4, 90.0)  # 60°: opening at 5.6 m/s, released at 300 m (62 s)
    assert run.states[:2] == [S.TRAFFIC, S.RESOLUTION]
    assert S.CLEAR_OF_CONFLICT in run.states
    res = [a for a in run.advisories if a.state is S.RESOLUTION]
    straight = [a for a in res if "both fly straight" in a.reason]
    turning = [a for a in res if a not in straight]
    assert turning and straight
    assert turning[-1].time_s < straight[0].time_s  # turns first, then straight
    assert all(abs(c.value) > 0 for a in turning for c in a.commands.values())
    assert all(c.value == 0.0 for a in straight for c in a.commands.values())
    assert sum("maneuver_complete" in a.events for a in run.advisories) == 1
    ranges = [a.range_m for a in straight]
    assert all(r2 >= r1 - 1e-6 for r1, r2 in itertools.pairwise(ranges))
    assert run.min_separation_m >= 50.0


def _state(sysid, lat_deg, lon_deg, vn, ve, t):
    return VehicleState(
        sysid=sysid,
        time_s=t,
        lat_rad=math.radians(lat_deg),
        lon_rad=math.radians(lon_deg),
        alt_m=100.0,
        vn_mps=vn,
        ve_mps=ve,
        vd_mps=0.0,
        heading_rad=None,
        roll_rad=0.0,
        yaw_rate_rps=None,
    )


def test_the_tangent_plane_follows_the_vehicles_after_their_first_fix():
    """First states near (0, 0) (ArduPilot before its GPS fix), then the true ones at CMAC
    (-35.36°, 149.17°), 1.8 km apart, northbound and westbound at 23.5 m/s: the tracks have
    the true courses (0°, -90°) and speeds, and the range is the true 1.8 km·√2 (hand)."""
    cfg = scene.config()
    adv = Advisor(cfg)
    adv.update([_state(1, 0.000284, -0.0000635, 0, 0, 0.0), _state(4, 0.0, 0.0, 0, 0, 0.0)], 0.0)
    lat0, lon0 = -35.363261, 149.165230
    dlat = 1800.0 / 110_946.0  # m per degree of latitude at -35.36° (WGS-84), near enough
    dlon = 1800.0 / (111_320.0 * math.cos(math.radians(lat0)))
    a = adv.update(
        [
            _state(1, lat0, lon0, 23.5, 0.0, 1.0),
            _state(4, lat0 + dlat, lon0 + dlon, 0.0, -23.5, 1.0),
        ],
        1.0,
    )
    t1, t4 = sorted(a.tracks, key=lambda t: t.sysid)
    assert math.degrees(t1.course) == pytest.approx(0.0, abs=1e-3)
    # 1.8 km east of the origin local north is turned by Δlon·sin(lat) = 0.0115° (meridian
    # convergence): the plane's course of a due-west vehicle there is -89.9885°
    assert math.degrees(t4.course) == pytest.approx(-90.0 + 0.0115, abs=2e-4)
    assert t1.speed_mps == pytest.approx(23.5, rel=1e-6)
    assert t4.speed_mps == pytest.approx(23.5, rel=1e-6)
    assert a.range_m == pytest.approx(1800.0 * math.sqrt(2.0), rel=2e-3)
    n, e, _ = adv.plane.to_ned(math.radians(lat0), math.radians(lon0), 0.0)
    assert math.hypot(n, e) < ANCHOR_RANGE_M


def test_positions_before_the_first_fix_are_not_positions():
    """ArduPilot's dead-reckoned positions before its first GPS fix (EKF_STATUS_REPORT
    without EKF_POS_HORIZ_ABS) are dropped and counted; from the first absolute position (the
    flag, or a 3D fix in GPS_RAW_INT) every position is taken, even if the flag drops later
    (a dead-reckoned position is better than none in flight)."""
    from link.mavlink import mavlink
    from link.telemetry import LinkVehicle, decode, vehicle_state

    def gpi(t_ms, lat=-353632610, lon=1491652300):
        return mavlink.MAVLink_global_position_int_message(
            t_ms, lat, lon, 684000, 100000, 2350, 0, 0, 0
        )

    def ekf(flags):
        return mavlink.MAVLink_ekf_status_report_message(flags, 0, 0, 0, 0, 0)

    v = LinkVehicle(1)
    decode(v, ekf(mavlink.EKF_ATTITUDE | mavlink.EKF_POS_HORIZ_REL), 1.0)
    decode(v, gpi(1000, 2840, -635), 1.0)
    assert v.absolute is False and v.no_fix == 1 and vehicle_state(v) is None
    decode(v, ekf(mavlink.EKF_ATTITUDE | mavlink.EKF_POS_HORIZ_ABS), 1.1)
    decode(v, gpi(1100), 1.1)
    assert v.absolute is True and vehicle_state(v) is not None
    decode(v, ekf(mavlink.EKF_ATTITUDE), 1.2)  # flag lost in flight: positions still taken
    decode(v, gpi(1200), 1.2)
    assert v.no_fix == 1 and v.gpi[0] == 1.2
    w = LinkVehicle(2)  # no EKF report at all (the project's simulator): positions taken
    decode(w, gpi(1000), 1.0)
    assert w.absolute is None and w.gpi is not None
    g = LinkVehicle(3)
    decode(g, mavlink.MAVLink_gps_raw_int_message(0, 3, 0, 0, 0, 0, 0, 0, 0, 10), 1.0)
    assert g.absolute is True
