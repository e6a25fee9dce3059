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
the two vehicles is counted and dropped, never fatal.

Trust: with a signing key (``use_signing``, ``link.signing``) every packet sent is signed and
every packet received is checked before it is decoded (with ``require``, unsigned, MAVLink 1,
wrong-key and replayed frames are rejected, counted per reason in ``counts["rejected"]``). A
vehicle is bound to the connection and address its autopilot's first HEARTBEAT came from
(``link.identity``): the same system id from elsewhere is a spoof, ignored and counted. What
goes out goes only where the vehicles are: a command to its vehicle's connection and address,
announcements to every vehicle's and to the ground station's, never to a peer that merely
wrote to a listening port (pymavlink's ``udpin`` would answer every one of them).

Logging: every message is decoded first and logged after, to the tlog if one is given, through
``advisor.formats.tlog`` ([uint64 big-endian unix µs][packet], the format MAVProxy and
Mission Planner write). Advising never depends on it: the first failed write (a full disk, a
revoked permission) is counted (``log_errors``), said once in the events, and the tlog is
not written again.
"""

from __future__ import annotations

import contextlib
import select
import time
from collections.abc import Callable, Iterable
from typing import BinaryIO

from advisor.formats.tlog import TlogWriter
from advisor.physical.encounter import VehicleState

from .commands import CourseKeeper
from .errors import LinkError
from .identity import Identities
from .mavlink import Identity, mavlink, open_endpoint, receive, send_to
from .mode_changes import ModeChanges, ModeRequest
from .outgoing import Outgoing
from .signing import Guard, sign_outgoing
from .streams import StreamNegotiation
from .telemetry import LinkVehicle, decode, tick_ns, vehicle_state
from .timesync import NO_TIMESYNC, Tick

OWN_SYSID = 250
OWN_COMPID = mavlink.MAV_COMP_ID_ONBOARD_COMPUTER
SYSTEM_TIME_HZ = 1.0


class PairLink(ModeChanges, Outgoing):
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
        # until the advisor's clock is known (a lockstep run's first tick) the tlog's records
        # wait here, then take that time: stamped 0 they put the log's start in 1970
        self.log_held: list[bytes] | None = None
        self.me = Identity(OWN_SYSID, OWN_COMPID)
        self.modes: dict[int, ModeRequest] = {}
        self.counts = {"malformed": 0, "foreign": 0, "received": 0, "sent": 0, "acks": 0}
        self.counts["log_errors"] = 0
        self.busy_s = 0.0  # time spent reading and decoding (not waiting)
        self.events: list[str] = []
        self.identities = Identities(self.counts, self.events)
        self.guard: Guard | None = None  # the signature check (``use_signing``)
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

    def use_signing(self, key: bytes, *, require: bool = False, link_id: int = 0) -> None:
        """Sign every packet sent with ``key`` and check every packet received against it
        (``link.signing.Guard``); rejections are counted in ``counts["rejected"]`` by reason.

        :param key: the 32-byte secret key.
        :param require: also reject unsigned MAVLink 2 and all MAVLink 1 frames.
        :param link_id: the link id written into this side's signatures.
        :raises SigningError: for a key that is not 32 bytes.
        """
        self.guard = Guard(key, require=require)
        sign_outgoing(self.me.mav, key, link_id)
        self.counts["rejected"] = self.guard.rejected  # the same dict: counted as it goes

    def set_kinds(self, kinds: dict[int, str]) -> None:
        """The configured airframe kind of each vehicle ("fixed_wing" or "multirotor"): what
        its state carries (roll, or yaw rate) follows it, never what a HEARTBEAT claims.

        :param kinds: system id → kind.
        """
        for sysid, kind in kinds.items():
            if sysid in self.vehicles:
                self.vehicles[sysid].kind = kind

    # --- reading -----------------------------------------------------------------------

    def _log(self, data: bytes) -> None:
        """Log one packet; a failed write is counted, said once, and ends the logging."""
        if self.tlog is None:
            return
        if self.log_held is not None:
            self.log_held.append(data)
            return
        try:
            self.tlog.write(self.clock(), data)
        except OSError as e:
            self.counts["log_errors"] += 1
            self.tlog = None
            self.events.append(
                f"tlog: cannot write ({e.strerror or e}); advising continues without it"
            )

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
            msgs, bad = receive(conn, self.guard, learn=False)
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
        addr = getattr(msg, "_src_addr", None)
        if not self.identities.admit(src, conn, addr, msg):
            return
        self.counts["received"] += 1
        now = self.clock()
        kind = msg.get_type()
        v.conn, v.addr = conn, addr
        v.counts[kind] = v.counts.get(kind, 0) + 1
        decode(v, msg, now)
        if v.events:  # the clock notes, once per onset (see link.telemetry)
            self.events.extend(v.events)
            v.events.clear()
        if kind == "HEARTBEAT" and v.last_heartbeat == now:
            self.request_streams(src)  # once per vehicle, at its autopilot's first HEARTBEAT
        if kind == "COMMAND_ACK":
            self.counts["acks"] += 1
            if msg.command == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL and msg.target_system in (
                0,
                OWN_SYSID,
            ):
                self.streams.on_ack(src, msg.result)
            elif msg.command == mavlink.MAV_CMD_DO_SET_MODE:
                self._mode_ack(src, msg.result)
        elif (ts1 := tick_ns(msg)) is not None:
            ticks.append(Tick(conn, ts1, addr))
        elif kind == "TIMESYNC":  # an answer: to one of our requests (``probe_round_trips``)?
            v.round_trips.answer(msg.ts1, now)
        buf = msg.get_msgbuf()
        if buf:  # logged after it was decoded: advising never waits on the log
            self._log(bytes(buf))

    def state(self, sysid: int) -> VehicleState | None:
        """The latest state of a vehicle, stamped with its own time on the advisor's clock.

        :param sysid: one of the two vehicles.
        :returns: the state (SI units), or None before its position and time are known.
        """
        return vehicle_state(self.vehicles[sysid], self.clock())

    # --- writing -----------------------------------------------------------------------

    def _send(self, msg, targets=None, *, gcs: bool = False) -> None:
        """``msg`` packed for each link it goes out on (each has its own sequence numbers):
        the (connection, address) ``targets``, or where the vehicles are (``_everywhere``),
        and the ground station's if ``gcs``."""
        targets = self._everywhere() if targets is None else list(targets)
        if gcs and self.gcs is not None:
            targets.append((self.gcs, None))
        for c, addr in targets:
            data = self.me.pack(msg, (id(c), addr) if addr is not None else c)
            if c is self.gcs:
                c.write(data)  # the ground station's output: its own peer(s)
            else:
                send_to(c, data, addr)
            self._log(data)
        self.counts["sent"] += 1

    def _everywhere(self) -> list:
        """Where the vehicles are: each listening connection's vehicle addresses (the ones
        their frames came from), and each connection that has a peer of its own (udpout, TCP).
        """
        out: list = []
        for c in self.conns:
            if getattr(c, "udp_server", False):
                for v in self.vehicles.values():
                    if v.conn is c and v.addr is not None and (c, v.addr) not in out:
                        out.append((c, v.addr))
            else:
                out.append((c, None))
        return out

    def _to(self, sysid: int, msg) -> None:
        """``msg`` to vehicle ``sysid`` alone: its connection and address (nowhere before it
        was heard)."""
        v = self.vehicles[sysid]
        if v.conn is not None:
            self._send(msg, [(v.conn, v.addr)])

    def probe_round_trips(self, now: float) -> None:
        """In real time: a TIMESYNC request to each vehicle heard, every ``PROBE_PERIOD_S``
        (``link.timesync``: the round trip bounds the age of receipt-timed states).

        :param now: the advisor's clock, s.
        """
        for sysid, v in self.vehicles.items():
            if v.conn is not None and (ts1 := v.round_trips.due(now)) is not None:
                self._to(sysid, mavlink.MAVLink_timesync_message(0, ts1))
            if v.round_trips.newly_silent(now):
                self.events.append(f"vehicle {sysid}: {NO_TIMESYNC}")

    def answer_tick(self, tick: Tick, now: float) -> None:
        """Answer a TIMESYNC request (releases the simulator's next step in lockstep).

        :param tick: the request.
        :param now: the advisor's clock, s (sent as tc1 in ns).
        """
        self._send(
            mavlink.MAVLink_timesync_message(max(1, round(now * 1e9)), tick.ts1),
            [(tick.conn, tick.addr)],
        )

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

    def hold_log(self) -> None:
        """Hold the tlog's records until ``release_log``: the advisor's clock is not known yet
        (a lockstep run before its first tick)."""
        if self.log_held is None:
            self.log_held = []

    def release_log(self) -> None:
        """The advisor's clock is known: the held records are written, stamped with it."""
        held, self.log_held = self.log_held, None
        for data in held or ():
            self._log(data)

    def close(self) -> None:
        """Close every connection (errors on closing are ignored)."""
        for c in [*self.conns, *([self.gcs] if self.gcs is not None else [])]:
            with contextlib.suppress(OSError):
                c.close()
