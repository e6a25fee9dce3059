"""ArduPlane GUIDED without an attitude target, in the simulator: it loiters round the point
where it entered GUIDED (ArduPlane ``ModeGuided::_enter`` makes the current location the
guided waypoint) at WP_LOITER_RAD (``VehicleSpec.loiter_radius_m``, 60 m, positive clockwise
seen from above), and a forced roll lapses 3 s after the last SET_ATTITUDE_TARGET. Found on
ArduPlane SITL (4.7.0-dev): two planes left in GUIDED without targets loitered round nearby
entry points and collided; the simulator used to level the wings and fly straight.

Flown through the vehicle's own control and physics steps (10 ms, as the server steps)."""

from __future__ import annotations

import dataclasses
import itertools
import math

import pytest

from link.mavlink import mavlink
from sim.errors import VehicleSpecError
from sim.guided import loiter_bank
from sim.scenarios import get
from sim.vehicle_spec import G_MPS2, spec_from_table

GCS = mavlink.MAVLink(None, srcSystem=250, srcComponent=191)
DT = 0.01
PLANES = {"trainer": 0, "surveyor": 1}  # head_on: the trainer (45°, 90°/s), the surveyor (30°)


def _packed(msg):
    msg.pack(GCS)
    return msg


def _to_guided(v, now_s):
    cmd = mavlink.MAVLink_command_long_message(
        v.sysid, 1, mavlink.MAV_CMD_DO_SET_MODE, 0, 1, 15, 0, 0, 0, 0, 0
    )
    v.handle(_packed(cmd), now_s)
    assert v.in_guided


def _roll_target(v, roll, now_s):
    """SET_ATTITUDE_TARGET with the roll only (type mask 198, as the link sends it)."""
    q = [math.cos(roll / 2), math.sin(roll / 2), 0.0, 0.0]
    msg = mavlink.MAVLink_set_attitude_target_message(0, v.sysid, 1, 198, q, 0, 0, 0, 0)
    v.handle(_packed(msg), now_s)


def _fly(v, t0, t1):
    """Control and physics steps from ``t0`` to ``t1`` (s). Returns (time, north, east) seen."""
    out = []
    for k in range(round((t1 - t0) / DT)):
        t = t0 + k * DT
        v.control(t)
        v.model.step(DT)
        out.append((t + DT, v.model.north_m, v.model.east_m))
    return out


def _plane(name, radius_m=None):
    v = get("head_on").vehicles()[PLANES[name]]
    if radius_m is not None:
        v.model.spec = dataclasses.replace(v.model.spec, loiter_radius_m=radius_m)
    return v


def _circling(track, centre, seconds=10.0):
    """The distances from ``centre`` (m) over the last ``seconds`` of ``track`` and the
    bearing from it turned meanwhile (rad, positive clockwise seen from above)."""
    tail = track[-round(seconds / DT) :]
    dist = [math.hypot(n - centre[0], e - centre[1]) for _, n, e in tail]
    bearings = [math.atan2(e - centre[1], n - centre[0]) for _, n, e in tail]
    turned = sum(
        (b - a + math.pi) % (2 * math.pi) - math.pi for a, b in itertools.pairwise(bearings)
    )
    return dist, turned


@pytest.mark.parametrize("name", list(PLANES))
def test_guided_without_a_target_circles_the_entry_point_clockwise(name):
    v = _plane(name)
    entry = (v.model.north_m, v.model.east_m)
    _to_guided(v, 0.0)
    track = _fly(v, 0.0, 60.0)
    dist, turned = _circling(track, entry)
    assert max(abs(d - 60.0) for d in dist) < 3.0, (min(dist), max(dist))
    # clockwise: the bearing from the centre grows, at about V / 60 m (10 s at 18 m/s: 3 rad)
    assert turned == pytest.approx(10.0 * v.model.speed_mps / 60.0, rel=0.1)
    # within the bank limit throughout, and on the circle the bank of a 60 m turn
    lim = v.model.spec.max_bank_rad
    assert abs(v.model.control) <= lim + 1e-9
    assert v.model.control == pytest.approx(
        math.atan(v.model.speed_mps**2 / (G_MPS2 * 60.0)), abs=math.radians(2.0)
    )


@pytest.mark.parametrize("name", list(PLANES))
def test_a_negative_loiter_radius_circles_counter_clockwise(name):
    v = _plane(name, radius_m=-60.0)
    entry = (v.model.north_m, v.model.east_m)
    _to_guided(v, 0.0)
    dist, turned = _circling(_fly(v, 0.0, 60.0), entry)
    assert max(abs(d - 60.0) for d in dist) < 3.0, (min(dist), max(dist))
    assert turned == pytest.approx(-10.0 * v.model.speed_mps / 60.0, rel=0.1)
    assert v.model.control < 0.0  # banked left


def test_the_bank_never_exceeds_the_limit_on_the_way_onto_the_circle():
    v = _plane("surveyor")  # 30°: at 18 m/s its tightest turn is 57 m, just inside 60 m
    _to_guided(v, 0.0)
    lim = v.model.spec.max_bank_rad
    for t in range(6000):
        v.control(t * DT)
        assert abs(v.model.target) <= lim + 1e-12
        v.model.step(DT)


def test_a_target_is_flown_and_3_s_after_the_last_one_it_returns_to_the_loiter():
    v = _plane("trainer")
    entry = (v.model.north_m, v.model.east_m)
    _to_guided(v, 0.0)
    roll = math.radians(-20.0)  # left, against the clockwise loiter
    for k in range(20):  # targets at 4 Hz for 5 s
        _roll_target(v, roll, 0.25 * k)
        _fly(v, 0.25 * k, 0.25 * (k + 1))
        assert v.model.target == pytest.approx(roll)
    assert v.model.control == pytest.approx(roll)
    last = 0.25 * 19
    _fly(v, 5.0, last + 2.9)  # 2.9 s after the last target: still in force
    assert v.model.target == pytest.approx(roll)
    _fly(v, last + 2.9, last + 3.1)  # 3.1 s after it: lapsed, steering to the loiter
    away = math.hypot(v.model.north_m - entry[0], v.model.east_m - entry[1])
    assert away > 60.0  # it flew off the circle, left: the loiter now turns it right
    assert v.model.target == pytest.approx(loiter_bank(v.model, entry, 60.0), abs=0.05)
    dist, turned = _circling(_fly(v, last + 3.1, last + 63.1), entry)
    assert max(abs(d - 60.0) for d in dist) < 3.0, (min(dist), max(dist))
    assert turned > 0.0  # clockwise round the entry point, not round where the target lapsed


def test_a_repeated_guided_request_keeps_the_entry_point_and_the_target():
    """ArduPlane's ``set_mode`` to the mode flown returns before ``Mode::enter``: the guided
    waypoint and the forced roll stay. A real mode change drops the target."""
    v = _plane("trainer")
    entry = (v.model.north_m, v.model.east_m)
    _to_guided(v, 0.0)
    _roll_target(v, math.radians(10.0), 0.0)
    _fly(v, 0.0, 2.0)
    _to_guided(v, 2.0)  # again, 36 m further on
    _fly(v, 2.0, 2.5)
    assert v.model.target == pytest.approx(math.radians(10.0))
    dist, _ = _circling(_fly(v, 2.5, 62.5), entry)
    assert max(abs(d - 60.0) for d in dist) < 3.0
    v.handle(_packed(mavlink.MAVLink_set_mode_message(v.sysid, 1, 10)), 62.5)  # AUTO
    _to_guided(v, 63.0)  # entering anew: the loiter centre is here
    here = (v.model.north_m, v.model.east_m)
    dist, _ = _circling(_fly(v, 63.0, 123.0), here)
    assert max(abs(d - 60.0) for d in dist) < 3.0
    assert math.hypot(here[0] - entry[0], here[1] - entry[1]) > 10.0


def test_the_loiter_radius_is_read_from_the_simulators_table():
    base = {"kind": "fixed_wing", "max_bank_deg": 45.0, "roll_rate_dps": 90.0}
    assert spec_from_table("a", base).loiter_radius_m == 60.0
    assert spec_from_table("a", base | {"loiter_radius_m": -80}).loiter_radius_m == -80.0
    for bad in (0.0, 0.5, float("nan")):
        with pytest.raises(VehicleSpecError):
            spec_from_table("a", base | {"loiter_radius_m": bad})
