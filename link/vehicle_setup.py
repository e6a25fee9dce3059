"""Setting a vehicle up as an operator would, over its own MAVLink port: parameters, a
mission, the mode, arming — and watching it fly (its own truth, where a simulator sends it).

This is the ground station's side of an experiment (``pairadvisor demo --sitl``), not the
advisor's: it speaks as system 245 on a port of its own (ArduPilot SITL's SERIAL0), so the
advisor's link sees nothing of it. Every exchange is one of ArduPilot's documented protocols:
PARAM_SET answered by PARAM_VALUE, the mission upload (MISSION_COUNT, MISSION_REQUEST_INT per
item, MISSION_ACK), COMMAND_LONG answered by COMMAND_ACK. Nothing here blocks for ever: each
wait has a deadline and says what did not happen.

Watched, with the host's receive time (s, ``time.time()``): HEARTBEAT (mode, armed),
STATUSTEXT, GLOBAL_POSITION_INT, ATTITUDE (roll, rad), SYS_STATUS's pre-arm bit, and
SIMSTATE — ArduPilot SITL's own simulated position (the physics, not the EKF's estimate).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

from .mavlink import Identity, mavlink
from .tcp import TcpClient

SETUP_SYSID = 245
SETUP_COMPID = mavlink.MAV_COMP_ID_MISSIONPLANNER
_PREARM = mavlink.MAV_SYS_STATUS_PREARM_CHECK


class SetupError(RuntimeError):
    """A setup step did not happen in time, or the vehicle refused it (said in words)."""


@dataclass(frozen=True)
class MissionItem:
    """One mission item, ``MAV_FRAME_GLOBAL_RELATIVE_ALT_INT``.

    :param command: the MAV_CMD (e.g. 16 NAV_WAYPOINT, 22 NAV_TAKEOFF).
    :param lat_deg: latitude, degrees (0 where the command has no position).
    :param lon_deg: longitude, degrees.
    :param alt_m: altitude above home, m.
    :param param1: the command's first parameter (takeoff pitch, deg, for 22).
    """

    command: int
    lat_deg: float = 0.0
    lon_deg: float = 0.0
    alt_m: float = 0.0
    param1: float = 0.0


@dataclass
class Watched:
    """What one vehicle showed, with host receive times (s).

    ``truth``: (t, lat_deg, lon_deg) from SIMSTATE; ``roll``: (t, rad) from ATTITUDE;
    ``position``: the latest GLOBAL_POSITION_INT as (t, lat_deg, lon_deg, rel_alt_m, vn, ve);
    ``velocity``: every GLOBAL_POSITION_INT's (t, vn, ve), m/s;
    ``texts``: (t, text); ``mode`` the custom mode and ``modes`` each change as (t, mode),
    ``armed`` and ``armed_at`` (when the HEARTBEAT first said so), ``prearm_ok`` (SYS_STATUS);
    ``version``: AUTOPILOT_VERSION's flight software version and git hash, once asked.
    """

    truth: list[tuple[float, float, float]] = field(default_factory=list)
    roll: list[tuple[float, float]] = field(default_factory=list)
    position: tuple[float, ...] | None = None
    velocity: list[tuple[float, float, float]] = field(default_factory=list)
    texts: list[tuple[float, str]] = field(default_factory=list)
    mode: int | None = None
    modes: list[tuple[float, int]] = field(default_factory=list)
    armed: bool = False
    armed_at: float | None = None
    prearm_ok: bool = False
    version: str | None = None


class VehicleSetup:
    """One vehicle's setup link (TCP client, reconnecting while the vehicle boots).

    :param sysid: the vehicle's system id.
    :param host: its TCP host (loopback for SITL in its namespace).
    :param port: its TCP port (SITL SERIAL0: 5760 + 10 × instance).
    :param clock: wall time, s (receive times).
    """

    def __init__(self, sysid: int, host: str, port: int, clock=time.time):
        self.sysid = sysid
        self.conn = TcpClient(host, port, SETUP_SYSID, SETUP_COMPID)
        self.me = Identity(SETUP_SYSID, SETUP_COMPID)
        self.clock = clock
        self.seen = Watched()
        self.params: dict[str, float] = {}
        self.acks: dict[int, int] = {}  # command → last MAV_RESULT
        self._mission: list[MissionItem] | None = None
        self.mission_result: int | None = None

    def send(self, msg) -> None:
        """Send ``msg`` as the setup identity.

        :param msg: a pymavlink message object.
        """
        self.conn.write(self.me.pack(msg))

    def poll(self) -> None:
        """Read and take in every message waiting (never blocks)."""
        msgs, _ = self.conn.receive()
        now = self.clock()
        for m in msgs:
            if m.get_srcSystem() == self.sysid:
                self._take(m, m.get_type(), now)

    def _take(self, m, kind: str, now: float) -> None:
        s = self.seen
        if kind == "HEARTBEAT" and m.autopilot != mavlink.MAV_AUTOPILOT_INVALID:
            if m.custom_mode != s.mode:
                s.modes.append((now, m.custom_mode))
            armed = bool(m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
            if armed and not s.armed:
                s.armed_at = now
            s.mode, s.armed = m.custom_mode, armed
        elif kind == "SIMSTATE":
            s.truth.append((now, m.lat * 1e-7, m.lng * 1e-7))
        elif kind == "ATTITUDE":
            s.roll.append((now, m.roll))
        elif kind == "GLOBAL_POSITION_INT":
            vn, ve = m.vx / 100, m.vy / 100
            s.position = (now, m.lat * 1e-7, m.lon * 1e-7, m.relative_alt * 1e-3, vn, ve)
            s.velocity.append((now, vn, ve))
        elif kind == "STATUSTEXT":
            s.texts.append((now, m.text))
        elif kind == "SYS_STATUS":
            s.prearm_ok = bool(m.onboard_control_sensors_health & _PREARM)
        elif kind == "PARAM_VALUE":
            self.params[m.param_id] = m.param_value
        elif kind == "COMMAND_ACK":
            self.acks[m.command] = m.result
        elif kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST") and self._mission is not None:
            if 0 <= m.seq < len(self._mission):
                self.send(self._item(m.seq, self._mission[m.seq]))
        elif kind == "MISSION_ACK" and self._mission is not None:
            self.mission_result = m.type
        elif kind == "AUTOPILOT_VERSION":
            v = m.flight_sw_version
            git = bytes(m.flight_custom_version).rstrip(b"\0").decode("ascii", "replace")
            s.version = f"{v >> 24 & 255}.{v >> 16 & 255}.{v >> 8 & 255} ({git})"

    def wait(self, done, timeout_s: float, what: str, others=()) -> None:
        """Poll until ``done()`` is true.

        :param done: a predicate.
        :param timeout_s: the deadline, s from now.
        :param what: what was awaited, for the error.
        :param others: other ``VehicleSetup`` links to keep reading meanwhile.
        :raises SetupError: at the deadline, "vehicle N: WHAT not within T s".
        """
        end = time.monotonic() + timeout_s
        while not done():
            if time.monotonic() > end:
                raise SetupError(f"vehicle {self.sysid}: {what} not within {timeout_s:g} s")
            self.poll()
            for o in others:
                o.poll()
            time.sleep(0.01)

    def command(self, command: int, *params: float, timeout_s: float = 3.0) -> int:
        """COMMAND_LONG ``command`` with up to 7 ``params``; returns its COMMAND_ACK result.

        :param command: the MAV_CMD.
        :param params: its parameters (missing ones 0).
        :param timeout_s: how long to wait for the ACK, s.
        """
        p = [float(x) for x in params] + [0.0] * (7 - len(params))
        self.acks.pop(command, None)
        self.send(mavlink.MAVLink_command_long_message(self.sysid, 1, command, 0, *p))
        self.wait(lambda: command in self.acks, timeout_s, f"COMMAND_ACK for {command}")
        return self.acks[command]

    def set_param(self, name: str, value: float, timeout_s: float = 5.0) -> None:
        """Set parameter ``name`` and check the vehicle's PARAM_VALUE says ``value``.

        :param name: the parameter name (≤ 16 characters).
        :param value: the value.
        :param timeout_s: the deadline, s.
        :raises SetupError: not confirmed, or confirmed with another value.
        """
        self.params.pop(name, None)
        self.send(
            mavlink.MAVLink_param_set_message(
                self.sysid, 1, name.encode(), float(value), mavlink.MAV_PARAM_TYPE_REAL32
            )
        )
        self.wait(lambda: name in self.params, timeout_s, f"PARAM_VALUE {name}")
        if not math.isclose(self.params[name], value, rel_tol=1e-6, abs_tol=1e-6):
            raise SetupError(f"vehicle {self.sysid}: {name} is {self.params[name]}, not {value}")

    def get_param(self, name: str, timeout_s: float = 5.0) -> float:
        """Parameter ``name``'s value, read from the vehicle.

        :param name: the parameter name.
        :param timeout_s: the deadline, s.
        """
        self.params.pop(name, None)
        self.send(mavlink.MAVLink_param_request_read_message(self.sysid, 1, name.encode(), -1))
        self.wait(lambda: name in self.params, timeout_s, f"PARAM_VALUE {name}")
        return self.params[name]

    def interval(self, msgid: int, hz: float) -> int:
        """Ask for message ``msgid`` at ``hz`` on this link; returns the ACK's MAV_RESULT.

        :param msgid: the MAVLink message id.
        :param hz: the rate, Hz.
        """
        return self.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, msgid, 1e6 / hz)

    def _item(self, seq: int, it: MissionItem):
        return mavlink.MAVLink_mission_item_int_message(
            self.sysid, 1, seq, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, it.command,
            0, 1, it.param1, 0, 0, 0, round(it.lat_deg * 1e7), round(it.lon_deg * 1e7),
            it.alt_m, mavlink.MAV_MISSION_TYPE_MISSION,
        )  # fmt: skip

    def upload_mission(self, items: list[MissionItem], timeout_s: float = 60.0) -> None:
        """Upload ``items`` (item 0 is home, as ArduPilot numbers them).

        :param items: the mission, home first.
        :param timeout_s: the deadline for an accepted upload, s.
        :raises SetupError: no ACK, or not MAV_MISSION_ACCEPTED.
        """
        end = time.monotonic() + timeout_s
        while True:
            self._mission, self.mission_result = list(items), None
            self.send(
                mavlink.MAVLink_mission_count_message(
                    self.sysid, 1, len(items), mavlink.MAV_MISSION_TYPE_MISSION
                )
            )
            self.wait(lambda: self.mission_result is not None, timeout_s, "MISSION_ACK")
            if self.mission_result == mavlink.MAV_MISSION_ACCEPTED:
                return
            # while booting, ArduPilot's mission storage holds 0 items ("Only 0 items are
            # supported", MAV_MISSION_NO_SPACE): ask again until the deadline
            if self.mission_result != mavlink.MAV_MISSION_NO_SPACE or time.monotonic() > end:
                raise SetupError(f"vehicle {self.sysid}: mission refused ({self.mission_result})")
            time.sleep(1.0)

    def set_mode(self, mode: int) -> int:
        """MAV_CMD_DO_SET_MODE to ArduPilot custom mode ``mode``; returns the ACK's result.

        :param mode: the custom mode number (e.g. Plane AUTO 10).
        """
        return self.command(
            mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, mode
        )

    def arm(self) -> int:
        """MAV_CMD_COMPONENT_ARM_DISARM (arm, checks on); returns the ACK's result."""
        return self.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)

    def ask_version(self) -> None:
        """Request AUTOPILOT_VERSION (arrives into ``seen.version``)."""
        self.command(mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION)

    def close(self) -> None:
        """Close the link."""
        self.conn.close()
