"""A partner that does not comply (issue 11), simulator side: the faults ``refuse_guided``,
``no_turn`` and ``wrong_way`` on real SimVehicles, driven by packed and decoded MAVLink
(COMMAND_LONG DO_SET_MODE, SET_ATTITUDE_TARGET, SET_POSITION_TARGET_LOCAL_NED) and flown by
the simulator's dynamics; the faults reach the vehicles through ``SimServer``'s --faults."""

from __future__ import annotations

import math
import socket

import pytest

from link.mavlink import mavlink
from link.modes import auto_mode, guided_mode
from sim.errors import FaultSpecError
from sim.faults import FaultSpec, parse_faults
from sim.scenarios import get
from sim.server import PHYSICS_DT, SimServer

GCS = mavlink.MAVLink(None, srcSystem=250, srcComponent=191)
# roll only (ArduPlane's reading): attitude, pitch rate, yaw rate and throttle ignored
ROLL_ONLY = 198
# velocity, acceleration and yaw rate used; position and yaw ignored
VEL_ACCEL_RATE = 1031


def _decode(datagrams):
    p = mavlink.MAVLink(None)
    out = []
    for d in datagrams:
        out += p.parse_buffer(d) or []
    return out


def _packed(msg):
    msg.pack(GCS)
    return msg


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _vehicles(scenario: str, faults: str | None):
    """The scenario's vehicles as the simulator process makes them, with ``faults``."""
    server = SimServer(get(scenario), [f"udpout:127.0.0.1:{_free_udp_port()}"], faults=faults)
    try:
        return {v.sysid: v for v in server.vehicles}
    finally:
        for c in server.conns:
            c.close()


def _set_mode(v, mode: int, now_s: float = 0.0):
    """COMMAND_LONG MAV_CMD_DO_SET_MODE (custom mode ``mode``) to ``v``: its decoded reply."""
    cmd = mavlink.MAVLink_command_long_message(
        v.sysid, 1, mavlink.MAV_CMD_DO_SET_MODE, 0, 1, mode, 0, 0, 0, 0, 0
    )
    (ack,) = _decode(v.handle(_packed(cmd), now_s))
    assert ack.get_type() == "COMMAND_ACK" and ack.command == mavlink.MAV_CMD_DO_SET_MODE
    assert (ack.target_system, ack.target_component) == (250, 191)
    return ack


def _heartbeat_mode(v, now_s: float) -> int:
    (hb,) = _decode([v._message("HEARTBEAT", now_s)])
    return hb.custom_mode


def _bank(v, roll_rad: float, now_s: float) -> None:
    q = [math.cos(0.5 * roll_rad), math.sin(0.5 * roll_rad), 0.0, 0.0]
    msg = mavlink.MAVLink_set_attitude_target_message(0, v.sysid, 1, ROLL_ONLY, q, 0, 0, 0, 0)
    assert v.handle(_packed(msg), now_s) == []


def _turn(v, rate_rps: float, now_s: float, course: float, speed: float) -> None:
    """A multirotor target as the advisor sends it: velocity along ``course`` (rad), the
    centripetal acceleration of a ``rate_rps`` turn, the yaw rate."""
    msg = mavlink.MAVLink_set_position_target_local_ned_message(
        0,
        v.sysid,
        1,
        mavlink.MAV_FRAME_LOCAL_NED,
        VEL_ACCEL_RATE,
        0,
        0,
        0,
        speed * math.cos(course),
        speed * math.sin(course),
        0,
        -speed * rate_rps * math.sin(course),
        speed * rate_rps * math.cos(course),
        0,
        0,
        rate_rps,
    )
    assert v.handle(_packed(msg), now_s) == []


def _fly(v, t0: float, seconds: float, every_s: float, send) -> float:
    """Fly ``v`` from ``t0`` for ``seconds``, calling ``send(t)`` every ``every_s`` (the
    advisor's cycle); returns the simulator time at the end."""
    t, next_send = t0, t0
    for _ in range(round(seconds / PHYSICS_DT)):
        if t + 1e-9 >= next_send:
            send(t)
            next_send += every_s
        v.control(t)
        v.model.step(PHYSICS_DT)
        t = round(t + PHYSICS_DT, 9)
    return t


def _course_change(v, fly) -> float:
    """The path's change of course (rad, + right) over ``fly()``."""
    c0 = v.model.course
    fly()
    return (v.model.course - c0 + math.pi) % (2 * math.pi) - math.pi


# --- parsing -------------------------------------------------------------------------------


def test_the_compliance_keys_parse_per_vehicle_and_bare():
    specs = parse_faults("2.no_turn,1.wrong_way=1,3.refuse_guided=1", [1, 2, 3])
    assert specs[2] == FaultSpec(no_turn=True)
    assert specs[1] == FaultSpec(wrong_way=True)
    assert specs[3] == FaultSpec(refuse_guided=True)
    every = parse_faults("refuse_guided", [1, 2])
    assert every[1].refuse_guided and every[2].refuse_guided
    off = parse_faults("no_turn=1,2.no_turn=0", [1, 2])
    assert off[1].no_turn and not off[2].no_turn
    assert parse_faults("2.disarmed", [1, 2])[2].disarmed  # the older flag reads bare too


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("no_turn=2", "bad value '2'"),
        ("2.wrong_way=yes", "bad value 'yes'"),
        ("refuse_guided=", "bad value ''"),
        ("3.no_turn", "no vehicle with system id 3"),
        ("x.no_turn", "'x' is not a system id"),
        ("no_turns", "expected KEY=VALUE"),
        ("wrong_ways=1", "unknown key"),
        ("1.no_turn,1.wrong_way", "no_turn and wrong_way on vehicle 1"),
        ("no_turn,2.wrong_way=1", "no_turn and wrong_way on vehicle 2"),
    ],
)
def test_bad_compliance_faults_are_named(text, fragment):
    with pytest.raises(FaultSpecError) as e:
        parse_faults(text, [1, 2])
    assert fragment in str(e.value), str(e.value)


def test_a_bad_compliance_fault_stops_the_simulator_server():
    with pytest.raises(FaultSpecError, match="bad value"):
        SimServer(get("head_on"), [f"udpout:127.0.0.1:{_free_udp_port()}"], faults="no_turn=2")


# --- refuse_guided -------------------------------------------------------------------------


@pytest.mark.parametrize(("scenario", "sysid"), [("head_on", 1), ("fixed_wing_quad", 2)])
def test_refuse_guided_denies_and_flies_its_mission(scenario, sysid):
    v = _vehicles(scenario, f"{sysid}.refuse_guided")[sysid]
    kind = v.model.spec.kind
    assert v.compliance.refuse_guided and v.mode == auto_mode(kind)
    ack = _set_mode(v, guided_mode(kind))
    assert ack.result == mavlink.MAV_RESULT_DENIED
    assert v.mode == auto_mode(kind) and _heartbeat_mode(v, 0.0) == auto_mode(kind)
    # SET_MODE is refused the same way (acknowledged as "command" 11)
    set_mode = mavlink.MAVLink_set_mode_message(sysid, 1, guided_mode(kind))
    (ack,) = _decode(v.handle(_packed(set_mode), 0.0))
    assert ack.command == mavlink.MAVLINK_MSG_ID_SET_MODE
    assert ack.result == mavlink.MAV_RESULT_DENIED
    assert v.compliance.counts["refused_guided"] == 2 and v.in_auto
    # a target sent anyway is not flown: in AUTO it keeps along its mission leg, straight
    c0 = v.model.course
    if v.fixed_wing:
        _fly(v, 0.0, 5.0, 0.1, lambda t: _bank(v, 0.5, t))
    else:
        _fly(v, 0.0, 5.0, 0.1, lambda t: _turn(v, 0.3, t, c0, v.model.speed_mps))
    assert abs(v.model.course - c0) < 1e-6 and v.in_auto
    assert _heartbeat_mode(v, 5.0) == auto_mode(kind)


def test_refuse_guided_still_takes_other_modes_and_the_other_vehicle_complies():
    vs = _vehicles("head_on", "2.refuse_guided=1")
    assert _set_mode(vs[1], 15).result == mavlink.MAV_RESULT_ACCEPTED and vs[1].in_guided
    assert _set_mode(vs[2], 12).result == mavlink.MAV_RESULT_ACCEPTED  # LOITER: taken
    assert vs[2].mode == 12 and _heartbeat_mode(vs[2], 0.0) == 12


# --- no_turn and wrong_way: the turn flown ---------------------------------------------------


def _plane_turn(faults: str | None, roll_rad: float = 0.5) -> float:
    """The trainer's (sysid 1) course change (rad) over 4 s of a bank of ``roll_rad`` sent at
    10 Hz in GUIDED, with ``faults``; the ACK and HEARTBEAT checked to say GUIDED."""
    v = _vehicles("head_on", faults)[1]
    assert _set_mode(v, 15).result == mavlink.MAV_RESULT_ACCEPTED
    assert _heartbeat_mode(v, 0.0) == 15 and v.in_guided
    return _course_change(v, lambda: _fly(v, 0.0, 4.0, 0.1, lambda t: _bank(v, roll_rad, t)))


def test_a_fixed_wing_that_complies_turns_the_commanded_way():
    right, left = _plane_turn(None, 0.5), _plane_turn(None, -0.5)
    # a coordinated turn at 0.5 rad of bank: g tan(0.5)/18 = 0.30 rad/s, less the roll-in
    assert 0.9 < right < 1.25 and left == pytest.approx(-right, abs=1e-9)


def test_no_turn_flies_wings_level_whatever_it_is_told():
    assert abs(_plane_turn("1.no_turn")) < 1e-9
    v = _vehicles("head_on", "1.no_turn")[1]
    _set_mode(v, 15)
    _fly(v, 0.0, 8.0, 0.1, lambda t: _bank(v, 0.5, t) if t < 3 else None)  # and after they stop
    assert abs(v.model.control) < 1e-12 and v.compliance.counts["ignored_targets"] == 30
    assert _heartbeat_mode(v, 8.0) == 15  # still says GUIDED


def test_wrong_way_flies_the_mirror_of_its_bank():
    right = _plane_turn(None, 0.5)
    assert _plane_turn("wrong_way", 0.5) == pytest.approx(-right, abs=1e-9)
    assert _plane_turn("1.wrong_way", -0.5) == pytest.approx(right, abs=1e-9)
    assert _plane_turn("2.wrong_way", 0.5) == pytest.approx(right, abs=1e-12)  # not this one


def _copter_turn(faults: str | None, rate: float, seconds: float = 4.0):
    """The quad's (fixed_wing_quad, sysid 2) course change (rad) over ``seconds`` of turn
    commands at ``rate`` (rad/s) sent at 10 Hz in GUIDED as the advisor sends them (the
    commanded course advancing by the rate from the measured one), and its last yaw rate."""
    v = _vehicles("fixed_wing_quad", faults)[2]
    assert _set_mode(v, 4).result == mavlink.MAV_RESULT_ACCEPTED
    assert _heartbeat_mode(v, 0.0) == 4 and v.in_guided
    c0, speed = v.model.course, v.model.speed_mps

    def send(t):
        _turn(v, rate, t, c0 + rate * t, speed)

    change = _course_change(v, lambda: _fly(v, 0.0, seconds, 0.1, send))
    return change, v.model.control, v


def test_a_multirotor_that_complies_turns_the_commanded_way():
    change, yaw_rate, _ = _copter_turn(None, 0.15)
    assert change == pytest.approx(0.15 * 4.0, rel=0.1) and yaw_rate == pytest.approx(0.15)
    left, yaw_rate, _ = _copter_turn(None, -0.15)
    assert left == pytest.approx(-change, abs=1e-9) and yaw_rate == pytest.approx(-0.15)


def test_a_multirotor_with_no_turn_holds_its_course_and_speed():
    change, yaw_rate, v = _copter_turn("2.no_turn", 0.15)
    assert abs(change) < 1e-9 and yaw_rate == 0.0
    assert v.model.speed_mps == pytest.approx(15.5, abs=1e-9)
    assert v.compliance.counts["ignored_targets"] == 40


def test_a_multirotor_with_wrong_way_turns_the_mirrored_way_at_the_commanded_rate():
    right, _, _ = _copter_turn(None, 0.15)
    mirrored, yaw_rate, v = _copter_turn("2.wrong_way", 0.15)
    assert mirrored == pytest.approx(-right, abs=1e-6) and yaw_rate == pytest.approx(-0.15)
    assert v.compliance.counts["mirrored_targets"] == 40
    # a longer turn too: the mirror's axis is the course the sequence started on, held
    right, _, _ = _copter_turn(None, 0.15, seconds=10.0)
    mirrored, _, _ = _copter_turn("wrong_way", 0.15, seconds=10.0)
    assert right > 1.3 and mirrored == pytest.approx(-right, abs=1e-6)


def test_wrong_way_mirrors_a_new_sequence_about_the_course_it_then_has():
    """After a gap longer than MIRROR_GAP_S the next command starts a sequence whose axis is
    the course flown then: a straight-ahead target (no rate) is flown straight ahead."""
    from sim.compliance import MIRROR_GAP_S

    v = _vehicles("fixed_wing_quad", "2.wrong_way")[2]
    _set_mode(v, 4)
    c0, speed = v.model.course, v.model.speed_mps
    t = _fly(v, 0.0, 3.0, 0.1, lambda t: _turn(v, 0.15, t, c0 + 0.15 * t, speed))
    t = _fly(v, t, MIRROR_GAP_S + 0.5, 10.0, lambda t: None)  # nothing sent
    c1 = v.model.course
    _fly(v, t, 3.0, 0.1, lambda t: _turn(v, 0.0, t, c1, speed))  # straight on from here
    assert abs((v.model.course - c1 + math.pi) % (2 * math.pi) - math.pi) < 0.01
