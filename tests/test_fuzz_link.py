"""Fuzzing the MAVLink input path: ``link.mavlink.receive`` frames each datagram (the parser
reset at its boundary), ``link.telemetry.decode`` updates the vehicles, ``vehicle_state`` and
the ``Advisor`` answer, as ``PairLink.poll`` does it.

Seeded; 10⁵ datagrams in the default suite (a bounded time), 10⁶ behind ``slow``. The
datagrams are real frames of vehicles 1 and 2 (GLOBAL_POSITION_INT, ATTITUDE, HEARTBEAT,
SYSTEM_TIME, COMMAND_ACK, TIMESYNC; MAVLink 2 and 1) damaged by bit flips, truncations,
splices, length lies, MAVLink 1/2 magic swaps, garbage and concatenations. An oracle
independent of the parser (its own CRC-16/MCRF4XX over every candidate frame, with the
message's CRC_EXTRA) says which datagrams hold a frame that passes its CRC:

- the *invalid half* (no frame passing its CRC, other than the good pair's own frames) must
  change nothing: no message comes out but the good frames, every good frame sent right after
  a damaged datagram still comes through (frames of a message id the dialect does not know
  come out unchecked as ``UNKNOWN_<id>``, pymavlink's way, and are ignored), and the
  advisory of the good pair (``resolution``, its strategy, its commands) is the same at
  every checkpoint;
- the *valid half* (frames with a correct CRC and fuzzed fields: extreme integers, NaN and
  infinite floats, clocks at 0xFFFFFFFF) may change the state, as any legitimate frame does:
  nothing escapes as an exception, and states that are not physically plausible are refused
  by the advisor (an error, no command), never advised on.

The bulk goes through the parser in-process (each datagram handed to ``receive`` as the
socket would hand it); a sample goes over a real UDP socket to an ``open_endpoint``.
"""

from __future__ import annotations

import math
import random
import socket
import struct
import time
from collections import deque
from types import SimpleNamespace

import pytest

from advisor.physical.advisory import Advisor, AlertState
from link.mavlink import Identity, mavlink, open_endpoint, receive
from link.telemetry import LinkVehicle, decode, vehicle_state

import scene

CONFIG = scene.config()
NOW = 100.0  # the advisor's clock at every receipt, s (the states never go stale)
BOOT_MS = 50_000  # the vehicles' time_boot_ms in the good frames

# --- an oracle of its own: CRC-16/MCRF4XX (X.25), as MAVLink's checksum.h -----------------


def _crc_table() -> list[int]:
    table = []
    for b in range(256):
        c = b
        for _ in range(8):
            c = (c >> 1) ^ 0x8408 if c & 1 else c >> 1
        table.append(c)
    return table


_T = _crc_table()
_CRC_EXTRA = {msgid: cls.crc_extra for msgid, cls in mavlink.mavlink_map.items()}


def _crc(data: bytes, extra: int) -> int:
    c = 0xFFFF
    for b in data:
        c = (c >> 8) ^ _T[(c ^ b) & 0xFF]
    return (c >> 8) ^ _T[(c ^ extra) & 0xFF]


def valid_frames(d: bytes) -> list[bytes]:
    """Every frame in the datagram ``d`` whose CRC is right (at any offset)."""
    out = []
    for i, b in enumerate(d):
        if b == 0xFE and i + 8 <= len(d):
            n, msgid, body = d[i + 1], d[i + 5], 6
        elif b == 0xFD and i + 12 <= len(d):
            if d[i + 2] & ~0x01:
                continue
            n, msgid, body = d[i + 1], d[i + 7] | d[i + 8] << 8 | d[i + 9] << 16, 10
        else:
            continue
        end = i + body + n
        sig = 13 if b == 0xFD and d[i + 2] & 0x01 else 0
        if end + 2 + sig > len(d) or msgid not in _CRC_EXTRA:
            continue
        if _crc(d[i + 1 : end], _CRC_EXTRA[msgid]) == d[end] | d[end + 1] << 8:
            out.append(bytes(d[i : end + 2 + sig]))
    return out


# --- the good pair --------------------------------------------------------------------------


def _good_messages(sysid: int, north: float, east: float, course_deg: float, speed: float):
    st = scene.vehicle(CONFIG, sysid, north, east, course_deg, speed).state(0.0)
    hdg = round(math.degrees(math.atan2(st.ve_mps, st.vn_mps)) % 360 * 100)
    return [
        mavlink.MAVLink_heartbeat_message(
            mavlink.MAV_TYPE_FIXED_WING, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, 129, 15, 4, 3
        ),
        mavlink.MAVLink_system_time_message(0, BOOT_MS),
        mavlink.MAVLink_global_position_int_message(
            BOOT_MS,
            round(math.degrees(st.lat_rad) * 1e7),
            round(math.degrees(st.lon_rad) * 1e7),
            round(st.alt_m * 1000),
            round(st.alt_m * 1000),
            round(st.vn_mps * 100),
            round(st.ve_mps * 100),
            round(st.vd_mps * 100),
            hdg,
        ),
        mavlink.MAVLink_attitude_message(BOOT_MS, 0.0, 0.0, math.radians(course_deg), 0, 0, 0),
        mavlink.MAVLink_command_ack_message(mavlink.MAV_CMD_DO_SET_MODE, 0, 0, 0, 250, 0),
        mavlink.MAVLink_timesync_message(0, 123456789),
    ]


#: The pair of the test: head on, 150 m apart, 15 m offset (the advisor says ``resolution``).
PAIR = {1: (0.0, 0.0, 0.0, 17.0), 2: (150.0, 15.0, 180.0, 16.0)}


def _identities():
    return {s: Identity(s, 1) for s in PAIR}


def good_frames() -> list[bytes]:
    """The good pair's frames, MAVLink 2 (the state's messages, sent again and again)."""
    ids = _identities()
    return [ids[s].pack(m) for s in PAIR for m in _good_messages(s, *PAIR[s])]


def templates() -> list[bytes]:
    """Frames to damage: the good ones in MAVLink 2 and 1 (every message type, both)."""
    out = []
    for s in PAIR:
        mav = mavlink.MAVLink(None, srcSystem=s, srcComponent=1)
        for m in _good_messages(s, *PAIR[s]):
            out.append(m.pack(mav))
            out.append(m.pack(mav, force_mavlink1=True))
    return out


# --- the path under test ---------------------------------------------------------------------


class Datagrams:
    """What ``receive`` reads: a UDP connection's ``recv`` and parser, over a queue of
    datagrams instead of a socket (the bulk; the socket itself is exercised below)."""

    def __init__(self):
        self.queue: deque[bytes] = deque()
        self.port = SimpleNamespace(type=socket.SOCK_DGRAM, recvfrom=self.recvfrom)
        self.mav = mavlink.MAVLink(None)
        self.mav.robust_parsing = True  # as open_endpoint sets it

    def recv(self, n: int = 65535) -> bytes:
        return self.queue.popleft() if self.queue else b""

    def recvfrom(self, n: int = 65535) -> tuple[bytes, tuple[str, int]]:
        return self.recv(n), ("127.0.0.1", 14550)


class Path:
    """``receive`` → ``decode`` for vehicles 1 and 2 (others ignored, as PairLink does)."""

    def __init__(self):
        self.conn = Datagrams()
        self.vehicles = {s: LinkVehicle(s) for s in PAIR}
        self.got: list[bytes] = []
        self.malformed = 0

    def feed(self, datagram: bytes) -> list:
        self.conn.queue.append(datagram)
        msgs, bad = receive(self.conn)
        self.malformed += bad
        for m in msgs:
            self.got.append(bytes(m.get_msgbuf()))
            v = self.vehicles.get(m.get_srcSystem())
            if v is not None:
                decode(v, m, NOW)
        return msgs

    def advisory(self):
        states = [vehicle_state(self.vehicles[s]) for s in PAIR]
        if any(st is None for st in states):
            return None, states
        return Advisor(CONFIG).update(states, NOW), states


def _key(adv) -> tuple:
    return (
        adv.state,
        adv.strategy,
        tuple(sorted((k, c.kind, round(c.value, 9)) for k, c in adv.commands.items())),
        None if adv.predicted_miss_m is None else round(adv.predicted_miss_m, 6),
        adv.error,
    )


def _primed() -> tuple[Path, tuple]:
    p = Path()
    for f in good_frames():
        p.feed(f)
    adv, _ = p.advisory()
    assert adv is not None and adv.state is AlertState.RESOLUTION and adv.commands, adv
    return p, _key(adv)


def _unknown(m) -> bool:
    """A frame of a message id this dialect does not know: pymavlink hands it up unchecked
    (no CRC_EXTRA to check it with) as ``UNKNOWN_<id>``; ``decode`` ignores it."""
    return m.get_type().startswith("UNKNOWN_")


# --- damage ---------------------------------------------------------------------------------


def damaged(r: random.Random, tpl: list[bytes]) -> bytes:
    """One damaged datagram from the templates ``tpl``."""
    a = bytearray(r.choice(tpl))
    kind = r.randrange(8)
    if kind == 0:  # bit flips
        for _ in range(r.randint(1, 8)):
            i = r.randrange(len(a))
            a[i] ^= 1 << r.randrange(8)
    elif kind == 1:  # truncation
        a = a[: r.randrange(1, len(a))]
    elif kind == 2:  # splice of two frames
        b = r.choice(tpl)
        a = a[: r.randrange(1, len(a))] + b[r.randrange(1, len(b)) :]
    elif kind == 3:  # the length byte lies
        a[1] = (a[1] + r.randint(1, 255)) % 256
    elif kind == 4:  # MAVLink 1 read as 2 and back
        a[0] = 0xFE if a[0] == 0xFD else 0xFD
    elif kind == 5:  # garbage, with magic bytes in it
        a = bytearray(r.randbytes(r.randint(1, 300)))
        for _ in range(r.randint(0, 4)):
            a[r.randrange(len(a))] = r.choice((0xFD, 0xFE))
    elif kind == 6:  # a damaged frame, then the header of another (cut off)
        a[r.randrange(len(a))] ^= 0xFF
        a += r.choice(tpl)[: r.randint(1, 12)]
    else:  # the signed flag set on an unsigned frame, or an unknown incompat flag
        if a[0] == 0xFD:
            a[2] |= r.choice((0x01, 0x02, 0x80))
        else:
            a[5] = r.randrange(256)
    return bytes(a)


def _field_value(r: random.Random, fmt: str):
    if fmt in "fd":
        if r.random() < 0.7:
            return r.uniform(-3.0, 3.0)
        return r.choice((math.nan, math.inf, -math.inf, 1e38, -1e38, 0.0, 1e-39))
    if fmt == "c":
        return r.randbytes(1)
    size = struct.calcsize(fmt)
    lo, hi = (
        (0, 256**size - 1)
        if fmt.isupper() or fmt == "B"
        else (-(256**size) // 2, 256**size // 2 - 1)
    )
    return r.choice((lo, hi, 0, r.randint(lo, hi)))


#: The message types fuzzed with valid CRCs.
FUZZED = [
    mavlink.MAVLink_global_position_int_message,
    mavlink.MAVLink_attitude_message,
    mavlink.MAVLink_heartbeat_message,
    mavlink.MAVLink_system_time_message,
    mavlink.MAVLink_command_ack_message,
    mavlink.MAVLink_timesync_message,
    mavlink.MAVLink_gps_raw_int_message,
]


def fuzzed_valid(r: random.Random, encoders: dict) -> bytes:
    """One frame with a correct CRC whose fields are fuzzed (extremes, NaN, infinities), from
    vehicle 1 or 2 or another system, MAVLink 2 or 1."""
    cls = r.choice(FUZZED)
    fmts = [f for f in cls.fieldtypes]
    args = []
    for name, t in zip(cls.fieldnames, fmts, strict=True):
        fmt = {"float": "f", "double": "d", "char": "c", "uint8_t": "B", "int8_t": "b",
               "uint16_t": "H", "int16_t": "h", "uint32_t": "I", "int32_t": "i",
               "uint64_t": "Q", "int64_t": "q"}[t]  # fmt: skip
        n = (
            cls.array_lengths[cls.ordered_fieldnames.index(name)]
            if hasattr(cls, "array_lengths")
            else 0
        )
        if n and fmt == "c":
            args.append(r.randbytes(n))
        elif n:
            args.append([_field_value(r, fmt) for _ in range(n)])
        else:
            args.append(_field_value(r, fmt))
    msg = cls(*args)
    sysid = r.choice((1, 2, 1, 2, r.randint(0, 255)))
    mav = encoders.setdefault(sysid, mavlink.MAVLink(None, srcSystem=sysid, srcComponent=1))
    try:
        return msg.pack(mav, force_mavlink1=r.random() < 0.3)
    except (struct.error, OverflowError, ValueError):
        return b""  # a value pymavlink cannot pack: nothing sent


# --- the tests --------------------------------------------------------------------------------


def _invalid_half(n: int, seed: int):
    """``n`` damaged datagrams through the path, the good frames again every 97; the
    advisory checked every 5000. Returns (datagrams fed, datagrams moved to the valid half)."""
    r = random.Random(seed)
    tpl = templates()
    good = good_frames()
    good_set = set(good)
    p, key0 = _primed()
    moved = unknown = 0
    after_bad = 0
    for i in range(n):
        d = damaged(r, tpl)
        if not set(valid_frames(d)) <= good_set:
            moved += 1  # damage made another valid frame: not for this half
            continue
        msgs = p.feed(d)
        for m in msgs:
            if _unknown(m):
                unknown += 1
                continue
            assert bytes(m.get_msgbuf()) in good_set, (i, d.hex())
        if i % 97 == 0:  # a good datagram right after a damaged one always comes through
            g = good[i % len(good)]
            got = p.feed(g)
            assert [bytes(m.get_msgbuf()) for m in got] == [g], (i, d.hex())
            after_bad += 1
        if i % 5000 == 0:
            adv, _ = p.advisory()
            assert _key(adv) == key0, i
    adv, _ = p.advisory()
    assert _key(adv) == key0
    assert after_bad >= n // 100
    return n, moved, unknown


def _valid_half(n: int, seed: int):
    """``n`` fuzzed frames with correct CRCs (and the damaged datagrams that turned out to
    hold one): nothing escapes, implausible states are refused. Returns the counts."""
    r = random.Random(seed)
    encoders: dict = {}
    p, _ = _primed()
    advised = refused = decoded = 0
    for i in range(n):
        f = fuzzed_valid(r, encoders)
        if not f:
            continue
        decoded += len(p.feed(f))
        if i % 250 == 0:
            adv, states = p.advisory()
            if adv is None:
                continue
            bad = []
            for st in states:
                try:
                    st.validate()
                except Exception as e:
                    bad.append(str(e))
            if bad:
                assert adv.error is not None and not adv.commands, (bad, adv)
                refused += 1
            else:
                advised += 1
            # back to the good pair now and then, so that both kinds keep coming
            if r.random() < 0.5:
                for g in good_frames():
                    p.feed(g)
    return decoded, advised, refused


def test_the_oracle_agrees_with_the_encoder():
    for f in templates():
        assert valid_frames(f) == [f]
        for i in range(1, len(f)):
            assert valid_frames(f[:i]) == []


def test_fuzz_invalid_half_changes_nothing():
    t0 = time.perf_counter()
    n, moved, unknown = _invalid_half(60_000, seed=12)
    assert moved < n // 20 and unknown < n // 10
    assert time.perf_counter() - t0 < 20.0


def test_fuzz_valid_half_never_raises_and_refuses_the_implausible():
    t0 = time.perf_counter()
    decoded, advised, refused = _valid_half(40_000, seed=13)
    assert decoded > 30_000
    assert refused > 0 and advised > 0, (advised, refused)
    assert time.perf_counter() - t0 < 20.0


def test_fuzz_over_a_real_udp_socket():
    """A sample through the real socket of an ``open_endpoint``: damaged datagrams and the
    good frames interleaved; every good frame arrives decoded, nothing else does."""
    r = random.Random(14)
    tpl = templates()
    good = good_frames()
    good_set = set(good)
    conn = open_endpoint("udpin:127.0.0.1:0", source_system=250)
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        addr = ("127.0.0.1", conn.port.getsockname()[1])
        sent_good = embedded = got_good = 0
        for _ in range(40):
            batch = []
            for _ in range(50):
                d = damaged(r, tpl)
                inside = valid_frames(d)
                if set(inside) <= good_set:
                    batch.append(d)
                    embedded += len(inside)
                batch.append(r.choice(good))
            for d in batch:
                tx.sendto(d, addr)
            sent_good += sum(1 for d in batch if d in good_set)
            deadline = time.monotonic() + 2.0
            while got_good < sent_good and time.monotonic() < deadline:
                msgs, _ = receive(conn)
                for m in msgs:
                    if _unknown(m):
                        continue
                    assert bytes(m.get_msgbuf()) in good_set
                    got_good += 1
                if got_good < sent_good:
                    time.sleep(0.001)
        time.sleep(0.05)
        got_good += sum(1 for m in receive(conn)[0] if not _unknown(m))
        # every good datagram came through (and at most the good frames inside damaged ones)
        assert sent_good <= got_good <= sent_good + embedded, (sent_good, got_good, embedded)
    finally:
        tx.close()
        conn.close()


@pytest.mark.slow
def test_fuzz_a_million():
    n, moved, unknown = _invalid_half(600_000, seed=22)
    assert moved < n // 20 and unknown < n // 10
    decoded, advised, refused = _valid_half(400_000, seed=23)
    assert decoded > 300_000 and refused > 0 and advised > 0
