"""What the operator hears when the advisor cannot help, and what tells others it is there:
refusals counted by reason (none crowded out), a refusal in front of a conflict said once in
words, COLLISION with threat NONE when the conflict ends, the advisor's own HEARTBEAT (never
taken for a vehicle), and the lockstep marker replay recognises a lockstep run by.

The encounter: a trainer at 18 m/s head-on with a quadcopter at 4 m/s (speed ratio 0.22,
outside the supported [0.25, 4]): a conflict the advisor refuses, every cycle. Real
processes and sockets on 127.0.0.1; the simulator runs in a thread of this process."""

from __future__ import annotations

import json
import re
import socket
import threading
import time
from itertools import pairwise
from pathlib import Path

import pytest

from advisor.formats.tlog import TlogWriter, open_tlog, packet_msgid
from advisor.physical.advisory import Advisory, AlertState
from advisor.physical.encounter import too_slow_reason
from advisor.synthesis.domain import SPEED_RATIO_MESSAGE
from link.announce import heartbeat, is_lockstep_marker, lockstep_marker
from link.logread import TlogMessages, survey, vehicles_in
from link.mavlink import Identity, mavlink
from link.pair import OWN_SYSID
from link.telemetry import LinkVehicle, decode
from pairadvisor.announcements import no_advisory_text
from pairadvisor.loop import AdvisoryLoop
from pairadvisor.refusals import Refusals
from pairadvisor.replay import replay
from sim.scenarios import Scenario, Start, get
from sim.server import SimServer

from rig import ANY_PORT, cli_process, listening_port

DURATION_S = 40.0
SLOW_QUAD = Scenario(
    "slow_quad",
    "trainer (18 m/s) head-on with a quadcopter (4 m/s): speed ratio 0.22",
    (Start(1, "trainer", 0.0, 0.0, 0.0, 18.0), Start(2, "quad", 22.0 * 25, 12.0, 180.0, 4.0)),
    duration_s=DURATION_S,
)


class Listener:
    """A ground station's UDP socket: every MAVLink message that arrives, in order."""

    def __init__(self):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.2)
        self.port = self.sock.getsockname()[1]
        self.got: list = []
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._listen, daemon=True)
        self.thread.start()

    def _listen(self) -> None:
        parser = mavlink.MAVLink(None)
        while not self.stop.is_set():
            try:
                data, _ = self.sock.recvfrom(65535)
            except TimeoutError:
                continue
            self.got.extend((time.monotonic(), m) for m in parser.parse_buffer(data) or [])

    def close(self) -> list:
        time.sleep(0.3)
        self.stop.set()
        self.thread.join(timeout=5)
        self.sock.close()
        return [m for _, m in self.got]


@pytest.fixture(scope="module")
def refused_run(tmp_path_factory):
    """``pairadvisor run --fast --json --gcs`` against the slow-quad encounter in lockstep:
    (the run's JSON, what the ground station got, the run's tlog)."""
    tmp = tmp_path_factory.mktemp("refused")
    af = tmp / "airframes.toml"
    af.write_text(SLOW_QUAD.airframe_toml())
    gcs = Listener()
    run = cli_process(
        "run",
        *("--airframes", str(af), "--fast", "--json", "--mavlink", ANY_PORT),
        *("--gcs", f"udpout:127.0.0.1:{gcs.port}"),
        cwd=tmp,
    )
    sim = SimServer(SLOW_QUAD, [f"udpout:127.0.0.1:{listening_port(run)}"], fast=True)
    truth: dict = {}
    th = threading.Thread(target=lambda: truth.update(sim.run(DURATION_S)), daemon=True)
    th.start()
    try:
        out, err = run.communicate(timeout=180)
    finally:
        if run.poll() is None:
            run.kill()
        got = gcs.close()
        th.join(timeout=30)
    assert run.returncode == 0, err
    assert truth["duration_s"] == pytest.approx(DURATION_S)
    d = json.loads(out)
    return d, got, tmp / d["tlog"]


def _speed_ratio(refusals: dict) -> tuple[str, dict]:
    hits = [(k, r) for k, r in refusals.items() if k.startswith("speed ratio")]
    assert len(hits) == 1, refusals
    return hits[0]


def test_every_speed_ratio_refusal_is_counted_in_conflict(refused_run):
    d, _, _ = refused_run
    assert "traffic" in d["states"]
    key, r = _speed_ratio(d["refusals"])
    assert "#" in key and "0.2222" not in key  # the reason, its numbers generalised
    assert r["message"].startswith("speed ratio 0.2222")
    assert r["count"] > 100 and r["in_conflict"] == r["count"]  # every cycle, not the first 20
    assert r["last_s"] - r["first_s"] == pytest.approx((r["count"] - 1) * 0.1, abs=1e-6)
    assert any(e.startswith("speed ratio 0.2222") for e in d["errors"])


def test_a_refusal_in_front_of_a_conflict_is_said_once_and_the_threat_cleared(refused_run):
    _, got, _ = refused_run
    texts = [m for m in got if m.get_type() == "STATUSTEXT"]
    said = [m for m in texts if m.text.startswith("PA no advisory")]
    assert len(said) == 1, [m.text for m in texts]  # once per onset, not once per cycle
    assert said[0].text == "PA no advisory V1-V2: speed ratio 0.22"
    assert said[0].severity == mavlink.MAV_SEVERITY_WARNING
    for sysid in (1, 2):  # COLLISION about each vehicle: the threat, then NONE once
        levels = [m.threat_level for m in got if m.get_type() == "COLLISION" and m.id == sysid]
        low, none = mavlink.MAV_COLLISION_THREAT_LEVEL_LOW, mavlink.MAV_COLLISION_THREAT_LEVEL_NONE
        assert levels == [low, none], (sysid, levels)
    seqs = [m.get_seq() for m in got]  # the heartbeats share the link's sequence: no gaps
    assert seqs == [i % 256 for i in range(len(seqs))]


def test_the_advisor_heartbeats_on_its_clock_as_no_vehicle(refused_run):
    _, got, tlog = refused_run
    beats = [m for m in got if m.get_type() == "HEARTBEAT"]
    assert all(m.get_srcSystem() == OWN_SYSID for m in beats)
    assert {(m.type, m.autopilot) for m in beats} == {
        (mavlink.MAV_TYPE_ONBOARD_CONTROLLER, mavlink.MAV_AUTOPILOT_INVALID)
    }
    assert {m.get_srcComponent() for m in beats} == {mavlink.MAV_COMP_ID_ONBOARD_COMPUTER}
    # lockstep: one per second of the simulator's clock (every 10 ticks), whatever the wall did
    assert abs(len(beats) - DURATION_S) <= 1, len(beats)
    logged = [
        e.time_s
        for e in TlogMessages(tlog, msgids={mavlink.MAVLINK_MSG_ID_HEARTBEAT})
        if e.sysid == OWN_SYSID
    ]
    assert len(logged) == 2 * len(
        beats
    )  # the tlog has what goes out: the vehicles' link and the GCS's
    # and nothing takes it for a vehicle: not the log survey, nor replay
    assert set(vehicles_in(tlog, want=3)) == {1, 2}
    assert set(survey(tlog, own_sysid=0).vehicles) == {1, 2}


def test_a_real_time_heartbeat_is_1_hz_standby_without_vehicles(tmp_path):
    gcs = Listener()
    loop = AdvisoryLoop(get("head_on").config(), [ANY_PORT], gcs=f"udpout:127.0.0.1:{gcs.port}")
    loop.run(3.5)
    got = gcs.got[:]
    gcs.close()
    beats = [(t, m) for t, m in got if m.get_type() == "HEARTBEAT"]
    assert 3 <= len(beats) <= 5, len(beats)
    assert {m.system_status for _, m in beats} == {mavlink.MAV_STATE_STANDBY}
    gaps = [b[0] - a[0] for a, b in pairwise(beats)]
    assert all(0.8 < g < 1.3 for g in gaps), gaps
    seqs = [m.get_seq() for _, m in got]
    assert seqs == list(range(len(seqs)))


def test_the_advisors_heartbeat_is_not_a_vehicle_for_the_link_or_the_simulator():
    me = Identity(OWN_SYSID, mavlink.MAV_COMP_ID_ONBOARD_COMPUTER)
    msg = mavlink.MAVLink(None).decode(bytearray(me.pack(heartbeat(True))))
    v = LinkVehicle(OWN_SYSID)  # even under a vehicle's id it is no autopilot's heartbeat
    before = v.last_heartbeat
    decode(v, msg, 1.0)
    assert v.last_heartbeat == before and v.custom_mode is None and v.armed is None
    sim_vehicle = SLOW_QUAD.vehicles()[0]
    mode = sim_vehicle.mode
    assert sim_vehicle.handle(msg, 0.0) == [] and sim_vehicle.mode == mode


def _without_marker(src: Path, dst: Path) -> None:
    marker_id = mavlink.MAVLINK_MSG_ID_NAMED_VALUE_INT
    with open_tlog(src) as reader, dst.open("wb") as f:
        w = TlogWriter(f)
        for t, packet in reader:
            if packet_msgid(packet) != marker_id:
                w.write(t, packet)


def test_replay_knows_the_lockstep_run_by_its_marker_only(refused_run, tmp_path):
    d, _, tlog = refused_run
    marks = [e for e in TlogMessages(tlog) if is_lockstep_marker(e.msg)]
    assert len(marks) == 1 and marks[0].sysid == OWN_SYSID
    r = replay(tlog, config=SLOW_QUAD.config(), out=tmp_path / "r.rrd")
    assert r.clock == "lockstep ticks" and r.states == d["states"]
    key, live = _speed_ratio(d["refusals"])
    assert r.refused[key] == live["count"]  # one implementation counts both, cycle for cycle
    assert r.refusals[key]["in_conflict"] == live["in_conflict"]
    # the same log without the marker: TIMESYNC answers with tc1 == ts1 are no longer a mark
    bare = tmp_path / "bare.tlog"
    _without_marker(tlog, bare)
    answers = [
        e
        for e in TlogMessages(bare, msgids={mavlink.MAVLINK_MSG_ID_TIMESYNC})
        if e.sysid == OWN_SYSID and abs(e.msg.tc1 - e.msg.ts1) <= 1000
    ]
    assert len(answers) > 100
    b = replay(bare, config=SLOW_QUAD.config(), out=tmp_path / "b.rrd")
    assert b.clock == "every 0.1 s of log time"


def test_refusals_keep_every_reason_however_many_came_first():
    r = Refusals()
    for i in range(5000):
        r.note("ground speed # m/s", f"ground speed {0.01 + i * 1e-6:.4g} m/s", i * 0.1, error=True)
    r.note("speed ratio #", "speed ratio 0.43", 600.0, conflict=True, error=True)
    r.note("speed ratio #", "speed ratio 0.42", 600.1, conflict=True, error=True)
    assert r.counts() == {"ground speed # m/s": 5000, "speed ratio #": 2}
    assert r.errors() == ["ground speed 0.01 m/s", "speed ratio 0.43"]
    assert r.to_dict()["speed ratio #"] == {
        "count": 2,
        "first_s": 600.0,
        "last_s": 600.1,
        "message": "speed ratio 0.42",
        "in_conflict": 2,
    }
    assert r.total() == 5002


def test_lockstep_marker_round_trip():
    me = Identity(OWN_SYSID, mavlink.MAV_COMP_ID_ONBOARD_COMPUTER)
    msg = mavlink.MAVLink(None).decode(bytearray(me.pack(lockstep_marker())))
    assert is_lockstep_marker(msg)
    assert re.fullmatch(r"PA_LOCK", msg.name)


@pytest.mark.parametrize(
    ("error", "stale", "text"),
    [
        (SPEED_RATIO_MESSAGE.format(nu=0.4321), (), "PA no advisory V1-V2: speed ratio 0.43"),
        (too_slow_reason(2, 0.31), (), "PA no advisory V1-V2: V2 too slow (0.31 m/s)"),
        (None, (2,), "PA no advisory V1-V2: stale data from V2"),
        ("vehicle 1: ground speed 120 m/s is not plausible", (), None),
    ],
)
def test_the_no_advisory_words_fit_a_statustext(error, stale, text):
    adv = Advisory(0.0, AlertState.TRAFFIC, error=error, stale=stale)
    said = no_advisory_text(adv, [2, 1])
    assert len(said) <= 50
    if text is None:  # anything else: the advisory's own words, cut to fit
        assert said == ("PA no advisory V1-V2: " + error)[:50]
    else:
        assert said == text
