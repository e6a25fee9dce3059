"""What the advisor tells the ground station: STATUSTEXT severities and COLLISION threat levels.

IntEnums whose values are MAVLink's own (MAV_SEVERITY, MAV_COLLISION_THREAT_LEVEL), so that the
wiring above the link can name them without importing pymavlink, and the two messages built
from them (``statustext``, ``collision``), which ``link.pair.PairLink`` sends.
"""

from __future__ import annotations

from enum import IntEnum

from .mavlink import mavlink


class Severity(IntEnum):
    """A STATUSTEXT severity (MAV_SEVERITY): 0 is the most severe, 7 the least."""

    EMERGENCY = mavlink.MAV_SEVERITY_EMERGENCY
    ALERT = mavlink.MAV_SEVERITY_ALERT
    CRITICAL = mavlink.MAV_SEVERITY_CRITICAL
    ERROR = mavlink.MAV_SEVERITY_ERROR
    WARNING = mavlink.MAV_SEVERITY_WARNING
    NOTICE = mavlink.MAV_SEVERITY_NOTICE
    INFO = mavlink.MAV_SEVERITY_INFO
    DEBUG = mavlink.MAV_SEVERITY_DEBUG


class ThreatLevel(IntEnum):
    """A COLLISION message's threat level (MAV_COLLISION_THREAT_LEVEL)."""

    NONE = mavlink.MAV_COLLISION_THREAT_LEVEL_NONE
    LOW = mavlink.MAV_COLLISION_THREAT_LEVEL_LOW
    HIGH = mavlink.MAV_COLLISION_THREAT_LEVEL_HIGH


def statustext(text: str, severity: Severity):
    """A STATUSTEXT message.

    :param text: the text, cut to MAVLink's 50 characters, non-ASCII replaced by "?".
    :param severity: the severity.
    :returns: the pymavlink message.
    """
    return mavlink.MAVLink_statustext_message(int(severity), text[:50].encode("ascii", "replace"))


def collision(threat_id: int, threat: ThreatLevel, t_min: float, d_alt: float, d_horiz: float):
    """A COLLISION message (source: MAVLink GPS positions; advice: move horizontally).

    :param threat_id: the system id of the other vehicle.
    :param threat: the threat level.
    :param t_min: time to the minimum miss, s.
    :param d_alt: altitude difference, m.
    :param d_horiz: the horizontal miss, m.
    :returns: the pymavlink message.
    """
    return mavlink.MAVLink_collision_message(
        mavlink.MAV_COLLISION_SRC_MAVLINK_GPS_GLOBAL_INT,
        threat_id,
        mavlink.MAV_COLLISION_ACTION_MOVE_HORIZONTALLY,
        int(threat),
        float(t_min),
        float(d_alt),
        float(d_horiz),
    )
