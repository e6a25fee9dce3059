"""The closed loop over real UDP between real processes: every scenario, determinism, faults,
hostile datagrams, and two third-party MAVLink programs (MAVProxy as the router, MAVSDK as a
client of the simulator)."""

from __future__ import annotations

import json
import math
import socket
import threading
import time
from pathlib import Path

import pytest

from link.mavlink import mavutil
from pairadvisor import runs
from pairadvisor.loop import AdvisoryLoop
from sim.options import MANY_NAMES, NAMES
from sim.scenarios import get

from rig import (
    ANY_PORT,
    ROOT,
    cli,
    env_without_logs_setting,
    link_port,
    listening_port,
    needs_mavproxy,
    run_through_mavproxy,
    start_sim,
)


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    logs = tmp_path_factory.mktemp("logs")
    return {name: runs.simulate(name, fast=True, logs=logs) for name in NAMES}


@pytest.mark.parametrize("name", list(NAMES))
def test_every_scenario_resolves(results, name):
    r = results[name]
    assert "resolution" in r.states and "clear_of_conflict" in r.states, r.states
    assert r.unresolved_miss_m < r.required_miss_m  # the encounter was real
    assert r.achieved_miss_m >= r.required_miss_m
    assert r.achieved_miss_m >= 0.9 * r.predicted_miss_m
    assert r.stale_commands == 0 and r.commands_sent > 0
    if r.expected_strategy is not None:
        assert r.strategy == r.expected_strategy and r.tie_break, r
    # the recording and the raw MAVLink traffic exist
    assert Path(r.recording).stat().st_size > 1000
    assert Path(r.tlog).stat().st_size > 1000


def test_cycle_times_are_kept_per_state(results):
    """Issue 14's headroom is judged per alerting state: every cycle's time is kept with the
    state it ended in, so the states' cycle counts add up to the run's cycles and follow the
    states the run went through."""
    r = results["head_on"]
    by = r.cycle_ms_by_state
    assert sum(d["cycles"] for d in by.values()) == r.cycles
    assert set(r.states) <= set(by) <= set(r.states) | {"waiting"}
    for d in by.values():
        assert 0.0 < d["p50"] <= d["p99"] <= d["max"]


def test_the_tie_break_scenario_follows_the_papers_rule(results):
    r = results["tie_break"]
    assert r.engage_time_s == pytest.approx(0.0, abs=1e-6)
    assert r.strategy == "LL" and r.tie_break is True


def test_lockstep_runs_are_deterministic():
    a = runs.simulate("crossing_120", fast=True, faults="loss=0.1,gps=1.5", seed=7, record=False)
    b = runs.simulate("crossing_120", fast=True, faults="loss=0.1,gps=1.5", seed=7, record=False)
    for k in (
        "strategy",
        "achieved_miss_m",
        "predicted_miss_m",
        "engage_time_s",
        "commands_sent",
        "switches",
        "states",
    ):
        assert getattr(a, k) == getattr(b, k), k


def _commands_never_from_stale_data(tlog: str, limit_s: float) -> int:
    """Read the tlog: every command sent must follow a position from that vehicle received at
    most ``limit_s`` (plus telemetry latency) earlier. Returns the number of commands seen."""
    m = mavutil.mavlink_connection(tlog)
    last_gpi: dict[int, float] = {}
    n = 0
    while True:
        msg = m.recv_match()
        if msg is None:
            break
        kind = msg.get_type()
        if kind == "GLOBAL_POSITION_INT":
            last_gpi[msg.get_srcSystem()] = msg._timestamp
        elif kind in ("SET_ATTITUDE_TARGET", "SET_POSITION_TARGET_LOCAL_NED"):
            t = msg.target_system
            assert t in last_gpi
            assert msg._timestamp - last_gpi[t] <= limit_s + 1e-6, (t, msg._timestamp)
            n += 1
    return n


def test_faults_loss_latency_and_a_dropout_mid_maneuver(tmp_path):
    """30 % loss, 300 ms latency on both vehicles, vehicle 1 silent for 5 s during the
    maneuver: the loop keeps running, sends nothing stale, and recovers."""
    clean = runs.simulate("head_on", fast=True, record=False)
    t_engage = clean.engage_time_s
    faults = f"loss=0.3,latency=0.3,1.dropout={t_engage + 0.5}:5"
    r = runs.simulate("head_on", fast=True, faults=faults, seed=1, logs=tmp_path)
    assert r.stale_commands == 0
    assert r.sim["faults"]["1"]["silenced"] > 0 and r.sim["faults"]["1"]["lost"] > 0
    assert "clear_of_conflict" in r.states and r.states[-1] == "clear"  # it recovered
    assert r.achieved_miss_m >= r.required_miss_m
    n = _commands_never_from_stale_data(r.tlog, limit_s=1.0 + 0.3 + 0.05)
    assert n == r.commands_sent > 0


def test_malformed_and_foreign_datagrams_never_stop_the_loop(tmp_path):
    scenario = get("head_on")
    loop = AdvisoryLoop(scenario.config(), ["udpin:127.0.0.1:0"], fast=True)
    port = link_port(loop)
    proc = start_sim("head_on", f"udpout:127.0.0.1:{port}", faults="garbage=0.05")
    stop = threading.Event()

    def hostile():
        import random

        from link.mavlink import Identity, mavlink

        rnd = random.Random(5)
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        stranger = Identity(77, 1)
        while not stop.is_set():
            s.sendto(
                bytes(rnd.randrange(256) for _ in range(rnd.randrange(1, 300))), ("127.0.0.1", port)
            )
            s.sendto(b"\xfd\xff" + bytes(20), ("127.0.0.1", port))  # a truncated MAVLink 2 header
            hb = mavlink.MAVLink_heartbeat_message(2, 3, 0, 4, 4, 3)
            s.sendto(stranger.pack(hb), ("127.0.0.1", port))  # a system not in the pair
            time.sleep(0.01)

    th = threading.Thread(target=hostile, daemon=True)
    th.start()
    try:
        summary = loop.run(idle_timeout_s=30.0, stop=lambda: proc.poll() is not None)
    finally:
        stop.set()
        th.join(timeout=5)
        proc.wait(timeout=30)
    truth = json.loads(proc.stdout.read().strip().splitlines()[-1])
    d = summary.to_dict()
    assert d["link"]["malformed"] > 10 and d["link"]["foreign"] > 10
    assert "clear_of_conflict" in d["states"]
    assert truth["min_separation_m"] >= 50.0


@needs_mavproxy
def test_through_mavproxy_as_the_router(tmp_path):
    """sim → MAVProxy (headless, from PyPI) → pairadvisor run, in lockstep: the same decision
    as without the router, and MAVProxy's own tlog holds the encounter."""
    af = tmp_path / "airframes.toml"
    af.write_text(get("tie_break").airframe_toml())
    run, sim_out = run_through_mavproxy(tmp_path, "tie_break", af, tmp_path / "mavproxy.tlog")
    assert run.returncode == 0, run.stderr
    d = json.loads(run.stdout)
    truth = json.loads(sim_out.strip().splitlines()[-1])
    assert d["strategy"] == "LL" and d["tie_break"] is True
    assert d["stale_commands"] == 0
    assert truth["min_separation_m"] >= 50.0
    assert (tmp_path / "mavproxy.tlog").stat().st_size > 10_000
    received, lost = _loss_as_mavproxy_counts(tmp_path / "mavproxy.tlog")
    assert {1, 2, 250} <= set(received), received  # both vehicles and the advisor
    for sysid in (1, 2, 250):
        assert received[sysid] > 100 and lost[sysid] == 0, (sysid, received, lost)


def _loss_as_mavproxy_counts(tlog: Path) -> tuple[dict[int, int], dict[int, int]]:
    """Packets and lost packets per source system in a tlog, counted as pymavlink's
    ``mavfile.post_message`` (MAVProxy's link statistics) counts them: a gap in the sequence
    numbers of one (system, component) is that many packets lost."""
    m = mavutil.mavlink_connection(str(tlog))
    last: dict[tuple[int, int], int] = {}
    received: dict[int, int] = {}
    lost: dict[int, int] = {}
    while (msg := m.recv_match()) is not None:
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        if src in last:
            lost[src[0]] = lost.get(src[0], 0) + (msg.get_seq() - last[src] - 1) % 256
        last[src] = msg.get_seq()
        received[src[0]] = received.get(src[0], 0) + 1
    return received, {s: lost.get(s, 0) for s in received}


def test_mavsdk_sees_both_simulated_vehicles():
    """MAVSDK (its native API, from PyPI) connects to `pairadvisor sim`, finds both vehicles
    and reads their positions, which match the scenario's starts."""
    from mavsdk import Mavsdk
    from mavsdk.mavsdk import ComponentType, Configuration
    from mavsdk.plugins.telemetry import Telemetry, TelemetryError

    sim = start_sim("crossing_90", ANY_PORT, fast=False, duration=12.0)
    port = listening_port(sim)  # MAVSDK sends to it; its heartbeats tell the sim where it is
    m = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    try:
        m.add_any_connection(f"udpout://127.0.0.1:{port}")
        t0 = time.monotonic()
        while len(m.get_systems()) < 2 and time.monotonic() - t0 < 10:
            time.sleep(0.1)
        systems = {s.get_system_id(): s for s in m.get_systems()}
        assert set(systems) == {1, 2}
        tels = {k: Telemetry(s) for k, s in systems.items()}
        for t in tels.values():
            # denied, as by real ArduPilot: MAVSDK sends param3 = NaN, and ArduPilot refuses
            # SET_MESSAGE_INTERVAL when param3 is not zero (ArduPilot PR #28019; MAVSDK issue
            # #2742); the positions still come, at the default rate
            with pytest.raises(TelemetryError, match="COMMAND_DENIED"):
                t.set_rate_position(10.0)
        pos = {}
        while time.monotonic() - t0 < 12:
            pos = {k: t.position() for k, t in tels.items()}
            if all(math.isfinite(p.latitude_deg) for p in pos.values()):
                break
            time.sleep(0.1)
        sc = get("crossing_90")
        plane = sc.plane()
        for start in sc.starts:
            p = pos[start.sysid]
            n, e, _ = plane.to_ned(math.radians(p.latitude_deg), math.radians(p.longitude_deg), 0)
            # within the distance flown since the start
            assert math.hypot(n - start.north_m, e - start.east_m) <= start.speed_mps * 13.0
            assert p.absolute_altitude_m == pytest.approx(start.alt_m, abs=1.0)
    finally:
        sim.wait(timeout=30)
        m.destroy()


def test_eval_runs_random_encounters():
    p = cli("eval", "--n", "2", "--seed", "11", "--json", cwd=ROOT, timeout=300)
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert d["n"] == 2 and d["below_required"] == 0 and d["stale_commands"] == 0
    assert "eval [" in p.stderr  # the progress bar


def test_demo_cli(tmp_path):
    p = cli("demo", "--list")
    assert p.stdout.splitlines()[:-2] == [*NAMES, *MANY_NAMES]  # then the random lines
    p = cli(
        "demo",
        "--scenario",
        "tie_break",
        "--fast",
        "--json",
        cwd=tmp_path,
        env=env_without_logs_setting(),
    )
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    for k in (
        "scenario",
        "strategy",
        "tie_break",
        "unresolved_miss_m",
        "predicted_miss_m",
        "achieved_miss_m",
        "maneuver_time_s",
        "engage_time_s",
        "switches",
        "stale_commands",
        "cycle_ms_p50",
        "cycle_ms_p99",
        "recording",
    ):
        assert k in d
    assert d["recording"].startswith("logs/") and (tmp_path / d["recording"]).exists()
    bad = cli("demo", "--scenario", "nowhere", "--fast")
    assert bad.returncode != 0 and "unknown scenario" in bad.stderr
    bad = cli(
        "run", "--airframes", str(ROOT / "examples/airframes.toml"), "--mavlink", "serial:/dev/null"
    )
    assert bad.returncode != 0 and len(bad.stderr.strip().splitlines()) == 1
