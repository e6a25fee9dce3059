"""The messages a ``SimVehicle`` sends once, on MAV_CMD_REQUEST_MESSAGE: AUTOPILOT_VERSION and
HOME_POSITION (unpacked pymavlink messages; the vehicle packs them with its identity)."""

from __future__ import annotations

import math

from link.mavlink import mavlink


def autopilot_version(sysid: int):
    """AUTOPILOT_VERSION as ArduPilot 4.5 sends it: MAVLink 2, SET_ATTITUDE_TARGET,
    SET_POSITION_TARGET_LOCAL_NED, COMMAND_INT and MISSION_INT capable; ``sysid`` as its uid."""
    caps = (
        mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2
        | mavlink.MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET
        | mavlink.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
        | mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
        | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    )
    return mavlink.MAVLink_autopilot_version_message(
        caps,
        (4 << 24) | (5 << 16),
        0,
        0,
        0,
        [0] * 8,
        [0] * 8,
        [0] * 8,
        0x1209,
        0x5741,
        sysid,
    )


def home_position(home):
    """HOME_POSITION at ``home`` = (lat rad, lon rad, alt m), identity quaternion, no approach."""
    lat, lon, alt = home
    return mavlink.MAVLink_home_position_message(
        round(math.degrees(lat) * 1e7),
        round(math.degrees(lon) * 1e7),
        round(alt * 1000),
        0.0,
        0.0,
        0.0,
        [1.0, 0.0, 0.0, 0.0],
        0.0,
        0.0,
        0.0,
    )
