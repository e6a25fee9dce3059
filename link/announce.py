"""What the advisor tells the ground station: STATUSTEXT severities and COLLISION threat levels.

IntEnums whose values are MAVLink's own (MAV_SEVERITY, MAV_COLLISION_THREAT_LEVEL), so that the
wiring above the link can name them without importing pymavlink.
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
