"""Decoding two vehicles' telemetry into typed states: shared by the live link and replay.

GLOBAL_POSITION_INT (degE7, mm, cm/s, cdeg), ATTITUDE (rad) and SYSTEM_TIME become SI-unit
``VehicleState`` with the vehicle's own timestamp mapped onto the advisor's clock: through
SYSTEM_TIME (unix time against time_boot_ms) when the vehicle sends it, else through the
earliest receipt (the smallest receipt-minus-boot offset seen).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

from advisor.physical.encounter import VehicleState

from .mavlink import mavlink


@dataclass
class LinkVehicle:
    """What the link knows of one vehicle (system id ``sysid``), updated by ``decode``.

    Times are on the advisor's clock in seconds; ``gpi`` is (boot s, lat deg, lon deg, alt m,
    vn, ve, vd m/s, heading cdeg) and ``att`` (boot s, roll rad, yaw rate rad/s). ``fixed_wing``
    is None until a HEARTBEAT from the vehicle's autopilot arrives.
    """

    sysid: int
    conn: object = None  # the connection it was last heard on
    fixed_wing: bool | None = None
    custom_mode: int | None = None
    last_heartbeat: float = -math.inf
    boot_offset: float | None = None  # advisor time = boot time + this (SYSTEM_TIME)
    recv_offset: float | None = None  # fallback: min over messages of (receipt - boot time)
    gpi: tuple | None = None
    att: tuple | None = None
    counts: dict[str, int] = field(default_factory=dict)
    gpi_receipts: deque = field(default_factory=lambda: deque(maxlen=200))
    streams_requested_at: float = -math.inf

    def to_clock(self, boot_s: float) -> float | None:
        """The advisor's time (s) of a vehicle boot time ``boot_s`` (s); None before a mapping."""
        off = self.boot_offset if self.boot_offset is not None else self.recv_offset
        return None if off is None else boot_s + off

    def rate_hz(self, now: float, window: float = 2.0) -> float:
        """GLOBAL_POSITION_INT arrivals per second over the last ``window`` s before ``now`` (s)."""
        n = sum(1 for t in self.gpi_receipts if now - t <= window)
        return n / window


def tick_ns(msg) -> int | None:
    """A TIMESYNC request's ``ts1`` (the sender's clock, ns), or None for any other message.

    :param msg: a decoded pymavlink message.
    :returns: ``ts1`` when ``msg`` is a TIMESYNC request (``tc1 == 0``), else None.
    """
    if msg.get_type() == "TIMESYNC" and msg.tc1 == 0:
        return int(msg.ts1)
    return None


def decode(v: LinkVehicle, msg, now: float) -> None:
    """Update ``v`` from one of its messages.

    :param v: the vehicle the message came from.
    :param msg: a decoded pymavlink message (HEARTBEAT, SYSTEM_TIME, GLOBAL_POSITION_INT and
        ATTITUDE are used, anything else is ignored).
    :param now: the advisor's clock at receipt, s.
    """
    kind = msg.get_type()
    if kind == "HEARTBEAT":
        if msg.autopilot == mavlink.MAV_AUTOPILOT_INVALID:
            return  # a GCS or companion sharing the id: not the vehicle
        v.fixed_wing = msg.type == mavlink.MAV_TYPE_FIXED_WING
        v.custom_mode = int(msg.custom_mode)
        v.last_heartbeat = now
    elif kind == "SYSTEM_TIME":
        if msg.time_unix_usec > 0:
            v.boot_offset = msg.time_unix_usec * 1e-6 - msg.time_boot_ms * 1e-3
    elif kind == "GLOBAL_POSITION_INT":
        t_boot = msg.time_boot_ms * 1e-3
        off = now - t_boot
        v.recv_offset = off if v.recv_offset is None else min(v.recv_offset, off)
        v.gpi = (
            t_boot,
            msg.lat * 1e-7,
            msg.lon * 1e-7,
            msg.alt * 1e-3,
            msg.vx * 0.01,
            msg.vy * 0.01,
            msg.vz * 0.01,
            msg.hdg,
        )
        v.gpi_receipts.append(now)
    elif kind == "ATTITUDE":
        v.att = (msg.time_boot_ms * 1e-3, float(msg.roll), float(msg.yawspeed))


def vehicle_state(v: LinkVehicle) -> VehicleState | None:
    """The latest state of ``v`` in SI units, stamped with its own time on the advisor's clock.

    :returns: the state, or None before a position and a time mapping exist.
    """
    if v.gpi is None:
        return None
    t_boot, lat, lon, alt, vn, ve, vd, hdg = v.gpi
    t = v.to_clock(t_boot)
    if t is None:
        return None
    roll = yaw_rate = None
    if v.att is not None and abs(v.att[0] - t_boot) < 1.0:
        roll, yaw_rate = v.att[1], v.att[2]
    return VehicleState(
        sysid=v.sysid,
        time_s=t,
        lat_rad=math.radians(lat),
        lon_rad=math.radians(lon),
        alt_m=alt,
        vn_mps=vn,
        ve_mps=ve,
        vd_mps=vd,
        heading_rad=None if hdg == 65535 else math.radians(hdg * 0.01),
        roll_rad=roll if v.fixed_wing else None,
        yaw_rate_rps=yaw_rate if v.fixed_wing is False else None,
    )
