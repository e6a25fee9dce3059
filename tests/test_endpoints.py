"""``pairadvisor run`` against endpoints as real systems have them: a ground station beside the
vehicles (``--gcs``), and a TCP autopilot that is not up yet or that drops the connection.
Real processes and real sockets on 127.0.0.1 (ports chosen by the OS); no mocks."""

from __future__ import annotations

import json
import re
import socket
import threading
import time

from link.mavlink import mavlink
from sim.scenarios import get

from rig import ANY_PORT, cli_process, listening_port, start_sim


def _listener() -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    s.settimeout(0.2)
    return s


def test_a_ground_station_sees_the_advisories_and_no_commands(tmp_path):
    """Where a GCS would be (``--gcs udpout:…``): the engage STATUSTEXT says both turns in
    words, COLLISION messages come, and nothing that commands a vehicle ever does."""
    af = tmp_path / "airframes.toml"
    af.write_text(get("tie_break").airframe_toml())
    gcs = _listener()
    got: list = []
    stop = threading.Event()

    def listen() -> None:
        parser = mavlink.MAVLink(None)
        while not stop.is_set():
            try:
                data, _ = gcs.recvfrom(65535)
            except TimeoutError:
                continue
            got.extend(parser.parse_buffer(data) or [])

    th = threading.Thread(target=listen, daemon=True)
    th.start()
    port = gcs.getsockname()[1]
    run = cli_process(
        "run",
        *("--airframes", str(af), "--fast", "--json", "--mavlink", ANY_PORT),
        *("--gcs", f"udpout:127.0.0.1:{port}"),
        cwd=tmp_path,
    )
    sim = start_sim("tie_break", f"udpout:127.0.0.1:{listening_port(run)}")
    try:
        out, err = run.communicate(timeout=180)
        sim.communicate(timeout=60)
    finally:
        stop.set()
        th.join(timeout=5)
        gcs.close()
        for p in (run, sim):
            if p.poll() is None:
                p.kill()
    assert run.returncode == 0, err
    d = json.loads(out)
    assert d["strategy"] == "LL"
    kinds = {m.get_type() for m in got}
    texts = [m.text for m in got if m.get_type() == "STATUSTEXT"]
    assert all(m.get_srcSystem() == 250 for m in got)
    engage = [t for t in texts if "turn" in t]
    assert len(engage) == 1 and len(engage[0]) <= 50, texts
    assert re.fullmatch(r"PA V1 turn LEFT, V2 turn LEFT, miss \d+ m", engage[0]), engage
    assert any(t.startswith("PA clear of conflict") for t in texts), texts
    collisions = [m for m in got if m.get_type() == "COLLISION"]
    assert {c.id for c in collisions} == {1, 2}
    assert {c.threat_level for c in collisions} >= {mavlink.MAV_COLLISION_THREAT_LEVEL_HIGH}
    assert not kinds & {
        "SET_ATTITUDE_TARGET",
        "SET_POSITION_TARGET_LOCAL_NED",
        "COMMAND_LONG",
        "SET_MODE",
    }, kinds
    seqs = [m.get_seq() for m in got]  # the GCS's own link has no gaps either
    assert seqs == list(range(len(seqs)))


class Autopilot:
    """A TCP server for both simulated vehicles of ``head_on``: bound at once (port 0), so a
    client is refused until ``start()`` listens; each accepted connection is fed HEARTBEAT,
    GLOBAL_POSITION_INT … at the vehicles' rates; ``drop_after_s`` closes the first one."""

    def __init__(self, drop_after_s: float | None = None):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.sock.bind(("127.0.0.1", 0))
        self.port = self.sock.getsockname()[1]
        self.drop_after_s = drop_after_s
        self.accepted: list[float] = []
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._serve, daemon=True)

    def start(self) -> None:
        self.sock.listen(1)
        self.sock.settimeout(0.2)
        self.thread.start()

    def _serve(self) -> None:
        vehicles = get("head_on").vehicles(epoch_s=time.time())
        t0 = time.monotonic()
        while not self.stop.is_set():
            try:
                conn, _ = self.sock.accept()
            except TimeoutError:
                continue
            self.accepted.append(time.monotonic())
            began = time.monotonic()
            with conn:
                while not self.stop.is_set():
                    if (
                        self.drop_after_s is not None
                        and len(self.accepted) == 1
                        and time.monotonic() - began > self.drop_after_s
                    ):
                        break
                    t = time.monotonic() - t0
                    try:
                        for v in vehicles:
                            for _, data in v.due(t):
                                conn.sendall(data)
                    except OSError:
                        break
                    time.sleep(0.02)

    def close(self) -> None:
        self.stop.set()
        if self.thread.is_alive():
            self.thread.join(timeout=5)
        self.sock.close()


def _run_against(server: Autopilot, tmp_path, duration_s: float = 6.0):
    af = tmp_path / "airframes.toml"
    af.write_text(get("head_on").airframe_toml())
    run = cli_process(
        "run",
        *("--airframes", str(af), "--json", "--duration", str(duration_s)),
        *("--mavlink", f"tcp:127.0.0.1:{server.port}"),
        cwd=tmp_path,
    )
    try:
        seen = []  # said once the loop exists and the first attempt failed
        while f"connecting to tcp:127.0.0.1:{server.port}" not in "".join(seen[-1:]):
            seen.append(run.stderr.readline())
            assert seen[-1] and len(seen) < 50, seen
        waiting_since = time.monotonic()
        time.sleep(2.0)
        server.start()
        out, err = run.communicate(timeout=60)
        ended = time.monotonic()
    finally:
        server.close()
        if run.poll() is None:
            run.kill()
    return run.returncode, out, err, waiting_since, ended


def test_a_tcp_autopilot_that_comes_up_late_is_waited_for(tmp_path):
    """Nothing listens for the first 2 s: the run neither fails nor stalls; it connects when
    the server appears, sees both vehicles, and ends at its --duration."""
    server = Autopilot()
    code, out, err, waiting_since, ended = _run_against(server, tmp_path)
    assert code == 0, err
    d = json.loads(out)
    assert len(server.accepted) == 1
    assert 1.9 <= server.accepted[0] - waiting_since <= 3.5  # within a retry of it appearing
    # the duration counts from the loop's start (the process's exit, rerun's flush, on top)
    assert ended - waiting_since <= 6.0 + 4.0, ended - waiting_since
    assert all(d["link"]["vehicles"][s]["messages"] > 20 for s in ("1", "2")), d["link"]
    assert d["cycles"] >= 55, d["cycles"]  # 10 Hz all along, waiting or not: never stalled


def test_a_dropped_tcp_connection_is_made_again_without_stalling_the_loop(tmp_path):
    """The server closes the connection 1.5 s after accepting it: the client reconnects in
    the background, the loop keeps cycling, the run ends on time, and stdout holds exactly
    its JSON summary."""
    server = Autopilot(drop_after_s=1.5)
    code, out, err, waiting_since, ended = _run_against(server, tmp_path)
    assert code == 0, err
    d = json.loads(out)  # nothing but the summary on stdout
    assert out.count("\n") == 1 and out.endswith("}\n")
    assert len(server.accepted) == 2, server.accepted
    assert 1.5 <= server.accepted[1] - server.accepted[0] <= 3.5, server.accepted  # one retry
    assert ended - waiting_since <= 6.0 + 4.0, ended - waiting_since
    assert d["cycles"] >= 55, d["cycles"]  # a skipped cycle is lost: no stall while reconnecting
    assert all(d["link"]["vehicles"][s]["messages"] > 20 for s in ("1", "2"))
