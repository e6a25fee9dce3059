"""The advisor's MAVLink boundary: two vehicles' telemetry in, commands and announcements out.

``PairLink`` connects to one endpoint that carries both vehicles (a router, a SITL swarm) or to
one endpoint each; it identifies vehicles by system id from their HEARTBEAT, negotiates the
streams it needs once per vehicle (MAV_CMD_SET_MESSAGE_INTERVAL at rates the autopilot
accepts, ``link.streams``), decodes GLOBAL_POSITION_INT, ATTITUDE and SYSTEM_TIME into typed,
SI-unit ``VehicleState`` with the vehicle's own timestamp, and sends what the advisor decided:
SET_ATTITUDE_TARGET roll (fixed wing) or SET_POSITION_TARGET_LOCAL_NED velocity turning at
the commanded rate + yaw rate (multirotor; ``link.commands``), mode changes with COMMAND_ACK
and retries, COLLISION and STATUSTEXT to whoever listens on the vehicles' links and, if one
is given, to a ground station's endpoint of its own
(announcements only, never commands: behind MAVProxy nothing from the advisor reaches a GCS).
Every packet is numbered in sequence per link (``Identity.pack``). It never chooses a strategy.

Time: a state carries the vehicle's time mapped onto the advisor's clock, from its receipts
(the least-delayed of the last few seconds), or from SYSTEM_TIME (unix time against
time_boot_ms) while that agrees with them (``link.telemetry``); a disagreeing vehicle clock is
said once in ``events``. A malformed datagram or a message from a system that is not one of
the two vehicles is counted and dropped, never fatal. Every datagram in and out goes to the
tlog if one is given, through ``advisor.formats.tlog`` ([uint64 big-endian unix µs][packet],
the format MAVProxy and Mission Planner write).
"""

from __future__ import annotations

import contextlib
import select
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import BinaryIO

from advisor.formats.tlog import TlogWriter
from advisor.physical.advisory import Command
from advisor.physical.encounter import VehicleState

from .announce import Severity, ThreatLevel, collision, statustext
from .commands import CourseKeeper, attitude_target
from .errors import LinkError
from .mavlink import Identity, mavlink, open_endpoint, receive
from .streams import StreamNegotiation
from .telemetry import LinkVehicle, decode, tick_ns, vehicle_state

OWN_SYSID = 250
OWN_COMPID = mavlink.MAV_COMP_ID_ONBOARD_COMPUTER
MODE_ACK_TIMEOUT_S = 1.0
MODE_RETRIES = 3
SYSTEM_TIME_HZ = 1.0


@dataclass
class Tick:
    """A TIMESYNC request from a vehicle: in lockstep runs, the simulator's clock.

    :param conn: the connection it arrived on (the answer goes back there).
    :param ts1: the sender's clock, ns.
    """

    conn: object
    ts1: int


@dataclass
class ModeRequest:
    """A mode change awaiting its COMMAND_ACK (or a HEARTBEAT showing the mode).

    :param sysid: the vehicle.
    :param mode: the ArduPilot custom mode number asked for (see ``link.modes``).
    :param sent_at: the advisor's clock when last sent, s.
    :param tries: how many times it has been sent.
    :param done: acknowledged, or the vehicle's HEARTBEAT shows the mode.
    :param failed: given up after ``MODE_RETRIES`` unacknowledged tries.
    :param refused: the COMMAND_ACK result when the autopilot refused it (MAV_RESULT), or None.
    """

    sysid: int
    mode: int
    sent_at: float
    tries: int = 1
    done: bool = False
    failed: bool = False
    refused: int | None = None


class PairLink:
    """Both vehicles over MAVLink. ``clock()`` is the advisor's time (wall, or lockstep).

    :param endpoints: endpoint strings (see ``link.mavlink.parse_endpoint``), at least one.
    :param vehicles: the two vehicles' system ids.
    :param clock: the advisor's clock, s.
    :param stream_hz: the GLOBAL_POSITION_INT and ATTITUDE rate to ask first, Hz (lower
        rates follow on refusal, ``link.streams``).
    :param tlog: a binary file every datagram in and out is logged to, or None.
    :param gcs: a ground station's endpoint, or None: announcements (STATUSTEXT, COLLISION)
        go there too, commands never.
    :raises LinkError: without endpoints; ``EndpointError`` (a ``LinkError``) for a bad one.
    """

    def __init__(
        self,
        endpoints: Iterable[str],
        vehicles: Iterable[int],
        *,
        clock: Callable[[], float],
        stream_hz: float = 25.0,
        tlog: BinaryIO | None = None,
        gcs: str | None = None,
    ):
        endpoints = list(endpoints)
        if not endpoints:
            raise LinkError("need at least one endpoint")
        self.conns = [open_endpoint(e, OWN_SYSID, OWN_COMPID) for e in endpoints]
        self.gcs = None if gcs is None else open_endpoint(gcs, OWN_SYSID, OWN_COMPID)
        self.vehicles = {s: LinkVehicle(s) for s in vehicles}
        self.clock = clock
        self.stream_hz = stream_hz
        self.tlog = None if tlog is None else TlogWriter(tlog)
        self.me = Identity(OWN_SYSID, OWN_COMPID)
        self.modes: dict[int, ModeRequest] = {}
        self.counts = {"malformed": 0, "foreign": 0, "received": 0, "sent": 0, "acks": 0}
        self.busy_s = 0.0  # time spent reading and decoding (not waiting)
        self.events: list[str] = []
        self.courses = CourseKeeper()  # each multirotor's commanded course (link.commands)
        self.streams = StreamNegotiation(
            self._to,
            [
                (mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, stream_hz),
                (mavlink.MAVLINK_MSG_ID_ATTITUDE, stream_hz),
                (mavlink.MAVLINK_MSG_ID_SYSTEM_TIME, SYSTEM_TIME_HZ),
            ],
            self.events,
        )

    # --- reading -----------------------------------------------------------------------

    def _log(self, data: bytes) -> None:
        if self.tlog is not None:
            self.tlog.write(self.clock(), data)

    def poll(self, timeout: float = 0.0) -> list[Tick]:
        """Read everything pending, update the vehicles, retry unacknowledged mode changes.

        :param timeout: how long to wait for the first datagram, s (0: do not wait).
        :returns: the TIMESYNC requests (lockstep ticks) that arrived.
        """
        socks = [p for c in self.conns if (p := getattr(c, "port", None)) is not None]
        if timeout > 0 and socks:
            select.select(socks, [], [], timeout)
        t0 = time.perf_counter()
        ticks: list[Tick] = []
        for conn in self.conns:
            msgs, bad = receive(conn)
            self.counts["malformed"] += bad
            for msg in msgs:
                self._handle(conn, msg, ticks)
        if self.gcs is not None:
            self.counts["gcs_in"] = self.counts.get("gcs_in", 0) + len(receive(self.gcs)[0])
        self._service_modes()
        self.busy_s += time.perf_counter() - t0
        return ticks

    def _handle(self, conn, msg, ticks: list[Tick]) -> None:
        src = msg.get_srcSystem()
        v = self.vehicles.get(src)
        if v is None:
            self.counts["foreign"] += 1
            return
        self.counts["received"] += 1
        buf = msg.get_msgbuf()
        if buf:
            self._log(bytes(buf))
        now = self.clock()
        kind = msg.get_type()
        v.conn = conn
        v.counts[kind] = v.counts.get(kind, 0) + 1
        decode(v, msg, now)
        if v.events:  # the clock notes, once per onset (see link.telemetry)
            self.events.extend(v.events)
            v.events.clear()
        if kind == "HEARTBEAT" and v.last_heartbeat == now:
            self.request_streams(src)  # once per vehicle, at its autopilot's first HEARTBEAT
        if kind == "COMMAND_ACK":
            self.counts["acks"] += 1
            req = self.modes.get(src)
            if msg.command == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL and msg.target_system in (
                0,
                OWN_SYSID,
            ):
                self.streams.on_ack(src, msg.result)
            elif req is not None and msg.command == mavlink.MAV_CMD_DO_SET_MODE:
                if msg.result == mavlink.MAV_RESULT_ACCEPTED:
                    req.done = True
                elif msg.result != mavlink.MAV_RESULT_IN_PROGRESS and not req.done:
                    req.refused, req.done = msg.result, True
                    self.events.append(
                        f"vehicle {src}: mode {req.mode} refused ({_result_name(msg.result)})"
                    )
        elif (ts1 := tick_ns(msg)) is not None:
            ticks.append(Tick(conn, ts1))

    def state(self, sysid: int) -> VehicleState | None:
        """The latest state of a vehicle, stamped with its own time on the advisor's clock.

        :param sysid: one of the two vehicles.
        :returns: the state (SI units), or None before its position and time are known.
        """
        return vehicle_state(self.vehicles[sysid])

    # --- writing -----------------------------------------------------------------------

    def _send(self, msg, conn=None, *, gcs: bool = False) -> None:
        """``msg`` packed for each link it goes out on (each has its own sequence numbers):
        ``conn``, or every vehicle connection, and the ground station's if ``gcs``."""
        targets = [conn] if conn is not None else list(self.conns)
        if gcs and self.gcs is not None:
            targets.append(self.gcs)
        for c in targets:
            data = self.me.pack(msg, c)
            c.write(data)
            self._log(data)
        self.counts["sent"] += 1

    def _to(self, sysid: int, msg) -> None:
        v = self.vehicles[sysid]
        self._send(msg, v.conn)

    def answer_tick(self, tick: Tick, now: float) -> None:
        """Answer a TIMESYNC request (releases the simulator's next step in lockstep).

        :param tick: the request.
        :param now: the advisor's clock, s (sent as tc1 in ns).
        """
        self._send(mavlink.MAVLink_timesync_message(max(1, round(now * 1e9)), tick.ts1), tick.conn)

    def request_streams(self, sysid: int) -> None:
        """Begin negotiating a vehicle's streams (once; ``link.streams``): GLOBAL_POSITION_INT
        and ATTITUDE from ``stream_hz`` down until accepted, SYSTEM_TIME at 1 Hz.

        :param sysid: the vehicle.
        """
        self.streams.start(sysid)

    def settle_streams(self, timeout_s: float = 15.0) -> list[Tick]:
        """Read until the stream negotiations begun are finished (or ``timeout_s`` of wall time
        passed): in lockstep, so that the requests, their repeats and answers all fall on one
        simulated instant whatever the wall clock does (runs repeat exactly).

        :param timeout_s: the longest wait, s.
        :returns: the TIMESYNC requests that arrived meanwhile.
        """
        ticks: list[Tick] = []
        deadline = time.monotonic() + timeout_s
        while self.streams.busy() and time.monotonic() < deadline:
            ticks += self.poll(0.01)
        return ticks

    def stream_report(self) -> dict:
        """The rates each vehicle settled on (``StreamNegotiation.report``)."""
        return self.streams.report()

    def set_mode(self, sysid: int, mode: int) -> None:
        """Ask for a mode (COMMAND_LONG MAV_CMD_DO_SET_MODE); ACK awaited, retried.

        :param sysid: the vehicle.
        :param mode: an ArduPilot custom mode number for the vehicle's kind (``link.modes``).
        """
        self.modes[sysid] = ModeRequest(sysid, mode, self.clock())
        self._send_mode(sysid, mode)

    def mode_refusal(self, sysid: int) -> str | None:
        """Vehicle ``sysid``'s refusal of the latest mode change, in words (its COMMAND_ACK result,
        or no answer after ``MODE_RETRIES`` tries), or None: data for the advisor, which
        judges what it means."""
        req = self.modes.get(sysid)
        if req is None:
            return None
        if req.refused is not None:
            return f"COMMAND_ACK {_result_name(req.refused)}"
        if req.failed:
            return f"mode {req.mode} not acknowledged after {req.tries} tries"
        return None

    def _send_mode(self, sysid: int, mode: int) -> None:
        self._to(
            sysid,
            mavlink.MAVLink_command_long_message(
                sysid,
                1,
                mavlink.MAV_CMD_DO_SET_MODE,
                0,
                mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                mode,
                0,
                0,
                0,
                0,
                0,
            ),
        )

    def _service_modes(self) -> None:
        """Retry unacknowledged mode changes and stream requests."""
        now = self.clock()
        self.streams.service()
        for req in self.modes.values():
            if req.done or req.failed:
                continue
            v = self.vehicles[req.sysid]
            if v.custom_mode == req.mode:
                req.done = True
            elif now - req.sent_at > MODE_ACK_TIMEOUT_S:
                if req.tries >= MODE_RETRIES:
                    req.failed = True
                    self.events.append(f"vehicle {req.sysid}: mode {req.mode} not acknowledged")
                else:
                    req.tries += 1
                    req.sent_at = now
                    self._send_mode(req.sysid, req.mode)

    def send_command(self, cmd: Command, state: VehicleState, now: float) -> None:
        """One vehicle's half of the strategy, translated for its autopilot (``link.commands``).

        A bank command (fixed wing) becomes SET_ATTITUDE_TARGET with the roll only (ArduPlane's
        type-mask rule); a turn-rate command (multirotor) SET_POSITION_TARGET_LOCAL_NED whose
        velocity turns at the commanded rate from the course where the sequence of commands
        began, with its centripetal acceleration and the yaw rate (ArduCopter's velocity does
        not follow its yaw).

        :param cmd: the command (``value`` in rad for "bank", rad/s otherwise).
        :param state: the vehicle's latest state.
        :param now: the advisor's clock, s.
        """
        if cmd.kind == "bank":
            msg = attitude_target(cmd)
        else:
            msg = self.courses.velocity_target(cmd, state, now)
        self._to(cmd.sysid, msg)

    def announce(self, text: str, severity: Severity = Severity.NOTICE) -> None:
        """STATUSTEXT on the vehicles' links and to the ground station (``link.announce``).

        :param text: the text, cut to MAVLink's 50 characters, non-ASCII replaced by "?".
        :param severity: the STATUSTEXT severity.
        """
        self._send(statustext(text, severity), gcs=True)

    def collision(
        self, threat_id: int, threat: ThreatLevel, t_min: float, d_alt: float, d_horiz: float
    ) -> None:
        """COLLISION about vehicle ``threat_id`` on the vehicles' links and to the ground station.

        :param threat_id: the system id of the other vehicle.
        :param threat: the threat level.
        :param t_min: time to the minimum miss, s.
        :param d_alt: altitude difference, m.
        :param d_horiz: the horizontal miss, m.
        """
        self._send(collision(threat_id, threat, t_min, d_alt, d_horiz), gcs=True)

    def send_own(self, msg, *, gcs: bool = True) -> None:
        """One of the advisor's own messages (``link.announce``: its HEARTBEAT, the lockstep
        marker) on every vehicle link, and to the ground station if ``gcs``.

        :param msg: the message, as ``link.announce`` builds it.
        :param gcs: to the ground station too.
        """
        self._send(msg, gcs=gcs)

    def listening(self) -> list[str]:
        """The UDP endpoints this link listens on, as ``udpin:HOST:PORT`` with the port the OS
        chose where 0 was asked for (so a peer can be pointed at it)."""
        out = []
        for conn in self.conns:
            if getattr(conn, "udp_server", False):
                host, port = conn.port.getsockname()[:2]
                out.append(f"udpin:{host}:{port}")
        return out

    def waiting(self) -> list[str]:
        """The TCP endpoints not connected yet (retried in the background), as written."""
        return [str(c) for c in self.conns if getattr(c, "connected", True) is False]

    def close(self) -> None:
        """Close every connection (errors on closing are ignored)."""
        for c in [*self.conns, *([self.gcs] if self.gcs is not None else [])]:
            with contextlib.suppress(OSError):
                c.close()


def _result_name(result: int) -> str:
    """A MAV_RESULT's name without its prefix, e.g. "DENIED"."""
    entry = mavlink.enums["MAV_RESULT"].get(result)
    return entry.name.removeprefix("MAV_RESULT_") if entry is not None else str(result)
