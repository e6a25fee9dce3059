"""One simulated vehicle as a MAVLink 2 system that behaves like ArduPilot (Plane or Copter).

Sockets are not here (``sim.server``): a ``SimVehicle`` takes decoded messages in and gives
packed bytes out, so it can be driven by real UDP, by a test, or by a lockstep clock.

Behaviour copied from ArduPilot (field notes):
- HEARTBEAT with the vehicle type, ``MAV_AUTOPILOT_ARDUPILOTMEGA`` and the custom mode;
  GLOBAL_POSITION_INT, ATTITUDE, VFR_HUD and SYS_STATUS at their stream intervals, which
  MAV_CMD_SET_MESSAGE_INTERVAL changes (-1 disables, 0 restores the default) by
  ``GCS_MAVLINK::set_message_interval``'s rule: the interval in whole ms (below 1 ms: 1, above
  60 s: 60 s), refused with MAV_RESULT_DENIED when shorter than 1.25 loop periods (faster than
  0.8 × SCHED_LOOP_RATE, ``loop_rate_hz``), saying so in a STATUSTEXT ("Requested rate for
  message ID 33 too fast. Increase SCHED_LOOP_RATE", severity INFO, in 50-character chunks as
  ArduPilot splits long texts); an unknown message id, a negative interval other than -1 or a
  non-zero param3 is DENIED too;
- MAV_CMD_REQUEST_MESSAGE for AUTOPILOT_VERSION and HOME_POSITION; SET_MODE and
  MAV_CMD_DO_SET_MODE with ArduPilot custom modes (Plane GUIDED 15, AUTO 10; Copter GUIDED 4,
  AUTO 3), acknowledged with COMMAND_ACK; unknown commands get MAV_RESULT_UNSUPPORTED;
- in GUIDED a fixed wing follows SET_ATTITUDE_TARGET's roll (clamped to its limit) when its
  type mask makes ArduPlane take the roll (``sim.targets.plane_attitude_axes``; a mask that
  also takes pitch or yaw is counted in ``counts["attitude_pitch_yaw"]``: ArduPlane would
  hold that pitch and yaw, the simulator holds its altitude anyway); a multirotor flies
  SET_POSITION_TARGET_LOCAL_NED's velocity and feed-forward acceleration
  (``sim.targets.copter_target``) and, apart from them, its yaw rate (``sim.dynamics``). A
  target not refreshed for 3 s (GUID_TIMEOUT) lapses (``sim.guided``): without one in force
  (lapsed, or none since entering GUIDED) a fixed wing loiters round the point where it
  entered GUIDED at its ``loiter_radius_m`` (WP_LOITER_RAD, sign = direction), banking
  within its limit; the multirotor's velocity target becomes zero, it decelerates and
  stops, and its yaw rate stops. A mode change to the mode already flown changes nothing
  (ArduPlane's ``set_mode`` returns early): the target and the entry point stay;
- AUTO flies the mission legs (steering to each waypoint in turn); other modes fly straight;
- HEARTBEAT, EXTENDED_SYS_STATE (landed state IN_AIR: they are flying) among the streams;
- TIMESYNC requests are answered; messages addressed to another system are ignored;
- a partner that does not comply (faults ``refuse_guided``, ``no_turn``, ``wrong_way``):
  ``sim.compliance``.

Simplifications, stated: a fixed wing's speed is constant, no altitude control (altitude
held), no wind; the GUIDED loiter is the simulator's own guidance law, not ArduPlane's L1
(``sim.guided`` states its model and simplifications).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field

from link.mavlink import Identity, mavlink
from link.modes import auto_mode, guided_mode

from .compliance import Compliance
from .dynamics import VehicleModel
from .frames import (
    ATTITUDE,
    EXTENDED_SYS_STATE,
    GLOBAL_POSITION_INT,
    HEARTBEAT,
    SYS_STATUS,
    SYSTEM_TIME,
    VFR_HUD,
)
from .guided import fly_guided
from .replies import autopilot_version, home_position
from .targets import STOP, CopterTarget, copter_target, plane_attitude_axes, quaternion_roll

LOOP_RATE_HZ = 50  # ArduPlane's default SCHED_LOOP_RATE
STEER_GAIN = 0.6  # 1/s: turn-rate command per radian of course error in AUTO
DEFAULT_INTERVALS_S = {  # ArduPilot-like default stream rates (low; clients ask for more)
    "HEARTBEAT": 1.0,
    "SYSTEM_TIME": 1.0,
    "GLOBAL_POSITION_INT": 1.0,
    "ATTITUDE": 1.0,
    "VFR_HUD": 0.5,
    "SYS_STATUS": 1.0,
    "EXTENDED_SYS_STATE": 1.0,  # in the EXTENDED_STATUS stream with SYS_STATUS
}
_MSG_IDS = {
    "GLOBAL_POSITION_INT": mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
    "ATTITUDE": mavlink.MAVLINK_MSG_ID_ATTITUDE,
    "VFR_HUD": mavlink.MAVLINK_MSG_ID_VFR_HUD,
    "SYS_STATUS": mavlink.MAVLINK_MSG_ID_SYS_STATUS,
    "HEARTBEAT": mavlink.MAVLINK_MSG_ID_HEARTBEAT,
    "SYSTEM_TIME": mavlink.MAVLINK_MSG_ID_SYSTEM_TIME,
    "EXTENDED_SYS_STATE": mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE,
}
_NAMES = {v: k for k, v in _MSG_IDS.items()}


@dataclass
class Waypoint:
    """A mission waypoint in the tangent plane (m north and east of the origin)."""

    north_m: float
    east_m: float


@dataclass
class SimVehicle:
    """A simulated ArduPilot vehicle around a ``VehicleModel`` (the truth)."""

    model: VehicleModel
    mission: list[Waypoint] = field(default_factory=list)
    mode: int = -1  # custom mode; -1 → AUTO of the vehicle's kind
    boot_time_s: float = 0.0  # on the simulator's clock
    epoch_s: float = 0.0  # unix time at simulator time 0 (SYSTEM_TIME maps boot time to it)
    gps_noise: object = None  # callable() -> (dn, de) metres, from faults
    last_noise: tuple[float, float] = (0.0, 0.0)  # the last draw (m): a repeat reuses it
    clock_error_s: float = 0.0  # SYSTEM_TIME's error (fault ``clock``), s
    armed: bool = True  # HEARTBEAT's MAV_MODE_FLAG_SAFETY_ARMED (fault ``disarmed``)
    answers_timesync: bool = True  # fault ``no_timesync``: False
    compliance: Compliance = field(default_factory=Compliance)  # refuse_guided, no_turn…
    intervals: dict[str, float] = field(default_factory=lambda: dict(DEFAULT_INTERVALS_S))
    loop_rate_hz: int = LOOP_RATE_HZ  # SCHED_LOOP_RATE: stream intervals are capped by it

    def __post_init__(self) -> None:
        self.sysid = self.model.sysid
        self.cruise_mps = self.model.speed_mps  # a multirotor's mission speed (WPNAV_SPEED)
        self.fixed_wing = self.model.spec.is_fixed_wing
        if self.mode < 0:
            self.mode = auto_mode(self.model.spec.kind)
        self.identity = Identity(self.sysid, 1)
        self._next_due = {k: 0.0 for k in self.intervals}
        self._target: tuple[float, float] | CopterTarget | None = None  # (roll, t) | copter
        self._entry: tuple[float, float] | None = None  # where it entered GUIDED (n, e m)
        self._wp = 0
        self.home = self.model.plane.from_ned([self.model.north_m, self.model.east_m, 0.0])
        self.counts = {"foreign": 0, "handled": 0, "attitude_pitch_yaw": 0}
        self._text_id = 0  # STATUSTEXT id of the last text sent in chunks

    # --- incoming ------------------------------------------------------------------------

    def addressed(self, msg) -> bool:
        """True if ``msg`` is for this vehicle (no target system, broadcast 0, or its id)."""
        target = getattr(msg, "target_system", None)
        return target is None or target in (0, self.sysid)

    def handle(self, msg, now_s: float) -> list[bytes]:
        """React to one decoded message; returns the packed replies.

        ``msg``: a decoded MAVLink message (pymavlink); messages addressed to another system
        are counted and ignored. ``now_s``: simulator time (s), stamping a GUIDED target and
        answering TIMESYNC (unix time ``epoch_s + now_s``). Returns the packed MAVLink 2
        replies (COMMAND_ACK and the requested messages), possibly none."""
        if not self.addressed(msg):
            self.counts["foreign"] += 1
            return []
        self.counts["handled"] += 1
        kind = msg.get_type()
        if kind == "COMMAND_LONG":
            return self._command(msg, now_s)
        if kind == "SET_MODE":  # ArduPilot acknowledges it as "command" SET_MODE (11)
            result = self._set_mode(int(msg.custom_mode))
            return [self._ack(mavlink.MAVLINK_MSG_ID_SET_MODE, result, msg)]
        if kind == "SET_ATTITUDE_TARGET" and self.fixed_wing and self.in_guided:
            roll, pitch, yaw = plane_attitude_axes(int(msg.type_mask))
            if pitch or yaw:  # ArduPlane would hold the pitch / yaw of the quaternion too
                self.counts["attitude_pitch_yaw"] += 1
            if roll:
                self._take((quaternion_roll(msg.q), now_s), now_s)
            return []
        if kind == "SET_POSITION_TARGET_LOCAL_NED" and not self.fixed_wing and self.in_guided:
            target = copter_target(msg, now_s)
            if target == STOP:
                target = CopterTarget(0.0, 0.0, 0.0, 0.0, 0.0, now_s)
            if target is not None:
                self._take(target, now_s)
            return []
        if kind == "TIMESYNC" and msg.tc1 == 0 and self.answers_timesync:
            t_ns = round((self.epoch_s + now_s) * 1e9)
            return [self.identity.pack(mavlink.MAVLink_timesync_message(t_ns, msg.ts1))]
        return []

    def _take(self, target, now_s: float) -> None:
        self._target = self.compliance.take(target, self.model, self._target is not None, now_s)

    def _set_mode(self, mode: int) -> int:
        """A mode change as ArduPilot makes it: none to the mode flown; entering a mode drops
        the GUIDED target (``Mode::enter``), entering GUIDED notes where (the loiter centre).
        Returns the MAV_RESULT (DENIED: refused by ``compliance``, the mode kept)."""
        if self.compliance.refuses(mode, guided_mode(self.model.spec.kind), self.mode):
            return mavlink.MAV_RESULT_DENIED
        if mode != self.mode:
            self.mode, self._target, self._entry = mode, None, None
            if self.in_guided:
                self._entry = (self.model.north_m, self.model.east_m)
        return mavlink.MAV_RESULT_ACCEPTED

    def _ack(self, command: int, result: int, msg) -> bytes:
        return self.identity.pack(
            mavlink.MAVLink_command_ack_message(
                command, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()
            )
        )

    def _command(self, msg, now_s: float) -> list[bytes]:
        c = int(msg.command)
        ok = mavlink.MAV_RESULT_ACCEPTED
        if c == mavlink.MAV_CMD_DO_SET_MODE:
            return [self._ack(c, self._set_mode(int(msg.param2)), msg)]
        if c == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL:
            return self._set_interval(msg, now_s)
        if c == mavlink.MAV_CMD_REQUEST_MESSAGE:
            mid = int(msg.param1)
            if mid == mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
                return [self._ack(c, ok, msg), self.identity.pack(autopilot_version(self.sysid))]
            if mid == mavlink.MAVLINK_MSG_ID_HOME_POSITION:
                return [self._ack(c, ok, msg), self.identity.pack(home_position(self.home))]
            name = _NAMES.get(mid)
            if name is not None:
                # a reply: the instant's GPS error, not a draw (the advisor's retries vary)
                return [self._ack(c, ok, msg), self._message(name, now_s, repeat=True)]
            return [self._ack(c, mavlink.MAV_RESULT_UNSUPPORTED, msg)]
        return [self._ack(c, mavlink.MAV_RESULT_UNSUPPORTED, msg)]

    def _set_interval(self, msg, now_s: float) -> list[bytes]:
        """MAV_CMD_SET_MESSAGE_INTERVAL as ``GCS_MAVLINK::set_message_interval`` decides it."""
        c, mid = mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, int(msg.param1)
        name, us = _NAMES.get(mid), int(msg.param2)
        if msg.param3 != 0 or name is None or (us < 0 and us != -1):
            return [self._ack(c, mavlink.MAV_RESULT_DENIED, msg)]
        if us == -1:
            ms = 0
        elif us == 0:
            ms = round(DEFAULT_INTERVALS_S[name] * 1000)
        else:
            ms = 1 if us < 1000 else min(us // 1000, 60_000)
        if ms != 0 and ms * 800 < 1_000_000 // self.loop_rate_hz:  # AP_Scheduler's period
            text = f"Requested rate for message ID {mid} too fast. Increase SCHED_LOOP_RATE"
            return [self._ack(c, mavlink.MAV_RESULT_DENIED, msg), *self.statustext(6, text)]
        self.intervals[name] = math.inf if ms == 0 else ms * 1e-3
        self._next_due[name] = now_s
        return [self._ack(c, mavlink.MAV_RESULT_ACCEPTED, msg)]

    def statustext(self, severity: int, text: str) -> list[bytes]:
        """STATUSTEXT packets of ``text`` at ``severity`` (MAV_SEVERITY), as ArduPilot sends
        it: one packet, or for a text over 50 characters 50-character chunks sharing a new
        non-zero ``id`` with ``chunk_seq`` 0, 1, … (the last one shorter than 50)."""
        raw = text.encode("ascii", "replace")
        if len(raw) <= 50:
            return [self.identity.pack(mavlink.MAVLink_statustext_message(severity, raw))]
        self._text_id = self._text_id % 65535 + 1
        out = []
        for i in range(len(raw) // 50 + 1):
            chunk = raw[50 * i : 50 * (i + 1)]
            msg = mavlink.MAVLink_statustext_message(severity, chunk, self._text_id, i)
            out.append(self.identity.pack(msg))
        return out

    # --- flying --------------------------------------------------------------------------

    @property
    def in_guided(self) -> bool:
        """True in the GUIDED mode of the vehicle's kind."""
        return self.mode == guided_mode(self.model.spec.kind)

    @property
    def in_auto(self) -> bool:
        """True in the AUTO mode of the vehicle's kind."""
        return self.mode == auto_mode(self.model.spec.kind)

    def control(self, now_s: float) -> None:
        """Set the model's control target from the mode (called before each physics step).

        ``now_s``: simulator time (s), against which a GUIDED target lapses (after
        ``sim.guided.GUIDED_TIMEOUT_S``) and a multirotor's velocity target is projected. In
        AUTO it steers to the current waypoint (turn rate ``STEER_GAIN`` per rad of course
        error, limited to the maximum turn rate; a multirotor's velocity at its starting
        speed turns at that rate, its nose with it); in GUIDED it flies the target in force,
        else loiters round the entry point or stops (``sim.guided.fly_guided``), straight on
        under ``no_turn`` (``sim.compliance``); other modes fly straight. Returns nothing."""
        m = self.model
        if self.in_guided:
            if self._entry is None:  # the mode was set directly, not by a message: from here
                self._entry = (m.north_m, m.east_m)
            if self.compliance.no_turn:
                return self.compliance.fly_straight(m)
            self._target = fly_guided(m, self._target, self._entry, now_s)
            return
        self._entry = None
        if self.in_auto and self._wp < len(self.mission):
            wp = self.mission[self._wp]
            dn, de = wp.north_m - m.north_m, wp.east_m - m.east_m
            if math.hypot(dn, de) < max(3.0 * m.speed_mps, 30.0):
                self._wp += 1
                return self.control(now_s)
            err = (math.atan2(de, dn) - m.course + math.pi) % (2 * math.pi) - math.pi
            max_rate = m.spec.max_turn_rate(max(m.speed_mps, 0.1))
            rate = max(-max_rate, min(max_rate, STEER_GAIN * err))
            m.command(m.spec.control_of(rate, m.speed_mps))
            if not self.fixed_wing:  # its velocity turns at the rate, the nose with it
                v, c = self.cruise_mps, m.course
                m.command_velocity(
                    (v * math.cos(c), v * math.sin(c)),
                    (-v * rate * math.sin(c), v * rate * math.cos(c)),
                )
            return
        m.command(0.0)
        if not self.fixed_wing:
            m.command_velocity(None)  # straight on at the velocity it has

    # --- outgoing ------------------------------------------------------------------------

    def boot_ms(self, now_s: float) -> int:
        """Time since boot (ms, wrapping at 2^32) at simulator time ``now_s`` (s)."""
        return round((now_s - self.boot_time_s) * 1000.0) & 0xFFFFFFFF

    def due(self, now_s: float) -> Iterable[tuple[str, bytes]]:
        """Telemetry messages due at ``now_s`` (stream scheduling), made one at a time as the
        caller takes them."""
        soon = now_s + 1e-9
        next_due = self._next_due
        for name, interval in self.intervals.items():
            if not math.isfinite(interval):
                continue
            if soon >= next_due[name]:
                nxt = next_due[name] + interval
                next_due[name] = nxt if nxt > now_s else now_s + interval
                yield name, self._message(name, now_s)

    def _position(self, repeat: bool = False):
        m = self.model
        n, e = m.north_m, m.east_m
        if self.gps_noise is not None:
            if not repeat:
                self.last_noise = self.gps_noise()
            dn, de = self.last_noise
            n, e = n + dn, e + de
        lat, lon, _ = m.plane.from_ned([n, e, -m.alt_m])
        return lat, lon

    def _message(self, name: str, now_s: float, repeat: bool = False) -> bytes:
        """Telemetry message ``name`` at ``now_s`` (s, simulator time), packed; ``repeat``: the
        same instant sent again while lockstep waits, or a reply to a request (its GPS error
        the last one drawn, not a new draw: how many repeats and requests there are depends on
        the machine's load, and a draw would shift every later one of the seeded generator)."""
        m = self.model
        ident = self.identity
        if name == "GLOBAL_POSITION_INT":
            lat, lon = self._position(repeat)
            vn, ve = m.velocity()
            return GLOBAL_POSITION_INT.pack(
                ident,
                self.boot_ms(now_s),
                round(math.degrees(lat) * 1e7),
                round(math.degrees(lon) * 1e7),
                round(m.alt_m * 1000),
                round((m.alt_m - self.home[2]) * 1000),
                round(vn * 100),
                round(ve * 100),
                round(-m.climb_mps * 100),
                round(math.degrees(m.heading) * 100) % 36000,
            )
        if name == "ATTITUDE":
            roll = m.control if self.fixed_wing else 0.0
            yaw = (m.heading + math.pi) % (2 * math.pi) - math.pi
            return ATTITUDE.pack(ident, self.boot_ms(now_s), roll, 0.0, yaw, 0.0, 0.0, m.turn_rate)
        if name == "HEARTBEAT":
            kind = mavlink.MAV_TYPE_FIXED_WING if self.fixed_wing else mavlink.MAV_TYPE_QUADROTOR
            return HEARTBEAT.pack(
                ident,
                kind,
                mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
                217 if self.armed else 217 & ~mavlink.MAV_MODE_FLAG_SAFETY_ARMED,
                self.mode,
                mavlink.MAV_STATE_ACTIVE,
                3,
            )
        if name == "VFR_HUD":
            return VFR_HUD.pack(
                ident,
                m.speed_mps,
                m.speed_mps,
                round(math.degrees(m.heading)) % 360,
                50,
                m.alt_m,
                m.climb_mps,
            )
        if name == "SYSTEM_TIME":
            return SYSTEM_TIME.pack(
                ident,
                round((self.epoch_s + now_s + self.clock_error_s) * 1e6),
                self.boot_ms(now_s),
            )
        if name == "EXTENDED_SYS_STATE":  # ArduPilot's GCS_MAVLINK::send_extended_sys_state
            return EXTENDED_SYS_STATE.pack(
                ident, mavlink.MAV_VTOL_STATE_UNDEFINED, mavlink.MAV_LANDED_STATE_IN_AIR
            )
        if name == "SYS_STATUS":
            sensors = 0b1111111
            return SYS_STATUS.pack(
                ident, sensors, sensors, sensors, 200, 16_200, 1500, 80, 0, 0, 0, 0, 0, 0
            )
        raise KeyError(name)
