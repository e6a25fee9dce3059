"""GUIDED targets as ArduPilot reads them: SET_ATTITUDE_TARGET (Plane) and
SET_POSITION_TARGET_LOCAL_NED (Copter), by the rules of ArduPilot's handlers (master, 2025-07-21).

ArduPlane (``GCS_MAVLINK_Plane::handle_set_attitude_target``) inverts the type mask
(``mask ^ 0xFF``, so that a set bit means "use") and takes ``attitude_mask = mask & 0b10000111``
(the attitude bit and the three body-rate bits): the roll from the quaternion if
``attitude_mask & 0b10000001``, the pitch if ``& 0b10000010``, the yaw if ``& 0b10000100``,
and all three if ``attitude_mask == 0b10000000``. So "attitude used, rates ignored" (type mask
71) takes pitch and yaw as well; the roll alone is asked for by ignoring the attitude and the
pitch and yaw rates and *using* the roll rate (type mask 198).

ArduCopter (``GCS_MAVLINK_Copter::handle_message_set_position_target_local_ned``): with the
position ignored and the velocity used it calls ``set_velaccel(vel, accel, yaw, yaw_rate)``;
the acceleration is used unless its bits are ignored; FORCE_SET with an acceleration is
rejected (the vehicle stops: ``mode_guided.init``), as is a frame it does not know. The
simulator flies MAV_FRAME_LOCAL_NED only (ArduCopter also takes the offset and body frames):
another frame stops it too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from link.mavlink import mavlink


def plane_attitude_axes(type_mask: int) -> tuple[bool, bool, bool]:
    """Which Euler angles ArduPlane takes from a SET_ATTITUDE_TARGET quaternion.

    :param type_mask: the message's type mask (ATTITUDE_TARGET_TYPEMASK bits, set = ignore).
    :returns: (roll, pitch, yaw) taken, by ArduPlane's rule (module docstring).
    """
    attitude_mask = (type_mask ^ 0xFF) & 0b1000_0111
    every = attitude_mask == 0b1000_0000
    return (
        every or bool(attitude_mask & 0b1000_0001),
        every or bool(attitude_mask & 0b1000_0010),
        every or bool(attitude_mask & 0b1000_0100),
    )


def quaternion_roll(q) -> float:
    """The Euler roll (rad) of a quaternion ``q`` = (w, x, y, z)."""
    w, x, y, z = q
    return math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))


@dataclass(frozen=True)
class CopterTarget:
    """A velocity target as ArduCopter's ``set_velaccel`` takes it (SI, north and east).

    :param vn: velocity north, m/s.
    :param ve: velocity east, m/s.
    :param an: feed-forward acceleration north, m/s² (0 when ignored).
    :param ae: feed-forward acceleration east, m/s².
    :param yaw_rate: yaw rate, rad/s (0 when ignored: the yaw is held).
    :param time_s: when it was received (simulator time, s).
    """

    vn: float
    ve: float
    an: float
    ae: float
    yaw_rate: float
    time_s: float

    def velocity_at(self, now_s: float) -> tuple[float, float]:
        """The velocity target projected to ``now_s`` (s) by the feed-forward, as
        ``AC_PosControl::input_vel_accel_NE`` advances it every loop (m/s)."""
        dt = max(0.0, now_s - self.time_s)
        return self.vn + self.an * dt, self.ve + self.ae * dt


#: Stop: what ArduCopter does with a target it rejects (``mode_guided.init``: hold still).
STOP = "stop"


def copter_target(msg, now_s: float) -> CopterTarget | str | None:
    """A SET_POSITION_TARGET_LOCAL_NED as ArduCopter reads it.

    :param msg: the decoded message.
    :param now_s: simulator time (s), the target's stamp.
    :returns: the velocity target; ``STOP`` for one ArduCopter rejects (FORCE_SET with an
        acceleration) or a frame other than LOCAL_NED; None for a kind of target the
        simulator does not fly (a position).
    """
    mask = int(msg.type_mask)
    pos_ignore = mask & mavlink.POSITION_TARGET_TYPEMASK_X_IGNORE
    vel_ignore = mask & mavlink.POSITION_TARGET_TYPEMASK_VX_IGNORE
    acc_ignore = mask & mavlink.POSITION_TARGET_TYPEMASK_AX_IGNORE
    yaw_rate_ignore = mask & mavlink.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
    force_set = mask & mavlink.POSITION_TARGET_TYPEMASK_FORCE_SET
    if msg.coordinate_frame != mavlink.MAV_FRAME_LOCAL_NED or (force_set and not acc_ignore):
        return STOP
    if not pos_ignore or vel_ignore:
        return None
    an, ae = (0.0, 0.0) if acc_ignore else (float(msg.afx), float(msg.afy))
    rate = 0.0 if yaw_rate_ignore else float(msg.yaw_rate)
    return CopterTarget(float(msg.vx), float(msg.vy), an, ae, rate, now_s)
