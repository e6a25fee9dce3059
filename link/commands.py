"""The advisor's commands as the autopilots take them: translation, never strategy.

Fixed wing (ArduPlane GUIDED): SET_ATTITUDE_TARGET with the roll in the quaternion. ArduPlane
(``GCS_MAVLINK_Plane::handle_set_attitude_target``) inverts the type mask and reads
``attitude_mask = (mask ^ 0xFF) & 0b10000111``: roll if bit 0 or 7 of it, pitch if bit 1 or
7, yaw if bit 2 or 7, all three if only bit 7 (the attitude) is set. "Attitude used, rates
ignored" (71) therefore takes the quaternion's pitch (0: SITL climbed 2.8 m holding it) and
yaw (0: the rudder zeroed) too. The roll alone: ATTITUDE_IGNORE, PITCH_RATE_IGNORE,
YAW_RATE_IGNORE and THROTTLE_IGNORE set, the roll rate *not* ignored (``ATT_TYPE_MASK`` =
198; ArduPlane reads no rate from the message).

Multirotor (ArduCopter GUIDED, ``set_velaccel``): SET_POSITION_TARGET_LOCAL_NED with velocity,
acceleration feed-forward and yaw rate. ArduCopter's velocity does not follow its yaw, so the
path turns only if the velocity target turns: ``CourseKeeper`` keeps per vehicle a commanded
course. A command *sequence* starts when the vehicle had no multirotor command for
``SEQUENCE_GAP_S``: its course and speed are then the measured ground course and speed (the
speed is held for the sequence); each later command advances the course by the commanded
rate times the time since the previous one. The target is velocity V (cos c, sin c) and the
centripetal acceleration V ω (-sin c, cos c), which ArduCopter also uses to project its target
between commands; the yaw rate is ω (the nose turns with the path, the path does not depend on
it). If commands stop, ArduCopter's GUID_TIMEOUT (3 s) sets the velocity target to zero.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from advisor.physical.advisory import Command
from advisor.physical.encounter import VehicleState

from .mavlink import mavlink

#: SET_ATTITUDE_TARGET for the roll only (ArduPlane's reading: module docstring): 198.
ATT_TYPE_MASK = (
    mavlink.ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE
    | mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE
    | mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE
    | mavlink.ATTITUDE_TARGET_TYPEMASK_THROTTLE_IGNORE
)  # BODY_ROLL_RATE_IGNORE clear on purpose: it is what makes ArduPlane take the roll alone
#: SET_POSITION_TARGET_LOCAL_NED: position and yaw ignored; velocity, acceleration (not
#: FORCE_SET, which ArduCopter rejects with an acceleration) and yaw rate used: 1031.
VEL_TYPE_MASK = (
    mavlink.POSITION_TARGET_TYPEMASK_X_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_Y_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_Z_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_YAW_IGNORE
)
#: Without a multirotor command for this long, the next one starts a new sequence, s.
SEQUENCE_GAP_S = 1.0


def attitude_target(cmd: Command):
    """SET_ATTITUDE_TARGET for a bank command: the roll in the quaternion, ``ATT_TYPE_MASK``.

    :param cmd: the command (``value``: bank, rad, + right).
    :returns: the pymavlink message.
    """
    r = cmd.value
    q = [math.cos(0.5 * r), math.sin(0.5 * r), 0.0, 0.0]
    return mavlink.MAVLink_set_attitude_target_message(
        0, cmd.sysid, 1, ATT_TYPE_MASK, q, 0.0, 0.0, 0.0, 0.0
    )


@dataclass
class _Sequence:
    course: float  # rad, clockwise from north
    speed: float  # m/s
    sent_at: float  # the advisor's clock, s


class CourseKeeper:
    """Each multirotor's commanded course over a sequence of commands (module docstring)."""

    def __init__(self) -> None:
        self.sequences: dict[int, _Sequence] = {}

    def course(self, cmd: Command, state: VehicleState, now: float) -> tuple[float, float]:
        """The commanded course (rad) and speed (m/s) of this command, the sequence advanced.

        :param cmd: the command (``value``: turn rate, rad/s, + right).
        :param state: the vehicle's latest state (its ground velocity starts a sequence).
        :param now: the advisor's clock, s.
        """
        seq = self.sequences.get(cmd.sysid)
        if seq is None or not 0.0 <= now - seq.sent_at <= SEQUENCE_GAP_S:
            course = math.atan2(state.ve_mps, state.vn_mps)
            seq = _Sequence(course, math.hypot(state.vn_mps, state.ve_mps), now)
            self.sequences[cmd.sysid] = seq
        else:
            seq.course += cmd.value * (now - seq.sent_at)
            seq.sent_at = now
        return seq.course, seq.speed

    def velocity_target(self, cmd: Command, state: VehicleState, now: float):
        """SET_POSITION_TARGET_LOCAL_NED for a turn-rate command (``VEL_TYPE_MASK``).

        :param cmd: the command (``value``: turn rate, rad/s, + right).
        :param state: the vehicle's latest state.
        :param now: the advisor's clock, s.
        :returns: the pymavlink message: velocity V (cos c, sin c), acceleration
            V ω (-sin c, cos c), yaw rate ω, in MAV_FRAME_LOCAL_NED.
        """
        c, v = self.course(cmd, state, now)
        w = cmd.value
        return mavlink.MAVLink_set_position_target_local_ned_message(
            0,
            cmd.sysid,
            1,
            mavlink.MAV_FRAME_LOCAL_NED,
            VEL_TYPE_MASK,
            0.0,
            0.0,
            0.0,
            v * math.cos(c),
            v * math.sin(c),
            0.0,
            -v * w * math.sin(c),
            v * w * math.cos(c),
            0.0,
            0.0,
            w,
        )
