"""Decoding two vehicles' telemetry into typed states: shared by the live link and replay.

GLOBAL_POSITION_INT (degE7, mm, cm/s, cdeg), ATTITUDE (rad) and SYSTEM_TIME become SI-unit
``VehicleState`` with the vehicle's own timestamp (time_boot_ms) mapped onto the advisor's clock.

Time: the mapping is *advisor time = boot time + offset*. The receipt offset is the minimum of
receipt − boot time over the last ``RECEIPT_WINDOW_S`` of receipts (the least-delayed message),
restarted when the vehicle's boot time goes backwards (a reboot), so a clock that jumps
re-anchors instead of poisoning the mapping. SYSTEM_TIME (unix time against time_boot_ms) is
used only while it agrees with the receipt offset: at most ``CLOCK_LAG_TOL_S`` behind it (link
latency looks the same) and ``CLOCK_LEAD_TOL_S`` ahead (a lockstep tick). A vehicle clock that
lags or leads more (ArduPlane SITL ran ~3 s behind its host; MAVProxy's logs are ~1e5 s off)
is not believed: its states are timed by their receipt, so they are neither stale on arrival
nor stamped in the future. Until the receipts span ``CLOCK_JUDGE_S`` (the first 0.1 s, or
after a reboot or the host's clock going back) SYSTEM_TIME is used if sent, not yet judged: a
lockstep run's first tick comes with the telemetry received before it.
``LinkVehicle.clock_source`` says which is used and ``clock_offset_error_s`` by how much
SYSTEM_TIME disagrees.

Physics: a message is dropped, counted in ``LinkVehicle.implausible`` and said once per onset in
``events``, when its time_boot_ms runs more than ``CLOCK_JUMP_S`` ahead of the vehicle's last
one plus the receipt time since (a boot clock only runs forward at the host's rate; a forged
0xFFFFFFFF made every true state after it look a day old, so stale), or when its position is
further from the last one than the vehicle could have flown (``position_jump_m``: the larger of
the two reported ground speeds, times ``SPEED_SLACK``, plus ``GLITCH_M``). A jump that lasts —
``ACCEPT_AFTER_S`` of boot time of messages consistent with each other (an EKF reset, a GPS
glitch corrected) — is accepted then, with an event: the vehicle is never locked out for good
(it would go stale, which the advisor treats as a loss of the link, never as clear).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

from advisor.physical.encounter import VehicleState

from .mavlink import mavlink
from .timesync import RoundTrips

#: The receipt offset is the minimum of receipt − boot time over this much receipt time, s.
RECEIPT_WINDOW_S = 5.0
#: SYSTEM_TIME may put a message this much earlier than the receipt offset (latency), s.
CLOCK_LAG_TOL_S = 0.5
#: ... and this much later (lockstep stamps a message with the previous tick, 0.1 s), s.
CLOCK_LEAD_TOL_S = 0.15
#: SYSTEM_TIME is judged once the receipts span this long (before: used if sent), s: a
#: lockstep run stamps what arrives before its first tick all alike (no clock yet).
CLOCK_JUDGE_S = 0.1
#: A boot time this much below the last one is a reboot: the receipt offset restarts, s.
REBOOT_BACKSTEP_S = 1.0
#: A boot time this much ahead of the last one plus the receipt time since is impossible, s.
CLOCK_JUMP_S = 5.0
#: A position may move at most this many times the faster reported ground speed...
SPEED_SLACK = 2.0
#: ...plus this much (m): GPS noise and a glitch or two of a real receiver.
GLITCH_M = 50.0
#: A reported ground speed counts for at most this (m/s): a forged one cannot excuse a jump.
MAX_GROUND_SPEED_MPS = 400.0
#: Implausible messages consistent among themselves for this long (s, boot time) are accepted.
ACCEPT_AFTER_S = 1.0


@dataclass
class LinkVehicle:
    """What the link knows of one vehicle (system id ``sysid``), updated by ``decode``.

    Times are on the advisor's clock in seconds; ``gpi`` is (boot s, lat deg, lon deg, alt m,
    vn, ve, vd m/s, heading cdeg) and ``att`` (boot s, roll rad, yaw rate rad/s). ``fixed_wing``
    is None until a HEARTBEAT from the vehicle's autopilot arrives; ``kind``, the configured
    airframe's ("fixed_wing" or "multirotor"), overrides it where given. ``no_fix``: positions not
    taken as positions — at exactly (0, 0), or within ``NULL_ISLAND_DEG`` of it before the
    vehicle's first 3D GPS fix (``gps_fixed``, from GPS_RAW_INT): ArduPilot without an EKF
    origin reports its dead reckoning from (0, 0) (0.0003°, -0.00006° on SITL), and two such
    vehicles looked 50 m apart, in conflict, 15 000 km from where they stood.
    """

    sysid: int
    conn: object = None  # the connection it was last heard on
    addr: tuple | None = None  # the address it was last heard from (None on TCP)
    kind: str | None = None  # the configured airframe kind, when the link was told it
    fixed_wing: bool | None = None
    custom_mode: int | None = None
    armed: bool | None = None  # HEARTBEAT's MAV_MODE_FLAG_SAFETY_ARMED; None before one
    landed: bool | None = None  # EXTENDED_SYS_STATE on the ground; None when not sent
    last_heartbeat: float = -math.inf
    boot_offset: float | None = None  # SYSTEM_TIME's unix time - boot time, s
    receipts: deque = field(default_factory=deque)  # (receipt s, receipt - boot s), min first
    last_boot_s: float = -math.inf
    last_receipt_s: float = -math.inf
    first_receipt_s: float = -math.inf  # when the receipt window (re)started, s
    clock_disagrees: bool = False  # SYSTEM_TIME judged and found to disagree
    clock_judged: bool = False  # the receipts span CLOCK_JUDGE_S: SYSTEM_TIME can be judged
    clock_source: str = "none"  # "system_time", "receipt" or "none" (no mapping yet)
    clock_offset_error_s: float | None = None  # SYSTEM_TIME offset - receipt offset, s
    events: list[str] = field(default_factory=list)  # clock notes, once per onset
    gpi: tuple | None = None
    att: tuple | None = None
    counts: dict[str, int] = field(default_factory=dict)
    gpi_receipts: deque = field(default_factory=lambda: deque(maxlen=200))
    no_fix: int = 0
    gps_fixed: bool = False
    implausible: dict[str, int] = field(default_factory=dict)  # dropped, by reason
    jumped: tuple | None = None  # the first of a run of implausible messages: (kind, boot s, ...)
    jump_onset: bool = False  # an implausible run is under way (said once)
    round_trips: RoundTrips = field(default_factory=RoundTrips)  # TIMESYNC's (real time)

    @property
    def recv_offset(self) -> float | None:
        """The receipt offset (s): the windowed minimum of receipt − boot time, or None."""
        return self.receipts[0][1] if self.receipts else None

    def offset(self) -> float | None:
        """Advisor time − boot time (s) now: SYSTEM_TIME's while it agrees with the receipts,
        else the receipts'; None before any receipt."""
        return self.boot_offset if self.clock_source == "system_time" else self.recv_offset

    def to_clock(self, boot_s: float) -> float | None:
        """The advisor's time (s) of a vehicle boot time ``boot_s`` (s); None before a mapping."""
        off = self.offset()
        return None if off is None else boot_s + off

    def note_receipt(self, boot_s: float, now: float) -> None:
        """Add one timestamped message's receipt to the receipt offset's window.

        :param boot_s: the message's time_boot_ms, s.
        :param now: the advisor's clock at receipt, s.
        """
        q = self.receipts
        if boot_s < self.last_boot_s - REBOOT_BACKSTEP_S:  # a reboot: a new vehicle clock
            q.clear()
            self.boot_offset = None
            self.clock_judged = False
        elif q and now < self.last_receipt_s - REBOOT_BACKSTEP_S:  # the host's clock went back
            q.clear()
        self.last_boot_s, self.last_receipt_s = boot_s, now
        if not q:
            self.first_receipt_s = now
        off = now - boot_s
        while q and q[-1][1] >= off:
            q.pop()
        q.append((now, off))
        while q[0][0] < now - RECEIPT_WINDOW_S:
            q.popleft()
        if now - self.first_receipt_s >= CLOCK_JUDGE_S:
            self.clock_judged = True

    def choose_clock(self) -> None:
        """Trust SYSTEM_TIME only while it agrees with the receipts (before they span
        ``CLOCK_JUDGE_S`` it is not yet judged); note each onset of a disagreement once."""
        recv = self.recv_offset
        if recv is None:
            return
        if self.boot_offset is None:
            self.clock_offset_error_s = None
            self.clock_source = "receipt"
            return
        err = self.boot_offset - recv
        self.clock_offset_error_s = err
        if not self.clock_judged:
            self.clock_source = "system_time"  # too few receipts to judge it yet
            return
        agree = -CLOCK_LAG_TOL_S <= err <= CLOCK_LEAD_TOL_S
        if not agree and not self.clock_disagrees:
            side = "behind" if err < 0 else "ahead of"
            self.events.append(
                f"vehicle {self.sysid}: its clock is {abs(err):.1f} s {side} the host's;"
                " using receive time"
            )
        self.clock_disagrees = not agree
        self.clock_source = "system_time" if agree else "receipt"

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


#: Positions this close to (0, 0) (degrees) before a 3D fix are ArduPilot's origin-less dead
#: reckoning, not positions (1.1 km at the equator).
NULL_ISLAND_DEG = 0.01


def _near_null_island(msg) -> bool:
    return abs(msg.lat) < NULL_ISLAND_DEG * 1e7 and abs(msg.lon) < NULL_ISLAND_DEG * 1e7


def position_jump_m(a: tuple, b: tuple) -> tuple[float, float]:
    """How far (m) the position of ``b`` is from that of ``a`` and how far it could be at most.

    :param a: a ``LinkVehicle.gpi`` tuple (boot s, lat deg, lon deg, alt m, vn, ve, vd m/s, hdg).
    :param b: a later one.
    :returns: (horizontal distance m, the most a vehicle at the larger of the two reported
        ground speeds, at most ``MAX_GROUND_SPEED_MPS``, could fly in the boot time between
        them, m: ``SPEED_SLACK`` times that, plus ``GLITCH_M``).
    """
    lat = math.radians(0.5 * (a[1] + b[1]))
    dn = math.radians(b[1] - a[1]) * 6_371_000.0
    de = math.radians(b[2] - a[2]) * 6_371_000.0 * math.cos(lat)
    speed = min(max(math.hypot(a[4], a[5]), math.hypot(b[4], b[5])), MAX_GROUND_SPEED_MPS)
    return math.hypot(dn, de), SPEED_SLACK * speed * abs(b[0] - a[0]) + GLITCH_M


def _implausible(v: LinkVehicle, reason: str, words: str, candidate: tuple) -> bool:
    """Note one implausible message (``reason`` counted, ``words`` said at the onset); True to
    drop it, False once a run of them consistent with ``candidate`` (its kind and boot time
    first) has lasted ``ACCEPT_AFTER_S``: then it is taken, and said."""
    first = v.jumped
    if first is None or first[0] != candidate[0] or candidate[1] < first[1]:
        v.jumped = first = candidate
    if candidate[1] - first[1] >= ACCEPT_AFTER_S:
        v.jumped, v.jump_onset = None, False
        v.events.append(f"vehicle {v.sysid}: {words} for {ACCEPT_AFTER_S:.0f} s: accepted")
        return False
    v.implausible[reason] = v.implausible.get(reason, 0) + 1
    if not v.jump_onset:
        v.jump_onset = True
        v.events.append(f"vehicle {v.sysid}: {words}: ignored")
    return True


def _run_ends(v: LinkVehicle, kind: str) -> None:
    """A plausible message of ``kind`` ("clock", "position"): a run of implausible ones ends."""
    if v.jumped is not None and v.jumped[0] == kind:
        v.jumped, v.jump_onset = None, False


def _clock_jumped(v: LinkVehicle, boot_s: float, now: float) -> bool:
    """True (and noted) when ``boot_s`` (s) cannot follow the vehicle's last boot time."""
    if not math.isfinite(v.last_boot_s):
        return False
    ahead = (boot_s - v.last_boot_s) - (now - v.last_receipt_s)
    if ahead <= CLOCK_JUMP_S:
        _run_ends(v, "clock")
        return False
    # a run of jumped stamps is "consistent" when it keeps its own offset: track it in receipt s
    words = f"time_boot_ms jumped {ahead:.0f} s ahead of its clock"
    return _implausible(v, "clock_jump", words, ("clock", now))


def decode(v: LinkVehicle, msg, now: float) -> None:
    """Update ``v`` from one of its messages.

    :param v: the vehicle the message came from.
    :param msg: a decoded pymavlink message (HEARTBEAT, EXTENDED_SYS_STATE, SYSTEM_TIME,
        GPS_RAW_INT, GLOBAL_POSITION_INT and ATTITUDE are used, anything else is ignored).
        One that physics forbids is dropped (module docstring).
    :param now: the advisor's clock at receipt, s.
    """
    kind = msg.get_type()
    if kind in ("SYSTEM_TIME", "GLOBAL_POSITION_INT", "ATTITUDE") and _clock_jumped(
        v, msg.time_boot_ms * 1e-3, now
    ):
        return
    if kind == "HEARTBEAT":
        if msg.autopilot == mavlink.MAV_AUTOPILOT_INVALID:
            return  # a GCS or companion sharing the id: not the vehicle
        v.fixed_wing = msg.type == mavlink.MAV_TYPE_FIXED_WING
        v.custom_mode = int(msg.custom_mode)
        v.armed = bool(msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
        v.last_heartbeat = now
    elif kind == "EXTENDED_SYS_STATE":
        if msg.landed_state != mavlink.MAV_LANDED_STATE_UNDEFINED:
            v.landed = msg.landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND
    elif kind == "SYSTEM_TIME":
        v.note_receipt(msg.time_boot_ms * 1e-3, now)
        v.boot_offset = None
        if msg.time_unix_usec > 0:  # 0 until the vehicle knows the time (GPS)
            # in whole µs first: the same clock gives the same offset from every message
            v.boot_offset = (msg.time_unix_usec - msg.time_boot_ms * 1000) * 1e-6
        v.choose_clock()
    elif kind == "GPS_RAW_INT" and msg.fix_type >= mavlink.GPS_FIX_TYPE_3D_FIX:
        v.gps_fixed = True
    elif kind == "GLOBAL_POSITION_INT":
        _position(v, msg, now)
    elif kind == "ATTITUDE":
        v.att = (msg.time_boot_ms * 1e-3, float(msg.roll), float(msg.yawspeed))
        v.note_receipt(v.att[0], now)
        v.choose_clock()


def _position(v: LinkVehicle, msg, now: float) -> None:
    """A GLOBAL_POSITION_INT into ``v`` (``decode``): its receipt noted; the position taken
    unless it is no fix yet (``NULL_ISLAND_DEG``) or further than physics allows."""
    t_boot = msg.time_boot_ms * 1e-3
    v.note_receipt(t_boot, now)
    v.choose_clock()
    if (msg.lat == 0 and msg.lon == 0) or (not v.gps_fixed and _near_null_island(msg)):
        v.no_fix += 1
        return
    gpi = (
        t_boot,
        msg.lat * 1e-7,
        msg.lon * 1e-7,
        msg.alt * 1e-3,
        msg.vx * 0.01,
        msg.vy * 0.01,
        msg.vz * 0.01,
        msg.hdg,
    )
    if v.gpi is not None and t_boot >= v.gpi[0]:
        moved, most = position_jump_m(v.gpi, gpi)
        if moved > most:
            ref = v.jumped if v.jumped is not None and v.jumped[0] == "position" else None
            if ref is not None:
                off, most_off = position_jump_m(ref[2], gpi)
                if off > most_off:
                    v.jumped = None  # not even consistent with the run: a new one
            words = f"position jumped {moved:.0f} m in {t_boot - v.gpi[0]:.2f} s"
            if _implausible(v, "position_jump", words, ("position", t_boot, gpi)):
                return
        else:
            _run_ends(v, "position")
    v.gpi = gpi
    v.gpi_receipts.append(now)


def vehicle_report(v: LinkVehicle, withheld: int) -> dict:
    """What a run's summary says of vehicle ``v`` (``link.vehicles`` of ``run --json``):
    messages, mode, which clock timed it and by how much SYSTEM_TIME disagreed, the latest
    TIMESYNC round trip (s; None when it never answered one, or in lockstep), commands
    ``withheld`` from it, messages dropped as implausible.

    :param v: the vehicle.
    :param withheld: how many commands to it were withheld.
    """
    return {
        "messages": sum(v.counts.values()),
        "mode": v.custom_mode,
        "clock": v.clock_source,
        "clock_offset_error_s": v.clock_offset_error_s,
        "round_trip_s": v.round_trips.last_s,
        "withheld_commands": withheld,
        "implausible": dict(v.implausible),
    }


def vehicle_state(v: LinkVehicle, now: float | None = None) -> VehicleState | None:
    """The latest state of ``v`` in SI units, stamped with its own time on the advisor's clock;
    timed by its receipt, it is stamped older by the least recent round trip to the vehicle
    (``link.timesync``: its delay on the way is at most that), so that it is never younger
    than it is; asked for one and not answered yet, its age is unknown (``age_known``).

    :param v: the vehicle.
    :param now: the advisor's clock, s (for the round trips' window; None: no round trips).
    :returns: the state, or None before a position and a time mapping exist.
    """
    if v.gpi is None:
        return None
    t_boot, lat, lon, alt, vn, ve, vd, hdg = v.gpi
    t = v.to_clock(t_boot)
    if t is None:
        return None
    age_known = True
    if v.clock_source == "receipt" and now is not None:
        t -= v.round_trips.bound_s(now) or 0.0
        age_known = not v.round_trips.unmeasured
    fixed_wing = v.fixed_wing if v.kind is None else v.kind == "fixed_wing"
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
        roll_rad=roll if fixed_wing else None,
        yaw_rate_rps=yaw_rate if fixed_wing is False else None,
        age_known=age_known,
    )
