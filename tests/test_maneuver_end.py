"""Two defects found flying ArduPlane SITL (crossing_90), held here on the project's own
simulator and on hand-made states.

1. The maneuver ends at its first closest approach: from then on each holds its turn only
   while the turns held on stay the required miss apart, else both fly straight, until
   released (a released or uncommanded ArduPlane in GUIDED loiters; a turn held on blindly
   can come round).
2. The tangent plane follows the vehicles: ArduPilot reports positions near (0, 0) before its
   first GPS fix, and a plane anchored there put SITL's encounter 15 000 km from its origin
   (courses 20° off, speeds 13 % low).
"""

from __future__ import annotations

import math

import pytest

from advisor.physical.advisory import ANCHOR_RANGE_M, Advisor
from advisor.physical.advisory import AlertState as S
from advisor.physical.encounter import Track, VehicleState
from advisor.physical.release import circling_miss_m

import scene


@pytest.mark.parametrize("crossing_deg", [60.0, 90.0, 120.0])
def test_past_the_closest_approach_the_pair_never_closes_below_the_required_miss(crossing_deg):
    """Two trainers (65° bank, 16 m/s) crossing: after the engagement the commands are the
    strategy's turns until the range opens; from then on (one ``maneuver_complete`` event)
    each holds its turn only while the turns held on stay apart (``circling_miss_m``), else
    both fly straight (commands 0); the pair is released, and never comes within the
    required miss (the truth: sim.dynamics)."""
    cfg = scene.config()
    v1, v4 = scene.meeting(cfg, 1, 4, crossing_deg, 16.0, 16.0, t_meet=30.0, miss_m=2.0)
    run = scene.fly(cfg, v1, v4, 90.0)
    assert run.states[:2] == [S.TRAFFIC, S.RESOLUTION]
    assert S.CLEAR_OF_CONFLICT in run.states
    res = [a for a in run.advisories if a.state is S.RESOLUTION]
    done = [a for a in res if "closest approach passed" in a.reason]
    assert done and res[0] not in done
    for a in done:
        if "both fly straight" in a.reason:
            assert all(c.value == 0.0 for c in a.commands.values())
        else:
            assert circling_miss_m(*a.tracks) >= 50.0
    assert sum("maneuver_complete" in a.events for a in run.advisories) == 1
    assert run.min_separation_m >= 50.0


def test_circling_miss_of_a_turn_round_a_point_by_hand():
    """A vehicle circling clockwise from (0, 0) heading north at 10 m/s, 0.5 rad/s (radius
    20 m, centre (0, 20)) and a vehicle standing at (0, 60): closest 60 - 40 = 20 m (at the
    circle's far side, half a turn later); with the other at (0, 100): 60 m."""
    cfg = scene.config()
    af = cfg.airframe_of(3)
    a = Track(1, 0.0, 0.0, 0.0, 100.0, 0.0, 10.0, 0.0, 0.5, af)
    for east, want in ((60.0, 20.0), (100.0, 60.0)):
        b = Track(3, 0.0, 0.0, east, 100.0, 0.0, 0.0, 0.0, 0.0, af)
        # sampled every 0.05 s: the nearest sample is at most 0.0125 rad of turn from the
        # closest point, 20 m·(1 - cos 0.0125) ... ≈ 1.6e-3 m off at most (above, never below)
        got = circling_miss_m(a, b)
        assert want <= got <= want + 2e-3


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
    """ArduPilot's origin-less dead reckoning near (0, 0) before its first 3D GPS fix is
    dropped and counted; after a 3D fix (GPS_RAW_INT) every position is taken, near (0, 0)
    too (a boat at Null Island); a real position before the fix is taken (pre-flight at
    home: the EKF's origin came from elsewhere)."""
    from link.mavlink import mavlink
    from link.telemetry import LinkVehicle, decode, vehicle_state

    def gpi(t_ms, lat=-353632610, lon=1491652300):
        return mavlink.MAVLink_global_position_int_message(
            t_ms, lat, lon, 684000, 100000, 2350, 0, 0, 0
        )

    def gps(fix):
        return mavlink.MAVLink_gps_raw_int_message(0, fix, 0, 0, 0, 0, 0, 0, 0, 10)

    v = LinkVehicle(1)
    decode(v, gps(mavlink.GPS_FIX_TYPE_NO_FIX), 1.0)
    decode(v, gpi(1000, 2840, -635), 1.0)
    assert v.no_fix == 1 and vehicle_state(v) is None
    decode(v, gpi(1100), 1.1)  # a real position before the fix: taken
    assert vehicle_state(v) is not None and v.no_fix == 1
    # (near (0, 0) after the fix, on another vehicle: from Canberra that is a 15,000 km jump
    # in 0.1 s, which link.telemetry drops as impossible)
    u = LinkVehicle(3)
    decode(u, gps(mavlink.GPS_FIX_TYPE_3D_FIX), 1.2)
    decode(u, gpi(1200, 2840, -635), 1.2)
    assert u.no_fix == 0 and u.gpi[1] == pytest.approx(0.000284)
    w = LinkVehicle(2)  # never a GPS_RAW_INT (the project's simulator): the same rule
    decode(w, gpi(1000, 0, 0), 1.0)
    decode(w, gpi(1100, 50000, 50000), 1.1)
    assert w.no_fix == 2 and w.gpi is None
