"""The simulated vehicle's MAVLink behaviour, message by message, without sockets (packed and
decoded through MAVLink(None), as pymavlink's own tests do)."""

from __future__ import annotations

import cmath
import math

import pytest

from link.mavlink import mavlink
from pairadvisor import runs
from sim.scenarios import get

GCS = mavlink.MAVLink(None, srcSystem=250, srcComponent=191)


def _decode(datagrams):
    p = mavlink.MAVLink(None)
    out = []
    for d in datagrams:
        out += p.parse_buffer(d) or []
    return out


def _packed(msg):
    msg.pack(GCS)
    return msg


@pytest.fixture
def plane():
    return get("head_on").vehicles()[0]  # a trainer, sysid 1, in AUTO


@pytest.fixture
def copter():
    return get("fixed_wing_quad").vehicles()[1]  # the quad, sysid 2


def test_heartbeat_says_ardupilot_plane_in_auto(plane):
    (hb,) = _decode([dict(plane.due(0.0))["HEARTBEAT"]])
    assert hb.type == mavlink.MAV_TYPE_FIXED_WING
    assert hb.autopilot == mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA and hb.custom_mode == 10
    assert hb.get_srcSystem() == 1 and hb.get_srcComponent() == 1


def test_modes_are_set_and_acknowledged(plane, copter):
    cmd = _packed(
        mavlink.MAVLink_command_long_message(
            1, 1, mavlink.MAV_CMD_DO_SET_MODE, 0, 1, 15, 0, 0, 0, 0, 0
        )
    )
    (ack,) = _decode(plane.handle(cmd, 0.0))
    assert ack.get_type() == "COMMAND_ACK" and ack.result == mavlink.MAV_RESULT_ACCEPTED
    assert ack.command == mavlink.MAV_CMD_DO_SET_MODE and plane.in_guided
    (ack,) = _decode(copter.handle(_packed(mavlink.MAVLink_set_mode_message(2, 1, 4)), 0.0))
    assert ack.command == mavlink.MAVLINK_MSG_ID_SET_MODE and copter.in_guided


def test_stream_intervals_and_requested_messages(plane):
    gpi = mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT
    plane.handle(
        _packed(
            mavlink.MAVLink_command_long_message(
                1, 1, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0, gpi, 40_000, 0, 0, 0, 0, 0
            )
        ),
        0.0,
    )
    sent = [name for t in [i * 0.01 for i in range(101)] for name, _ in plane.due(t)]
    assert 25 <= sent.count("GLOBAL_POSITION_INT") <= 26  # 25 Hz over one second
    for mid, kind in (
        (mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION, "AUTOPILOT_VERSION"),
        (mavlink.MAVLINK_MSG_ID_HOME_POSITION, "HOME_POSITION"),
    ):
        msgs = _decode(
            plane.handle(
                _packed(
                    mavlink.MAVLink_command_long_message(
                        1, 1, mavlink.MAV_CMD_REQUEST_MESSAGE, 0, mid, 0, 0, 0, 0, 0, 0
                    )
                ),
                0.0,
            )
        )
        assert [m.get_type() for m in msgs] == ["COMMAND_ACK", kind]
    (nack,) = _decode(
        plane.handle(
            _packed(
                mavlink.MAVLink_command_long_message(
                    1, 1, mavlink.MAV_CMD_NAV_LAND, 0, 0, 0, 0, 0, 0, 0, 0
                )
            ),
            0.0,
        )
    )
    assert nack.result == mavlink.MAV_RESULT_UNSUPPORTED


def _interval(vehicle, mid, us, param3=0):
    """The replies to SET_MESSAGE_INTERVAL (message ``mid``, ``us`` µs), decoded."""
    cmd = mavlink.MAVLink_command_long_message(
        vehicle.sysid, 1, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0, mid, us, param3, 0, 0, 0, 0
    )
    return _decode(vehicle.handle(_packed(cmd), 0.0))


def test_too_fast_stream_intervals_are_denied_as_arduplane_does(plane):
    """ArduPilot's GCS_MAVLINK::set_message_interval (master 2025-07-21), as read: the
    interval in whole ms is refused (MAV_RESULT_DENIED, and the STATUSTEXT) when ms * 800 <
    the loop period in µs (20 000 at SCHED_LOOP_RATE 50): 25 ms (40 Hz) is the fastest
    accepted, 24.999 ms truncates to 24 and is refused, 50 Hz is refused."""
    gpi = mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT
    denied, ok = mavlink.MAV_RESULT_DENIED, mavlink.MAV_RESULT_ACCEPTED
    assert plane.loop_rate_hz == 50
    for us, result in ((20_000, denied), (24_999, denied), (999, denied), (25_000, ok)):
        ack, *texts = _interval(plane, gpi, us)
        assert ack.get_type() == "COMMAND_ACK" and ack.command == 511, us
        assert (ack.result, ack.target_system, ack.target_component) == (result, 250, 191), us
        if result == denied:  # 68 characters: two chunks of one text, as ArduPilot splits it
            assert [(t.severity, t.chunk_seq) for t in texts] == [(6, 0), (6, 1)]
            assert texts[0].id == texts[1].id != 0
            assert "".join(t.text for t in texts) == (
                "Requested rate for message ID 33 too fast. Increase SCHED_LOOP_RATE"
            )
        else:
            assert texts == []
    assert plane.intervals["GLOBAL_POSITION_INT"] == pytest.approx(0.025)
    (ack,) = _interval(plane, gpi, 40_000, param3=1)  # a response target: denied
    assert ack.result == denied
    (ack,) = _interval(plane, 999_999, 40_000)  # no such message: denied, not unsupported
    assert ack.result == denied
    (ack,) = _interval(plane, gpi, -2)
    assert ack.result == denied
    (ack,) = _interval(plane, gpi, -1)  # stop
    assert ack.result == ok and plane.intervals["GLOBAL_POSITION_INT"] == math.inf
    plane.loop_rate_hz = 400  # ArduCopter's loop: 50 Hz (20 ms * 800 >= 2500) is accepted
    (ack,) = _interval(plane, gpi, 20_000)
    assert ack.result == ok and plane.intervals["GLOBAL_POSITION_INT"] == pytest.approx(0.02)


def test_sequence_numbers_advance_per_vehicle(plane, copter):
    """Each vehicle numbers its own packets 0, 1, 2, … whatever the other sends."""
    seqs = {1: [], 2: []}
    for t in [i * 0.1 for i in range(40)]:
        for v in (plane, copter):
            for m in _decode(data for _, data in v.due(t)):
                seqs[m.get_srcSystem()].append(m.get_seq())
    for s in seqs.values():
        assert len(s) > 20 and s == list(range(len(s)))


def test_messages_for_another_system_are_ignored(plane):
    before = plane.mode
    out = plane.handle(_packed(mavlink.MAVLink_set_mode_message(2, 1, 15)), 0.0)
    assert out == [] and plane.mode == before and plane.counts["foreign"] == 1


def _roll_target(roll):
    q = [math.cos(roll / 2), math.sin(roll / 2), 0.0, 0.0]
    return _packed(mavlink.MAVLink_set_attitude_target_message(0, 1, 1, 0b0100_0111, q, 0, 0, 0, 0))


def test_attitude_targets_only_in_guided_and_they_lapse_after_3_s(plane):
    plane.handle(_roll_target(math.radians(30)), 0.0)  # in AUTO: ignored
    plane.mode = 15
    plane.control(0.0)
    assert plane.model.target != pytest.approx(math.radians(30))
    plane.handle(_roll_target(math.radians(60)), 1.0)  # beyond the 45° limit: clamped
    plane.control(1.5)
    assert plane.model.target == pytest.approx(math.radians(45))
    plane.control(3.9)
    assert plane.model.target == pytest.approx(math.radians(45))
    # 3.1 s after the last target: lapsed, it loiters round where it entered GUIDED (60 m,
    # clockwise): put on that circle, flying along it, it banks for a 60 m right turn
    m = plane.model
    m.north_m, m.course = m.north_m + 60.0, 0.5 * math.pi
    plane.control(4.1)
    assert m.target == pytest.approx(math.atan(m.speed_mps**2 / (9.80665 * 60.0)), abs=1e-9)


def test_copter_follows_velocity_and_yaw_rate(copter):
    copter.mode = 4
    rate = math.radians(30)
    m = copter.model
    vn, ve = m.speed_mps * math.cos(m.course), m.speed_mps * math.sin(m.course)
    copter.handle(
        _packed(
            mavlink.MAVLink_set_position_target_local_ned_message(
                0, 2, 1, 1, 0b0000_0101_1100_0111, 0, 0, 0, vn, ve, 0, 0, 0, 0, 0, rate
            )
        ),
        0.0,
    )
    copter.control(0.0)
    assert m.target == pytest.approx(rate, abs=1e-6)


def test_timesync_is_answered(plane):
    (r,) = _decode(plane.handle(_packed(mavlink.MAVLink_timesync_message(0, 123)), 2.0))
    assert r.ts1 == 123 and r.tc1 > 0


def test_every_listed_scenario_builds_and_no_other():
    """``sim.options.NAMES`` (what ``--list`` prints without building anything) is exactly the
    set of scenarios that build, each a converging pair on a real collision course."""
    from sim.options import NAMES
    from sim.scenarios import scenarios

    built = scenarios()
    assert tuple(built) == NAMES
    for sc in built.values():
        a, b = sc.starts
        pa, pb = complex(a.north_m, a.east_m), complex(b.north_m, b.east_m)
        va = a.speed_mps * cmath.exp(1j * math.radians(a.course_deg))
        vb = b.speed_mps * cmath.exp(1j * math.radians(b.course_deg))
        d, v = pb - pa, vb - va
        t = -(d * v.conjugate()).real / abs(v) ** 2  # straight-line closest approach
        assert t > 0, sc.name
        assert abs(d + v * t) < sc.config().alerting.required_miss_m, sc.name


def test_extended_sys_state_says_in_air_and_the_link_reads_it(plane, copter):
    """ArduPilot sends EXTENDED_SYS_STATE in its EXTENDED_STATUS stream; flying, the landed
    state is MAV_LANDED_STATE_IN_AIR (2), which ``link.telemetry`` reads as not landed."""
    from link.telemetry import LinkVehicle, decode

    for v in (plane, copter):
        (msg,) = _decode([dict(v.due(0.0))["EXTENDED_SYS_STATE"]])
        assert msg.landed_state == 2 == mavlink.MAV_LANDED_STATE_IN_AIR
        lv = LinkVehicle(v.sysid)
        decode(lv, msg, 0.0)
        assert lv.landed is False


@pytest.mark.parametrize(("faults", "settled_hz"), [(None, 25), ("loop_rate=100", 50)])
def test_50_hz_telemetry_needs_a_faster_loop(faults, settled_hz):
    """The advisor asks 50 Hz: ArduPlane's SCHED_LOOP_RATE 50 denies it and the link steps
    down to 25 Hz; the fault ``loop_rate=100`` (the parameter set to 100) accepts it, and the
    positions arrive at 50 Hz (the rate issue 14's cycle benchmark names)."""
    r = runs.simulate(
        "head_on", fast=True, record=False, stream_hz=50.0, faults=faults, duration=10.0
    )
    for streams in r.link["streams"].values():
        gpi = streams["GLOBAL_POSITION_INT"]
        assert gpi["result"] == "accepted" and gpi["hz"] == settled_hz, gpi
        assert gpi["refused"] == ([] if faults else ["50 Hz: denied"]), gpi
    for v in r.link["vehicles"].values():
        # position and attitude at the settled rate for 10 s, and the rest (HEARTBEAT,
        # VFR_HUD, SYS_STATUS, SYSTEM_TIME, acknowledgements: 8-18 a second)
        assert 20 * settled_hz * 0.95 < v["messages"] < 20 * settled_hz + 400, v
