"""Links that die: a TCP peer killed mid-run never stalls the loop. ``run`` against a real
simulator (real time, crossing_90), vehicle 1 over TCP through a relay this test owns, vehicle
2 over UDP straight to the advisor. The relay is killed (the connection and the listening
socket closed: a dead peer) and brought back on the same port: the loop cycles throughout, the
UDP endpoint is read throughout, the run ends at ``--duration`` with only the JSON summary on
stdout, and the advisor reconnects in the background within its backoff."""

from __future__ import annotations

import json
import re
import select
import socket
import threading
import time

from sim.scenarios import get

from rig import ANY_PORT, cli_process, listening_port, start_sim

DURATION_S = 24.0
KILL_AT_S, REVIVE_AT_S = 6.0, 14.0  # after the run's first cycle, wall s


class Relay:
    """A TCP server for the advisor (``tcp:127.0.0.1:PORT``) relaying to and from one
    simulated vehicle on UDP (the simulator's ``udpout`` to ``udp_port``)."""

    def __init__(self):
        self.udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.udp.bind(("127.0.0.1", 0))
        self.udp_port = self.udp.getsockname()[1]
        self.sim_addr = None
        self.listener: socket.socket | None = None
        self.conn: socket.socket | None = None
        self.port = 0
        self.accepted_at: list[float] = []
        self.from_advisor = 0  # bytes
        self.running = True
        self.lock = threading.Lock()
        self._listen()
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _listen(self) -> None:
        s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.bind(("127.0.0.1", self.port))
        s.listen(1)
        self.port = s.getsockname()[1]
        self.listener = s

    def kill(self) -> None:
        """The peer dies: its connection and its listening socket closed."""
        with self.lock:
            for s in (self.conn, self.listener):
                if s is not None:
                    s.close()
            self.conn = self.listener = None

    def revive(self) -> None:
        """The peer comes back, listening on the same port."""
        with self.lock:
            self._listen()

    def _serve(self) -> None:
        while self.running:
            with self.lock:
                socks = [s for s in (self.udp, self.listener, self.conn) if s is not None]
            try:
                ready, _, _ = select.select(socks, [], [], 0.05)
            except (OSError, ValueError):
                continue
            with self.lock:
                for s in ready:
                    try:
                        if s is self.udp:
                            data, self.sim_addr = s.recvfrom(65536)
                            if self.conn is not None:
                                self.conn.sendall(data)
                        elif s is self.listener:
                            self.conn, _ = s.accept()
                            self.accepted_at.append(time.monotonic())
                        elif s is self.conn:
                            data = s.recv(65536)
                            if not data:
                                self.conn.close()
                                self.conn = None
                            else:
                                self.from_advisor += len(data)
                                if self.sim_addr is not None:
                                    self.udp.sendto(data, self.sim_addr)
                    except OSError:
                        pass

    def close(self) -> None:
        self.running = False
        self.thread.join(timeout=5)
        self.kill()
        self.udp.close()


def test_a_tcp_peer_killed_mid_run_never_stalls_the_loop(tmp_path):
    airframes = tmp_path / "crossing_90.toml"
    airframes.write_text(get("crossing_90").airframe_toml(), encoding="utf-8")
    relay = Relay()
    run = cli_process(
        "run",
        *("--airframes", str(airframes), "--json", "--duration", f"{DURATION_S:g}"),
        *("--mavlink", f"tcp:127.0.0.1:{relay.port}", "--mavlink", ANY_PORT),
        cwd=tmp_path,
    )
    sim = None
    try:
        port = listening_port(run)
        sim = start_sim(
            "crossing_90",
            f"udpout:127.0.0.1:{relay.udp_port}",
            "--mavlink",
            f"udpout:127.0.0.1:{port}",
            fast=False,
            duration=DURATION_S + 20.0,
        )
        t0 = time.monotonic()
        time.sleep(KILL_AT_S)
        assert relay.accepted_at, "the advisor never connected"
        relay.kill()
        time.sleep(REVIVE_AT_S - KILL_AT_S)
        revived = time.monotonic()
        relay.revive()
        out, err = run.communicate(timeout=DURATION_S + 30.0)
        ended = time.monotonic() - t0
    finally:
        relay.close()
        for p in (run, sim):
            if p is not None and p.poll() is None:
                p.terminate()
                p.wait(timeout=10)
    assert run.returncode == 0, err
    d = json.loads(out)  # stdout holds the summary and nothing else
    assert ended <= DURATION_S + 6.0, ended  # --duration honoured (the run began before t0)
    # 10 Hz throughout (a cycle's cost on a loaded machine may skip a few; a frozen loop
    # made none for >= 110 s)
    assert d["cycles"] >= 0.75 * DURATION_S * 10, d["cycles"]
    again = [t for t in relay.accepted_at if t >= revived]
    assert again, "never reconnected"
    recovery_s = again[0] - revived
    print(f"recovery {recovery_s:.2f} s, cycles {d['cycles']}, ended after {ended:.1f} s")
    assert recovery_s <= 2.5
    v = d["link"]["vehicles"]
    # vehicle 2 (UDP) read all along; vehicle 1 (TCP) missed the 8 s outage of ~24
    assert v["2"]["messages"] >= 1.2 * v["1"]["messages"] > 0, v
    stale = d["refusals"].get("stale state of vehicle 1")
    assert stale is not None and stale["count"] >= 50, d["refusals"]  # seen, cycling on


def test_tcpin_endpoints_serve_a_lockstep_encounter(tmp_path):
    """``run --mavlink tcpin:HOST:0`` says the port it listens on, the simulator connects to it
    as a TCP client (``--mavlink tcp:``), the encounter is resolved. Before: AttributeError at
    start (pymavlink's tcpin has no socket before its first peer), and ``sim --mavlink tcpin:``
    a TypeError."""
    airframes = tmp_path / "tie_break.toml"
    airframes.write_text(get("tie_break").airframe_toml(), encoding="utf-8")
    run = cli_process(
        "run",
        *("--airframes", str(airframes), "--json", "--fast"),  # ends when the clock stops
        *("--mavlink", "tcpin:127.0.0.1:0"),
        cwd=tmp_path,
    )
    sim = None
    try:
        line = run.stderr.readline()
        m = re.search(r"listening on tcpin:127\.0\.0\.1:(\d+)", line)
        assert m, line
        sim = start_sim("tie_break", f"tcp:127.0.0.1:{m.group(1)}", duration=6.0)
        out, err = run.communicate(timeout=60)
    finally:
        for p in (run, sim):
            if p is not None and p.poll() is None:
                p.kill()
                p.wait(timeout=10)
    assert run.returncode == 0, err
    d = json.loads(out)
    assert d["strategy"] == "LL" and d["commands_sent"] > 0, d["strategy"]


def test_sim_serves_tcpin(tmp_path):
    """``sim --mavlink tcpin:`` starts, runs and reports (a TypeError before)."""
    sim = start_sim("head_on", "tcpin:127.0.0.1:0", fast=False, duration=1.0)
    out, err = sim.communicate(timeout=30)
    assert sim.returncode == 0, err
    assert json.loads(out)["scenario"] == "head_on"
