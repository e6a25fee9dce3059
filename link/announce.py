"""What the advisor tells the ground station: STATUSTEXT severities and COLLISION threat levels.

IntEnums whose values are MAVLink's own (MAV_SEVERITY, MAV_COLLISION_THREAT_LEVEL), so that the
wiring above the link can name them without importing pymavlink, and the messages built from
them (``statustext``, ``collision``), which ``link.pair.PairLink`` sends; besides, the advisor's
own HEARTBEAT (``heartbeat``: an onboard controller with no autopilot, so that nothing takes it
for a vehicle) and the marker of a lockstep run (``lockstep_marker``, NAMED_VALUE_INT
``PA_LOCK`` = 1, sent once at the first tick: how ``replay`` knows a lockstep run's tlog).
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


#: The NAMED_VALUE_INT name of the lockstep marker.
LOCKSTEP_MARKER = "PA_LOCK"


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


def heartbeat(active: bool):
    """The advisor's HEARTBEAT: MAV_TYPE_ONBOARD_CONTROLLER, MAV_AUTOPILOT_INVALID (a
    vehicle's names a real autopilot: this one is never taken for a vehicle).

    :param active: MAV_STATE_ACTIVE (advising both vehicles), else MAV_STATE_STANDBY.
    :returns: the pymavlink message.
    """
    state = mavlink.MAV_STATE_ACTIVE if active else mavlink.MAV_STATE_STANDBY
    return mavlink.MAVLink_heartbeat_message(
        mavlink.MAV_TYPE_ONBOARD_CONTROLLER, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, state, 3
    )


def lockstep_marker():
    """The marker of a lockstep run: NAMED_VALUE_INT ``LOCKSTEP_MARKER`` = 1 (time 0).

    :returns: the pymavlink message.
    """
    return mavlink.MAVLink_named_value_int_message(0, LOCKSTEP_MARKER.encode("ascii"), 1)


def is_lockstep_marker(msg) -> bool:
    """True if ``msg`` (a decoded pymavlink message) is the lockstep marker."""
    if msg.get_type() != "NAMED_VALUE_INT":
        return False
    name = msg.name.decode("ascii", "replace") if isinstance(msg.name, bytes) else msg.name
    return name.rstrip("\x00") == LOCKSTEP_MARKER and msg.value == 1
