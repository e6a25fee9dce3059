"""Advising never depends on logging: every message is decoded first and logged after; a tlog
that cannot be written (a full disk) is counted, said once and given up, and the loop still
decodes, engages and commands. And ``malformed`` counts datagrams, not their fragments.
Real UDP sockets, a real simulator process, a real full tmpfs where mounting one is allowed."""

from __future__ import annotations

import contextlib
import errno
import io
import json
import os
import socket
import subprocess
import time
import uuid

import pytest

from link.mavlink import Identity, mavlink
from link.pair import PairLink
from pairadvisor.loop import AdvisoryLoop
from sim.scenarios import get

from rig import link_port, start_sim


class FullDisk(io.RawIOBase):
    """A binary file whose every write fails as a full disk does (ENOSPC)."""

    def __init__(self):
        self.tries = 0

    def writable(self) -> bool:
        return True

    def write(self, b) -> int:
        self.tries += 1
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def _udp() -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    return s


def _telemetry(sysid: int, boot_ms: int = 1000) -> list[bytes]:
    me = Identity(sysid, 1)
    msgs = [
        mavlink.MAVLink_heartbeat_message(1, 3, 0, 10, 0x80, 3),
        mavlink.MAVLink_system_time_message(int(time.time() * 1e6), boot_ms),
        mavlink.MAVLink_global_position_int_message(
            boot_ms, 473977000 + sysid * 1000, 85456000, 550000, 50000, 1800, 0, 0, 9000
        ),
        mavlink.MAVLink_attitude_message(boot_ms, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0),
    ]
    return [me.pack(m) for m in msgs]


def _poll_until(link: PairLink, done, timeout_s: float = 5.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not done():
        assert time.monotonic() < deadline, (link.counts, link.events)
        link.poll(0.05)


def test_a_tlog_that_cannot_be_written_never_blinds_the_link():
    """Each write fails with ENOSPC: both vehicles' states are still decoded, one log error is
    counted and said once, and the tlog is not tried again (before: the OSError escaped
    ``poll`` from the first message on, and nothing was decoded)."""
    disk = FullDisk()
    link = PairLink(["udpin:127.0.0.1:0"], [1, 2], clock=time.time, tlog=disk)
    sender = _udp()
    try:
        port = int(link.listening()[0].rsplit(":", 1)[1])
        for sysid in (1, 2):
            for p in _telemetry(sysid):
                sender.sendto(p, ("127.0.0.1", port))
        _poll_until(link, lambda: all(link.state(s) is not None for s in (1, 2)))
        for p in _telemetry(1, 2000):
            sender.sendto(p, ("127.0.0.1", port))
        _poll_until(link, lambda: link.vehicles[1].counts.get("ATTITUDE", 0) == 2)
        assert link.counts["log_errors"] == 1 and disk.tries == 1
        assert link.counts["malformed"] == 0
        assert [e for e in link.events if e.startswith("tlog")] == [
            "tlog: cannot write (No space left on device); advising continues without it"
        ]
        assert link.state(1).roll_rad is None or abs(link.state(1).roll_rad - 0.1) < 1e-6
    finally:
        link.close()
        sender.close()


def test_malformed_counts_datagrams_not_fragments():
    """One datagram of three damaged packets is one malformed datagram (before: three)."""
    link = PairLink(["udpin:127.0.0.1:0"], [1, 2], clock=time.time)
    sender = _udp()
    try:
        port = int(link.listening()[0].rsplit(":", 1)[1])
        bad = b""
        for p in _telemetry(1)[1:]:
            d = bytearray(p)
            d[-1] ^= 0x55  # a wrong CRC
            bad += bytes(d)
        sender.sendto(bad, ("127.0.0.1", port))
        sender.sendto(_telemetry(1)[0], ("127.0.0.1", port))
        _poll_until(link, lambda: link.vehicles[1].counts.get("HEARTBEAT", 0) == 1)
        assert link.counts["malformed"] == 1
    finally:
        link.close()
        sender.close()


@pytest.fixture
def full_tmpfs(tmp_path):
    """A 1 MB tmpfs filled to the last byte (root only: skipped where mounting is refused)."""
    where = tmp_path / "logs"
    where.mkdir()
    r = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", str(where)],
        capture_output=True,
        text=True,
    )
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {r.stderr.strip() or r.returncode}")
    try:
        fd = os.open(where / "filler", os.O_WRONLY | os.O_CREAT)
        try:
            while True:
                os.write(fd, b"\0" * 512)
        except OSError:
            pass
        finally:
            os.close(fd)
        yield where
    finally:
        subprocess.run(["umount", "-l", str(where)], check=False)


def fly_with_tlog(tlog, scenario: str = "crossing_90") -> tuple[dict, dict]:
    """``scenario`` in lockstep, the simulator in its own process over UDP, the advisor's
    tlog written to ``tlog``; returns (the loop's summary, the simulator's truth)."""
    sc = get(scenario)
    loop = AdvisoryLoop(sc.config(), ["udpin:127.0.0.1:0"], fast=True, tlog=tlog)
    sim = start_sim(scenario, f"udpout:127.0.0.1:{link_port(loop)}")
    try:
        summary = loop.run(idle_timeout_s=30.0, stop=lambda: sim.poll() is not None)
        out, err = sim.communicate(timeout=60)
    finally:
        if sim.poll() is None:
            sim.kill()
        loop.link.close()
    assert sim.returncode == 0, err
    return summary.to_dict(), json.loads(out.strip().splitlines()[-1])


def test_a_full_log_disk_never_blinds_the_advisor(full_tmpfs):
    """crossing_90 with the tlog on a full 1 MB tmpfs: the loop decodes, engages, commands and
    the pair passes beyond the required miss; the failure is counted and said (before: the
    first write's OSError ended the run)."""
    f = (full_tmpfs / f"{uuid.uuid4().hex}.tlog").open("wb")
    try:
        d, truth = fly_with_tlog(f)
    finally:
        with contextlib.suppress(OSError):  # its buffer cannot be flushed either: disk full
            f.close()
    assert d["link"]["log_errors"] == 1
    assert any(e.startswith("tlog: cannot write") for e in d["link"]["events"])
    assert d["engagements"] >= 1 and d["commands_sent"] > 0
    assert truth["min_separation_m"] >= get("crossing_90").config().alerting.required_miss_m
    assert (full_tmpfs / "filler").stat().st_size > 0
