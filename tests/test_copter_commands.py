"""Commands as ArduPilot takes them, and the simulator reading them the same way.

Found on ArduCopter SITL (master 2025-07-21): a velocity target that does not turn leaves the
copter's path straight while its nose yaws (GUIDED's velocity ignores the yaw), so the link
turns the velocity target itself, with its centripetal acceleration; found on ArduPlane: type
mask 71 makes it take the quaternion's pitch and yaw too. The golden numbers here come from
ArduPilot's handlers (read in its source) and from hand arithmetic, not from the code tested.
"""

from __future__ import annotations

import math
import socket

import pytest

from advisor.physical.advisory import Command
from advisor.physical.encounter import VehicleState
from link.commands import ATT_TYPE_MASK, SEQUENCE_GAP_S, VEL_TYPE_MASK, CourseKeeper
from link.mavlink import mavlink
from link.pair import PairLink
from sim.scenarios import get
from sim.targets import plane_attitude_axes

GCS = mavlink.MAVLink(None, srcSystem=250, srcComponent=191)
DT = 0.01  # s, the simulator's physics step
COPTER_GUIDED = 4


def _packed(msg):
    msg.pack(GCS)
    return msg


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _state(vn: float, ve: float, t: float = 0.0) -> VehicleState:
    return VehicleState(2, t, -0.6, 2.6, 600.0, vn, ve, 0.0, None, None, 0.0)


# --- ArduPlane's reading of SET_ATTITUDE_TARGET --------------------------------------------


def _arduplane_axes(type_mask: int) -> tuple[bool, bool, bool]:
    """ArduPlane's handle_set_attitude_target, transcribed line by line (GCS_MAVLink_Plane.cpp):
    the mask inverted, attitude_mask = mask & 0b10000111, then its three tests."""
    inverted = type_mask ^ 0xFF
    attitude_mask = inverted & 0b10000111
    roll = bool(attitude_mask & 0b10000001) or attitude_mask == 0b10000000
    pitch = bool(attitude_mask & 0b10000010) or attitude_mask == 0b10000000
    yaw = bool(attitude_mask & 0b10000100) or attitude_mask == 0b10000000
    return roll, pitch, yaw


def test_the_old_mask_71_takes_pitch_and_yaw_and_198_the_roll_only():
    assert _arduplane_axes(71) == (True, True, True)  # SITL: pitch held at 0, rudder zeroed
    assert _arduplane_axes(198) == (True, False, False)
    assert ATT_TYPE_MASK == 198
    for mask in range(256):  # the simulator reads every mask as ArduPlane does
        assert plane_attitude_axes(mask) == _arduplane_axes(mask), mask


def _roll_target(roll: float, mask: int):
    q = [math.cos(roll / 2), math.sin(roll / 2), 0.0, 0.0]
    return _packed(mavlink.MAVLink_set_attitude_target_message(0, 1, 1, mask, q, 0, 0, 0, 0))


def test_the_simulated_plane_takes_the_roll_and_notes_a_mask_taking_pitch_and_yaw():
    plane = get("head_on").vehicles()[0]
    plane.mode = 15
    plane.handle(_roll_target(math.radians(20), 198), 0.0)
    plane.control(0.1)
    assert plane.model.target == pytest.approx(math.radians(20))
    assert plane.counts["attitude_pitch_yaw"] == 0
    plane.handle(_roll_target(math.radians(-10), 71), 0.2)
    plane.control(0.3)
    assert plane.model.target == pytest.approx(math.radians(-10))  # roll taken as well...
    assert plane.counts["attitude_pitch_yaw"] == 1  # ...with the pitch and yaw ArduPlane holds
    plane.handle(_roll_target(math.radians(30), 0b1100_0111), 0.4)  # all ignored: nothing
    plane.control(0.5)
    assert plane.model.target == pytest.approx(math.radians(-10))


# --- the multirotor's velocity command -----------------------------------------------------


def test_the_velocity_command_fields_by_hand():
    """Speed 10 m/s north-east (course 45°), 0.2 rad/s right: the first command of a sequence
    is along the measured course; 0.5 s later the course is 45° + 0.1 rad. By hand: velocity
    10 (cos c, sin c), acceleration 10 · 0.2 (-sin c, cos c) = 2 m/s², yaw rate 0.2."""
    keeper = CourseKeeper()
    s = 10.0 / math.sqrt(2.0)
    first = keeper.velocity_target(Command(2, "yaw_rate", 0.2), _state(s, s), 100.0)
    later = keeper.velocity_target(Command(2, "yaw_rate", 0.2), _state(s, s), 100.5)
    assert VEL_TYPE_MASK == 1 | 2 | 4 | 1024  # position and yaw ignored; vel, accel, rate used
    for msg, c in ((first, math.pi / 4), (later, math.pi / 4 + 0.1)):
        assert msg.type_mask == 1031 and msg.coordinate_frame == mavlink.MAV_FRAME_LOCAL_NED
        assert (msg.vx, msg.vy, msg.vz) == pytest.approx((10 * math.cos(c), 10 * math.sin(c), 0))
        assert (msg.afx, msg.afy, msg.afz) == pytest.approx(
            (-2 * math.sin(c), 2 * math.cos(c), 0), abs=1e-6
        )
        assert msg.yaw_rate == pytest.approx(0.2) and msg.target_system == 2
    # nothing for longer than the gap: a new sequence from the measured course (north now)
    again = keeper.velocity_target(Command(2, "yaw_rate", -0.2), _state(7.0, 0.0), 102.0)
    assert SEQUENCE_GAP_S == 1.0  # 1.5 s without a command: a new sequence
    assert (again.vx, again.vy, again.afx, again.afy) == pytest.approx((7.0, 0.0, 0.0, -1.4))


def _old_send_command(rate: float, state: VehicleState, now: float):
    """The link's multirotor command before this fix (link/pair.py at 4d8fff8): the measured
    velocity turned by the rate over the state's age, the yaw rate, accelerations ignored."""
    speed = math.hypot(state.vn_mps, state.ve_mps)
    course = math.atan2(state.ve_mps, state.vn_mps) + rate * max(0.0, now - state.time_s)
    mask = 0b0000_0111 | 0b0001_1100_0000 | 0b0100_0000_0000
    return mavlink.MAVLink_set_position_target_local_ned_message(
        0, 2, 1, 1, mask, 0, 0, 0, speed * math.cos(course), speed * math.sin(course), 0,
        0, 0, 0, 0, rate,
    )  # fmt: skip


def test_the_old_command_yaws_the_nose_but_never_turns_the_path():
    """The SITL finding reproduced: commanded at 45°/s for 3 s with fresh states (the age the
    lockstep loop and the SITL link see, a few ms at most), the nose yaws by 45·3 less the
    0.5 s ramp at 90°/s² (123.75°) while the ground course moves by less than 3°."""
    copter = get("fixed_wing_quad").vehicles()[1]
    copter.mode = COPTER_GUIDED
    m = copter.model
    c0, y0, rate = m.course, m.yaw, math.radians(45.0)
    for k in range(300):
        t = k * DT
        if k % 10 == 0:
            copter.handle(_packed(_old_send_command(rate, m.state(t), t)), t)
        copter.control(t)
        m.step(DT)
    assert abs(math.degrees(_wrap(m.yaw - y0)) - 123.75) < 0.5
    assert abs(math.degrees(_wrap(m.course - c0))) < 3.0


def _udp() -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    s.settimeout(2.0)
    return s


def test_over_a_real_link_the_copters_path_turns_at_the_commanded_rate():
    """PairLink on UDP against the simulated quad (telemetry at 10 Hz, a command per 0.1 s
    tick, lockstep by hand). The quad at 15.5 m/s is commanded at its path limit 2.5/15.5 =
    0.1613 rad/s for 4 s. From 1 s on its ground course (the simulator's truth) turns at the
    commanded rate within 1 %: the velocity is on a target that turns at that rate, off it
    only by the projection between commands, V (ω 0.1 s)²/2 ≈ 2 mm/s."""
    copter = get("fixed_wing_quad").vehicles()[1]
    copter.intervals = {"HEARTBEAT": 1.0, "GLOBAL_POSITION_INT": 0.1, "ATTITUDE": 0.1}
    copter.mode = COPTER_GUIDED
    m, rate = copter.model, 2.5 / 15.5
    vehicle, clock = _udp(), [0.0]
    link = PairLink(["udpin:127.0.0.1:0"], [2], clock=lambda: clock[0])
    port = int(link.listening()[0].rsplit(":", 1)[1])
    parser = mavlink.MAVLink(None)
    courses, speeds = {}, []
    try:
        for tick in range(41):
            t = clock[0] = round(tick * 0.1, 9)
            for _, packet in copter.due(t):
                vehicle.sendto(packet, ("127.0.0.1", port))
            while (st := link.state(2)) is None or st.time_s < t - 1e-6:
                link.poll(0.5)
            link.send_command(Command(2, "yaw_rate", rate), st, t)
            kinds = []  # the stream requests are answered too; the command comes last
            while "SET_POSITION_TARGET_LOCAL_NED" not in kinds:
                for msg in parser.parse_buffer(vehicle.recvfrom(4096)[0]) or []:
                    kinds.append(msg.get_type())
                    for reply in copter.handle(msg, t):
                        vehicle.sendto(reply, ("127.0.0.1", port))
            courses[tick] = m.course
            speeds.append(m.speed_mps)
            for k in range(10):
                copter.control(t + k * DT)
                m.step(DT)
    finally:
        link.close()
        vehicle.close()
    turned = _wrap(courses[40] - courses[10]) / 3.0
    assert turned == pytest.approx(rate, rel=0.01)
    assert max(speeds) - min(speeds) < 0.05  # the speed held for the sequence
    assert m.control == pytest.approx(rate)  # and the nose yaws at it
