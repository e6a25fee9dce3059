"""Who a vehicle is, and where the advisor speaks: a vehicle is bound to the address its
autopilot's HEARTBEAT came from (the same system id from elsewhere is a spoof: ignored,
counted, said once), a HEARTBEAT that changes the vehicle's type or autopilot is ignored,
modes come from the configured airframe, and nothing goes to a peer that merely wrote to the
advisor's port. Then the spoofing experiment end to end: a third sender claiming vehicle 2
at a far-away position, 200 times a second, during a lockstep crossing_90 flown by the
simulator in its own process. Real UDP sockets, no mocks."""

from __future__ import annotations

import json
import socket
import threading
import time

import pytest

from link.mavlink import Identity, mavlink
from link.pair import PairLink
from pairadvisor.loop import AdvisoryLoop
from pairadvisor.trust import Signing, Trust
from sim.scenarios import get

from rig import link_port, start_sim

KEY = bytes(range(100, 132))


def _udp() -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    return s


def _drain(sock: socket.socket, wait_s: float = 0.3) -> list:
    out = []
    sock.settimeout(wait_s)
    while True:
        try:
            data, _ = sock.recvfrom(65535)
        except TimeoutError:
            return out
        out += mavlink.MAVLink(None).parse_buffer(data) or []


def _far_position(sysid: int = 2, boot_ms: int = 1000) -> bytes:
    """GLOBAL_POSITION_INT for ``sysid`` at 48.4° N 8.5° E (9,300 km from crossing_90's home)."""
    return Identity(sysid, 1).pack(
        mavlink.MAVLink_global_position_int_message(
            boot_ms, 483977000, 85456000, 550000, 50000, 1800, 0, 0, 9000
        )
    )


def _send_scenario(sock: socket.socket, port: int, scenario: str, epoch: float) -> None:
    for sim in get(scenario).vehicles(epoch_s=epoch):
        for _, packet in sim.due(0.0):
            sock.sendto(packet, ("127.0.0.1", port))


def _poll_until(link: PairLink, done, timeout_s: float = 5.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not done():
        assert time.monotonic() < deadline, (link.counts, link.events)
        link.poll(0.05)


def test_the_same_system_id_from_another_address_is_a_spoof():
    """Vehicle 2 speaks from one socket; a stranger sends its far-away position from another:
    ignored, counted, said once; the state is still the vehicle's own (before: the state
    jumped 9,300 km)."""
    link = PairLink(["udpin:127.0.0.1:0"], [1, 2], clock=time.time)
    vehicle, stranger = _udp(), _udp()
    try:
        port = int(link.listening()[0].rsplit(":", 1)[1])
        _send_scenario(vehicle, port, "crossing_90", time.time())
        _poll_until(link, lambda: all(link.state(s) is not None for s in (1, 2)))
        lat = link.state(2).lat_rad
        for i in range(5):
            stranger.sendto(_far_position(2, 2000 + i), ("127.0.0.1", port))
        _poll_until(link, lambda: link.counts["spoofed"] == 5)
        assert link.state(2).lat_rad == lat
        spoofs = [e for e in link.events if "spoofed" in e]
        assert len(spoofs) == 1 and spoofs[0].startswith("vehicle 2: frames from 127.0.0.1:")
    finally:
        link.close()
        vehicle.close()
        stranger.close()


def test_a_heartbeat_changing_the_vehicles_type_is_ignored_and_modes_follow_the_airframe():
    """tie_break (two planes in AUTO). A HEARTBEAT saying vehicle 1 is a quadrotor in mode 0
    (MANUAL on a plane), from its own address and from another: both ignored and counted; the
    engagement still sends Plane's GUIDED (15) to both, notes AUTO (10) for the release
    (before: vehicle 1 was taken to be in MANUAL, "the pilot owns it", and not commanded)."""
    sc = get("tie_break")
    loop = AdvisoryLoop(sc.config(), ["udpin:127.0.0.1:0"])
    Trust.of(sc.config(), None).apply(loop.link)
    vehicle, stranger = _udp(), _udp()
    quad_manual = Identity(1, 1).pack(
        mavlink.MAVLink_heartbeat_message(
            mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, 0x81, 0, 4, 3
        )
    )
    try:
        port = link_port(loop)
        epoch = time.time()
        _send_scenario(vehicle, port, "tie_break", epoch)
        _poll_until(loop.link, lambda: all(loop.link.state(s) is not None for s in (1, 2)))
        assert loop.link.vehicles[1].custom_mode == 10
        vehicle.sendto(quad_manual, ("127.0.0.1", port))
        stranger.sendto(quad_manual, ("127.0.0.1", port))
        _poll_until(loop.link, lambda: loop.link.counts["spoofed"] == 1)
        _poll_until(loop.link, lambda: loop.link.counts["heartbeat_changed"] == 1)
        assert loop.link.vehicles[1].custom_mode == 10
        assert loop.link.vehicles[1].fixed_wing is True
        adv = loop.cycle(epoch + 0.01)
        assert adv is not None and "engage" in adv.events, adv
        modes = {
            m.target_system: int(m.param2)
            for m in _drain(vehicle)
            if m.get_type() == "COMMAND_LONG" and m.command == mavlink.MAV_CMD_DO_SET_MODE
        }
        assert modes == {1: 15, 2: 15}
        assert loop.previous_modes == {1: 10, 2: 10}
        assert not _drain(stranger, 0.1)
    finally:
        loop.link.close()
        vehicle.close()
        stranger.close()


def test_a_stranger_who_writes_once_to_the_port_then_receives_nothing():
    """One datagram from a stranger to the advisor's port, then an engagement (mode changes,
    commands, STATUSTEXT, COLLISION, the advisor's HEARTBEAT): the vehicles' address gets
    them, the stranger nothing (before: pymavlink's udpin sent it every one)."""
    sc = get("tie_break")
    loop = AdvisoryLoop(sc.config(), ["udpin:127.0.0.1:0"])
    vehicle, stranger = _udp(), _udp()
    try:
        port = link_port(loop)
        epoch = time.time()
        stranger.sendto(b"hello", ("127.0.0.1", port))
        _send_scenario(vehicle, port, "tie_break", epoch)
        _poll_until(loop.link, lambda: all(loop.link.state(s) is not None for s in (1, 2)))
        for k in range(5):
            loop.cycle(epoch + 0.01 + 0.1 * k)
        got = {m.get_type() for m in _drain(vehicle)}
        assert {"COMMAND_LONG", "HEARTBEAT", "STATUSTEXT"} <= got, got
        assert _drain(stranger) == []
    finally:
        loop.link.close()
        vehicle.close()
        stranger.close()


def test_a_vehicle_silent_from_its_source_may_be_bound_anew_by_its_heartbeat():
    """A restarted router speaks from a new port: after ``REBIND_S`` of silence from the bound
    source, an autopilot HEARTBEAT of the same type from the new one rebinds (said); before
    that, and for anything but such a HEARTBEAT, the new source is a spoof."""
    from link.identity import REBIND_S, Identities

    def decoded(msg):
        return mavlink.MAVLink(None).parse_buffer(Identity(1, 1).pack(msg))[0]

    plane = decoded(mavlink.MAVLink_heartbeat_message(1, 3, 0x81, 10, 4, 3))
    quad = decoded(mavlink.MAVLink_heartbeat_message(2, 3, 0x81, 0, 4, 3))
    position = decoded(mavlink.MAVLink_global_position_int_message(1, 0, 0, 0, 0, 0, 0, 0, 0))
    counts, events = {}, []
    ids = Identities(counts, events)
    conn, a, b = "udpin:127.0.0.1:14550", ("127.0.0.1", 1000), ("127.0.0.1", 2000)
    assert ids.admit(1, conn, a, plane, 0.0)
    assert not ids.admit(1, conn, b, plane, 1.0)  # the bound source spoke 1 s ago
    late = REBIND_S + 0.5
    assert not ids.admit(1, conn, b, position, late)  # not a HEARTBEAT
    assert not ids.admit(1, conn, b, quad, late)  # another type of vehicle
    assert ids.admit(1, conn, b, plane, late)
    assert not ids.admit(1, conn, a, position, late + 0.1)
    assert counts["spoofed"] == 4
    assert any("now speaks from 127.0.0.1:2000" in e for e in events), events


# --- the spoofing experiment, end to end -------------------------------------------------


def _spoofer(port: int, stop: threading.Event, sent: list[int]) -> None:
    """A third sender claiming vehicle 2 at a far-away position, 200 Hz, until ``stop``."""
    s = _udp()
    boot = 0
    try:
        while not stop.is_set():
            boot += 5
            s.sendto(_far_position(2, boot), ("127.0.0.1", port))
            sent[0] += 1
            time.sleep(0.005)
    finally:
        s.close()


def fly_spoofed(signed: bool, folder, scenario: str = "crossing_90") -> tuple[dict, dict, int]:
    """``scenario`` in lockstep with the spoofer running (both sides signing with ``KEY``,
    kept in ``folder``, the advisor requiring it, when ``signed``); returns (the loop's
    summary, the simulator's truth, the spoofed frames sent)."""
    sc = get(scenario)
    loop = AdvisoryLoop(sc.config(), ["udpin:127.0.0.1:0"], fast=True)
    extra: tuple[str, ...] = ()
    if signed:
        key_file = str(folder / "k.key")
        (folder / "k.key").write_bytes(KEY)
        Trust.of(sc.config(), Signing(key_file, require=True)).apply(loop.link)
        extra = ("--signing-key", key_file)
    port = link_port(loop)
    stop, sent = threading.Event(), [0]
    spoofer = threading.Thread(target=_spoofer, args=(port, stop, sent), daemon=True)
    spoofer.start()
    sim = start_sim(scenario, f"udpout:127.0.0.1:{port}", *extra)
    try:
        summary = loop.run(idle_timeout_s=30.0, stop=lambda: sim.poll() is not None)
        out, err = sim.communicate(timeout=60)
    finally:
        stop.set()
        spoofer.join(5)
        if sim.poll() is None:
            sim.kill()
        loop.link.close()
    assert sim.returncode == 0, err
    return summary.to_dict(), json.loads(out.strip().splitlines()[-1]), sent[0]


@pytest.mark.parametrize("signed", [True, False], ids=["signing_required", "unsigned"])
def test_a_third_sender_claiming_vehicle_2_changes_nothing(signed, tmp_path):
    """With signing required the spoofer's frames are rejected (unsigned) before decoding;
    without, they are detected as coming from elsewhere than vehicle 2's HEARTBEAT (spoofed,
    one event). Either way the encounter is resolved beyond the required miss (before: no
    engagement, the pair passed 8.5 m apart)."""
    d, truth, sent = fly_spoofed(signed, tmp_path)
    link = d["link"]
    assert sent > 100
    if signed:
        assert link["rejected"]["unsigned"] > 50 and link["spoofed"] == 0
    else:
        assert link["spoofed"] > 50 and "rejected" not in link
        assert sum("spoofed" in e for e in link["events"]) == 1
    required = get("crossing_90").config().alerting.required_miss_m
    assert d["engagements"] >= 1 and truth["min_separation_m"] >= required, truth
