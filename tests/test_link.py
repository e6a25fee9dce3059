"""The MAVLink boundary on its own: mode numbers from the airframe kind, the announcement
enums, what bad bytes do to the link, and the tlog framing (written and read, cut short,
corrupted). Real UDP sockets on 127.0.0.1 port 0 and pymavlink's own packing; no mocks."""

from __future__ import annotations

import io
import random
import socket
import time
from pathlib import Path

import numpy as np
import pytest

from advisor.errors import FormatError
from advisor.formats.tlog import (
    TlogReader,
    TlogWriter,
    open_tlog,
    packet_length,
    packet_msgid,
    read_tlog,
)
from link.announce import Severity, ThreatLevel
from link.errors import EndpointError, LinkError
from link.logread import TlogMessages, vehicles_in
from link.mavlink import Identity, mavlink, mavutil, open_endpoint, receive
from link.modes import PLANE_MODES, auto_mode, guided_mode
from link.pair import OWN_SYSID, PairLink
from pairadvisor.loop import AdvisoryLoop
from sim.scenarios import get

REAL = Path("/work/shared/data/real-tlogs/ucs-e15be15-2copters.tlog")
needs_real_log = pytest.mark.skipif(not REAL.exists(), reason="the shared real tlogs")


def _udp() -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    s.settimeout(2.0)
    return s


def _drain(sock: socket.socket, wait_s: float = 0.3) -> list:
    """Every datagram waiting on ``sock``, decoded by a fresh pymavlink parser."""
    out = []
    sock.settimeout(wait_s)
    while True:
        try:
            data, _ = sock.recvfrom(65535)
        except TimeoutError:
            return out
        out += mavlink.MAVLink(None).parse_buffer(data) or []


# --- modes and announcements -----------------------------------------------------------


def test_mode_numbers_come_from_the_airframe_kind():
    assert guided_mode("fixed_wing") == 15 and guided_mode("multirotor") == 4
    assert auto_mode("fixed_wing") == 10 and auto_mode("multirotor") == 3
    assert PLANE_MODES["ACRO"] == 4  # Copter's GUIDED number would put a plane in ACRO
    with pytest.raises(LinkError, match="glider"):
        guided_mode("glider")


def test_announcement_enums_are_mavlinks_numbers():
    assert Severity.WARNING == mavlink.MAV_SEVERITY_WARNING
    assert Severity.NOTICE == mavlink.MAV_SEVERITY_NOTICE
    assert [int(s) for s in Severity] == list(range(8))
    assert ThreatLevel.NONE == mavlink.MAV_COLLISION_THREAT_LEVEL_NONE
    assert ThreatLevel.LOW == mavlink.MAV_COLLISION_THREAT_LEVEL_LOW
    assert ThreatLevel.HIGH == mavlink.MAV_COLLISION_THREAT_LEVEL_HIGH


def test_link_errors_are_advisor_errors():
    assert issubclass(EndpointError, LinkError)
    with pytest.raises(LinkError, match="at least one endpoint"):
        PairLink([], [1, 2], clock=time.time)
    with pytest.raises(EndpointError):
        open_endpoint("udp:nowhere")


def test_engaging_before_any_heartbeat_sends_planes_guided_to_a_fixed_wing():
    """Both planes' telemetry arrives but no HEARTBEAT: the engage must still ask for Plane's
    GUIDED (15), from the configured airframe, not Copter's 4 (ACRO on a plane)."""
    sc = get("tie_break")
    config = sc.config()
    assert {config.airframe_of(s).kind for s in config.vehicles} == {"fixed_wing"}
    epoch = time.time()
    sims = sc.vehicles(epoch_s=epoch)
    vehicle = _udp()
    loop = AdvisoryLoop(config, ["udpin:127.0.0.1:0"])
    try:
        advisor_port = int(loop.link.listening()[0].rsplit(":", 1)[1])
        for sim in sims:
            for name, packet in sim.due(0.0):
                if name != "HEARTBEAT":
                    vehicle.sendto(packet, ("127.0.0.1", advisor_port))
        deadline = time.monotonic() + 5.0
        while any(loop.link.state(s) is None for s in loop.sysids):
            assert time.monotonic() < deadline, "telemetry never arrived"
            loop.link.poll(0.1)
        assert all(v.fixed_wing is None for v in loop.link.vehicles.values())  # no HEARTBEAT
        adv = loop.cycle(epoch + 0.01)
        assert adv is not None and "engage" in adv.events, adv
        modes = {
            m.target_system: int(m.param2)
            for m in _drain(vehicle)
            if m.get_type() == "COMMAND_LONG" and m.command == mavlink.MAV_CMD_DO_SET_MODE
        }
        assert modes == {1: 15, 2: 15}
    finally:
        loop.link.close()
        vehicle.close()


# --- bad bytes -------------------------------------------------------------------------


def _packets() -> list[bytes]:
    me = Identity(1, 1)
    msgs = [
        mavlink.MAVLink_heartbeat_message(1, 3, 0, 15, 4, 3),
        mavlink.MAVLink_global_position_int_message(
            1000, -353632610, 1491652300, 684000, 100000, 1800, 0, 0, 0
        ),
        mavlink.MAVLink_attitude_message(1000, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0),
        mavlink.MAVLink_system_time_message(1_700_000_000_000_000, 1000),
        mavlink.MAVLink_statustext_message(4, b"hello"),
    ]
    return [me.pack(m) for m in msgs]


def test_mutated_datagrams_are_counted_never_raised():
    rng = random.Random(4)
    good = _packets()
    link = PairLink(["udpin:127.0.0.1:0"], [1, 2], clock=time.time)
    sender = _udp()
    try:
        port = int(link.listening()[0].rsplit(":", 1)[1])
        sent_bad = 0
        for _ in range(300):
            d = bytearray(rng.choice(good))
            if rng.random() < 0.7:
                for _ in range(rng.randint(1, 3)):
                    d[rng.randrange(len(d))] ^= rng.randrange(1, 256)
            else:
                tail = bytes(rng.randrange(256) for _ in range(rng.randint(0, 4)))
                d = d[: rng.randrange(1, len(d))] + tail
            if bytes(d) in good or not d:
                continue
            sender.sendto(bytes(d), ("127.0.0.1", port))
            sent_bad += 1
            if sent_bad % 20 == 0:  # stay within the socket's receive buffer
                link.poll(0.05)
        link.poll(0.05)
        for p in good:
            sender.sendto(p, ("127.0.0.1", port))
        deadline = time.monotonic() + 5.0
        while link.vehicles[1].counts.get("STATUSTEXT", 0) == 0:
            assert time.monotonic() < deadline
            link.poll(0.1)
        assert link.counts["malformed"] > 0.5 * sent_bad
        assert link.vehicles[1].counts.get("GLOBAL_POSITION_INT", 0) >= 1
    finally:
        link.close()
        sender.close()


def test_a_programming_error_while_handling_is_not_a_malformed_datagram():
    """An exception raised while handling a good message (here the caller's clock, on its
    second call: the first is the empty poll's) propagates; it is not counted as malformed."""
    calls = []

    def clock() -> float:
        calls.append(1)
        if len(calls) == 2:
            raise ZeroDivisionError("a bug in the caller's clock")
        return 1000.0

    link = PairLink(["udpin:127.0.0.1:0"], [1, 2], clock=clock)
    sender = _udp()
    try:
        port = int(link.listening()[0].rsplit(":", 1)[1])
        link.poll(0.0)  # the first clock call (mode service)
        sender.sendto(_packets()[1], ("127.0.0.1", port))
        time.sleep(0.1)
        with pytest.raises(ZeroDivisionError):
            link.poll(1.0)
        assert link.counts["received"] == 1 and link.counts["malformed"] == 0  # inside _handle
    finally:
        link.close()
        sender.close()


def test_receive_on_a_raw_socket_counts_bad_datagrams():
    conn = mavutil.mavlink_connection("udpin:127.0.0.1:0", dialect="ardupilotmega")
    conn.mav.robust_parsing = True
    sender = _udp()
    try:
        port = conn.port.getsockname()[1]
        p = _packets()[0]
        for d in (b"\xfd\xff" + bytes(20), p[:-1], b"garbage", p):
            sender.sendto(d, ("127.0.0.1", port))
        time.sleep(0.1)
        msgs, bad = receive(conn)
        assert [m.get_type() for m in msgs] == ["HEARTBEAT"] and bad >= 3
    finally:
        conn.close()
        sender.close()


# --- the tlog framing ------------------------------------------------------------------


def _mixed_packets() -> list[bytes]:
    v2 = _packets()
    v1mav = mavlink.MAVLink(None, srcSystem=2, srcComponent=1)
    v1 = [
        mavlink.MAVLink_heartbeat_message(2, 3, 0, 4, 4, 3).pack(v1mav, force_mavlink1=True),
        mavlink.MAVLink_attitude_message(5, 0.0, 0.1, 0.2, 0.0, 0.0, 0.3).pack(
            v1mav, force_mavlink1=True
        ),
    ]
    signer = Identity(3, 1)
    signer.mav.signing.secret_key = bytes(range(32))
    signer.mav.signing.sign_outgoing = True
    signed = [signer.pack(mavlink.MAVLink_heartbeat_message(1, 3, 0, 15, 4, 3))]
    return v2 + v1 + signed


def _tlog(packets: list[bytes], t0: float = 1_700_000_000.0) -> tuple[bytes, list[float]]:
    buf = io.BytesIO()
    w = TlogWriter(buf)
    times = [t0 + 0.0137 * i for i in range(len(packets))]
    for t, p in zip(times, packets, strict=True):
        w.write(t, p)
    return buf.getvalue(), times


def test_packet_lengths_of_mavlink_1_2_and_signed_2():
    pk = _mixed_packets()
    assert pk[5][0] == 0xFE and packet_length(pk[5], 0) == len(pk[5])  # v1: 6 + len + 2
    assert pk[0][0] == 0xFD and packet_length(pk[0], 0) == len(pk[0])  # v2: 10 + len + 2
    assert pk[-1][2] & 0x01 and packet_length(pk[-1], 0) == len(pk[-1])  # + 13 signature
    assert packet_msgid(pk[1]) == mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT
    assert packet_msgid(pk[6]) == mavlink.MAVLINK_MSG_ID_ATTITUDE
    bad_flags = bytes([0xFD, 9, 0x02]) + pk[0][3:]
    assert packet_length(bad_flags, 0) is None and packet_length(b"\xfd\x09", 0) is None


def test_round_trip_of_v1_v2_and_signed_packets(tmp_path):
    packets = _mixed_packets()
    data, times = _tlog(packets)
    recs = read_tlog(data)
    assert [r.packet for r in recs] == packets
    assert [r.time_s for r in recs] == [int(t * 1e6) * 1e-6 for t in times]
    path = tmp_path / "mixed.tlog"
    path.write_bytes(data)
    got = list(TlogMessages(path))
    kinds = [e.kind for e in got]
    assert kinds == ["HEARTBEAT", "GLOBAL_POSITION_INT", "ATTITUDE", "SYSTEM_TIME",
                     "STATUSTEXT", "HEARTBEAT", "ATTITUDE", "HEARTBEAT"]  # fmt: skip
    assert [e.sysid for e in got][-3:] == [2, 2, 3]
    assert vehicles_in(path, exclude={OWN_SYSID}) == {1: "fixed_wing", 2: "multirotor"}


def test_the_writer_refuses_times_it_cannot_store():
    w = TlogWriter(io.BytesIO())
    for bad in (-1.0, float("nan"), float("inf")):
        with pytest.raises(FormatError):
            w.write(bad, b"\xfd")


def test_a_file_cut_anywhere_keeps_every_whole_record():
    packets = _mixed_packets()
    data, _ = _tlog(packets)
    ends = []
    pos = 0
    for p in packets:
        pos += 8 + len(p)
        ends.append(pos)
    for cut in range(len(data) + 1):
        r = TlogReader(data[:cut])
        got = [rec.packet for rec in r]
        whole = sum(1 for e in ends if e <= cut)
        assert got == packets[:whole], cut
        assert r.skipped_bytes == cut - (ends[whole - 1] if whole else 0)


def test_garbage_between_records_is_skipped():
    rng = random.Random(11)
    packets = _mixed_packets() * 20
    w_buf = io.BytesIO()
    w = TlogWriter(w_buf)
    junk = 0
    for i, p in enumerate(packets):
        w.write(1_700_000_000.0 + i * 0.01, p)
        if rng.random() < 0.5:
            g = bytes(rng.randrange(256) for _ in range(rng.randint(1, 40)))
            w_buf.write(g)
            junk += len(g)
    r = TlogReader(w_buf.getvalue())
    assert [rec.packet for rec in r] == packets
    assert r.skipped_bytes == junk


def test_a_record_shorter_than_its_header_claims_does_not_swallow_the_next():
    packets = _packets()
    data, _ = _tlog(packets)
    first = 8 + len(packets[0])
    cut = bytearray(data[:first])
    cut[8 + 1] = 200  # the first header now claims a 200-byte payload
    recs = read_tlog(bytes(cut) + data[first:])
    assert [r.packet for r in recs] == packets[1:]


@needs_real_log
def test_every_message_pymavlink_reads_from_a_real_log_is_read():
    ours = {(round(e.time_s, 6), e.sysid, e.kind) for e in TlogMessages(REAL)}
    conn = mavutil.mavlink_connection(str(REAL))
    theirs = set()
    while (m := conn.recv_match()) is not None:
        kind = m.get_type()
        if kind != "BAD_DATA" and not kind.startswith("UNKNOWN_"):  # phantoms from garbage
            theirs.add((round(m._timestamp, 6), m.get_srcSystem(), kind))
    conn.close()
    assert theirs <= ours and len(ours) >= len(theirs)


@needs_real_log
def test_a_real_log_with_one_percent_corrupted_bytes_reads_in_bounded_time(tmp_path):
    data = bytearray(REAL.read_bytes())
    clean = len(read_tlog(bytes(data)))
    rng = random.Random(3)
    for _ in range(len(data) // 100):
        data[rng.randrange(len(data))] = rng.randrange(256)
    path = tmp_path / "corrupted.tlog"
    path.write_bytes(bytes(data))
    t0 = time.perf_counter()
    log = TlogMessages(path)
    decoded = sum(1 for _ in log)
    took = time.perf_counter() - t0
    assert took < 5.0
    assert log.counts.packets > 0.5 * clean and decoded > 0.3 * clean
    with open_tlog(path) as r:
        assert sum(1 for _ in r) == log.counts.packets and r.offset == r.size


def test_an_empty_and_a_garbage_only_file(tmp_path):
    empty = tmp_path / "empty.tlog"
    empty.write_bytes(b"")
    assert list(TlogMessages(empty)) == []
    junk = tmp_path / "junk.tlog"
    junk.write_bytes(bytes(random.Random(5).randrange(256) for _ in range(50_000)))
    log = TlogMessages(junk)
    assert list(log) == [] or log.counts.undecodable > 0
    assert log.counts.packets + log.counts.skipped_bytes > 0


# --- sequence numbers and stream rates -------------------------------------------------


def test_sequence_numbers_count_per_identity_and_link():
    """pymavlink advances ``seq`` only in ``send``: packing alone gave 0 every time. Now each
    identity numbers its packets 0, 1, …, 255, 0 on each link, the others' untouched."""
    a, b = Identity(1, 1), Identity(250, 191)
    hb = mavlink.MAVLink_heartbeat_message(1, 3, 0, 15, 4, 3)
    parser = mavlink.MAVLink(None)
    seqs = [parser.parse_buffer(a.pack(hb))[0].get_seq() for _ in range(258)]
    assert seqs == [*range(256), 0, 1]
    one, other = object(), object()
    got = [parser.parse_buffer(b.pack(hb, link))[0].get_seq() for link in (one, one, other, one)]
    assert got == [0, 1, 0, 2]
    (m,) = parser.parse_buffer(b.pack(hb))
    assert (m.get_srcSystem(), m.get_srcComponent(), m.get_seq()) == (250, 191, 0)


def _interval_requests(tlog: Path) -> list:
    """(time, target, message id, interval µs) of every SET_MESSAGE_INTERVAL in a tlog."""
    out = []
    for t, data in read_tlog(tlog.read_bytes()):
        for m in mavlink.MAVLink(None).parse_buffer(data) or []:
            if m.get_type() == "COMMAND_LONG" and m.command == 511:
                out.append((t, m.target_system, int(m.param1), int(m.param2)))
    return out


def _boot_ms(tlog: Path, sysid: int, kind: str, after: float) -> list[int]:
    """time_boot_ms (ms) of every ``kind`` message from ``sysid`` logged after ``after`` (s)."""
    out = []
    for t, data in read_tlog(tlog.read_bytes()):
        for m in mavlink.MAVLink(None).parse_buffer(data) or []:
            if t > after and m.get_type() == kind and m.get_srcSystem() == sysid:
                out.append(int(m.time_boot_ms))
    return out


def test_the_link_settles_on_a_rate_the_autopilot_accepts(tmp_path):
    """Real UDP against the simulated pair (SCHED_LOOP_RATE 50, ArduPlane's rule), asking
    50 Hz first: refused once per message (one warning each), 25 Hz accepted, and no request
    after that for the rest of the run; telemetry then arrives at 25 Hz."""
    from rig import start_sim

    log = tmp_path / "run.tlog"
    with log.open("wb") as f:
        loop = AdvisoryLoop(get("head_on").config(), ["udpin:127.0.0.1:0"], stream_hz=50.0, tlog=f)
        port = int(loop.link.listening()[0].rsplit(":", 1)[1])
        sim = start_sim("head_on", f"udpout:127.0.0.1:{port}", fast=False, duration=9.0)
        try:
            s = loop.run(7.0)
        finally:
            sim.terminate()
            sim.communicate(timeout=30)
    reqs = _interval_requests(log)
    gpi, att, st = 33, 30, 2
    for sysid in (1, 2):
        mine = [(mid, us) for _, tgt, mid, us in reqs if tgt == sysid]
        assert mine == [(gpi, 20_000), (gpi, 40_000), (att, 20_000), (att, 40_000), (st, 10**6)]
        rep = s.link["streams"][str(sysid)]
        assert rep["GLOBAL_POSITION_INT"] == {
            "hz": 25.0,
            "result": "accepted",
            "requests": 2,
            "refused": ["50 Hz: denied"],
        }
        assert rep["ATTITUDE"]["hz"] == 25.0 and rep["SYSTEM_TIME"]["hz"] == 1.0
        # the rate as the autopilot sends it, on its own clock (time_boot_ms): the receive
        # clock's rate fell to 21 Hz on a loaded 2-core machine with the simulator starved
        boot = _boot_ms(log, sysid, "GLOBAL_POSITION_INT", after=max(t for t, *_ in reqs))
        assert len(boot) > 50
        assert np.median(np.diff(boot)) == pytest.approx(40.0, abs=1.0)
        assert (len(boot) - 1) / ((boot[-1] - boot[0]) * 1e-3) == pytest.approx(25.0, rel=0.05)
    assert max(t for t, *_ in reqs) - min(t for t, *_ in reqs) < 1.0  # all in the first second
    warnings = [
        m.text
        for _, data in read_tlog(log.read_bytes())
        for m in mavlink.MAVLink(None).parse_buffer(data) or []
        if m.get_type() == "STATUSTEXT" and m.chunk_seq == 0 and "too fast" in m.text
    ]
    assert len(warnings) == 4  # one per refused request: two messages, two vehicles


def test_an_unanswered_stream_request_is_repeated_a_bounded_number_of_times():
    """A vehicle that sends HEARTBEATs but never answers: each request is sent three times,
    a second apart, then given up (said in the events), and a second later (its answers
    could still come) the next message asked."""
    from link.streams import MAX_SENDS

    link = PairLink(["udpin:127.0.0.1:0"], [1, 2], clock=time.time)
    vehicle = _udp()
    hb = Identity(1, 1).pack(mavlink.MAVLink_heartbeat_message(1, 3, 0, 10, 4, 3))
    try:
        port = int(link.listening()[0].rsplit(":", 1)[1])
        end = time.monotonic() + 4.6
        while time.monotonic() < end:
            vehicle.sendto(hb, ("127.0.0.1", port))
            link.poll(0.1)
        asked = [(m.param1, m.target_system) for m in _drain(vehicle) if m.command == 511]
        assert asked == [(33.0, 1)] * MAX_SENDS + [(30.0, 1)]
        assert link.events == [
            "vehicle 1: GLOBAL_POSITION_INT at 25 Hz not acknowledged after 3 requests"
        ]
        assert link.stream_report()["1"]["ATTITUDE"]["result"] == "pending"
    finally:
        link.close()
        vehicle.close()
