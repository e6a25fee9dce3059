"""MAVLink 2 signing as pymavlink, MAVProxy and ArduPilot do it: frames signed by pymavlink's
own ``setup_signing`` are accepted, the advisor's own are accepted by pymavlink's check, and
with signing required unsigned, MAVLink 1, wrong-key and replayed frames are rejected and
counted per reason. End to end over real UDP between real processes: a signed pair resolves
the encounter; a wrong key gets its frames rejected and no advisory built on them; a
simulator with a key ignores unsigned commands. The reference is pymavlink's implementation
(``MAVLink.signing``, ``check_signature``), not this project's code."""

from __future__ import annotations

import hashlib
import json
import socket
import subprocess
import time

import pytest

from link.mavlink import Identity, mavlink, mavutil
from link.modes import guided_mode
from link.pair import PairLink
from link.signing import Guard, SigningError, now_stamp, read_key, sign_outgoing
from pairadvisor.loop import AdvisoryLoop
from sim.scenarios import get

from rig import (
    ANY_PORT,
    EXE,
    cli,
    cli_process,
    link_port,
    listening_port,
    needs_mavproxy,
    start_sim,
)

KEY = bytes(range(32))
OTHER = bytes(range(1, 33))


def _pymavlink_sender(port: int, key: bytes | None, sysid: int = 1):
    """A pymavlink connection sending to ``port`` as ``sysid``, signing with ``key`` through
    pymavlink's own ``setup_signing`` (as MAVProxy's ``signing`` module calls it)."""
    conn = mavutil.mavlink_connection(
        f"udpout:127.0.0.1:{port}", source_system=sysid, source_component=1, dialect="ardupilotmega"
    )
    if key is not None:
        conn.setup_signing(key, sign_outgoing=True, link_id=7)
    return conn


def _heartbeat():
    return mavlink.MAVLink_heartbeat_message(1, 3, 0, 10, 0x80, 3)


def _position(boot_ms: int = 1000):
    return mavlink.MAVLink_global_position_int_message(
        boot_ms, 473977000, 85456000, 550000, 50000, 1800, 0, 0, 9000
    )


def _poll(link: PairLink, done, timeout_s: float = 3.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not done() and time.monotonic() < deadline:
        link.poll(0.05)


def test_required_signing_rejects_each_kind_of_bad_frame_and_counts_why():
    """Over UDP, with signing required: pymavlink-signed frames with the key are taken;
    unsigned MAVLink 2, MAVLink 1, another key's and a replayed frame are rejected, each
    counted under its reason (before: every one of them was taken as vehicle 1's)."""
    link = PairLink(["udpin:127.0.0.1:0"], [1, 2], clock=time.time)
    link.use_signing(KEY, require=True)
    port = int(link.listening()[0].rsplit(":", 1)[1])
    good, plain, wrong = (_pymavlink_sender(port, k) for k in (KEY, None, OTHER))
    v1 = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    v1.WIRE_PROTOCOL_VERSION = "1.0"
    raw = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        good.mav.send(_heartbeat())
        _poll(link, lambda: link.counts["received"] == 1)
        plain.mav.send(_position())
        wrong.mav.send(_position())
        raw.sendto(_position().pack(v1, force_mavlink1=True), ("127.0.0.1", port))
        data = _position(2000).pack(good.mav)
        good.write(data)
        good.write(data)  # the same bytes again, from the same address: a replay
        _poll(link, lambda: sum(link.counts["rejected"].values()) == 4)
        assert link.counts["rejected"] == {
            "unsigned": 1,
            "bad_signature": 1,
            "mavlink1": 1,
            "replay": 1,
        }
        assert link.counts["received"] == 2  # the HEARTBEAT and the first copy
        assert link.vehicles[1].counts == {"HEARTBEAT": 1, "GLOBAL_POSITION_INT": 1}
        assert link.counts["malformed"] == 0
    finally:
        for c in (good, plain, wrong):
            c.close()
        raw.close()
        link.close()


def test_what_the_advisor_signs_passes_pymavlinks_own_check():
    """Packets packed by a signing ``Identity`` are accepted by a pymavlink parser holding the
    key and refused ("Invalid signature") by one holding another key."""
    me = Identity(250, 191)
    sign_outgoing(me.mav, KEY, link_id=3)
    packets = [me.pack(_heartbeat()) for _ in range(3)]
    assert all(p[2] & 0x01 and len(p) == 12 + 9 + 13 for p in packets)
    ok = mavlink.MAVLink(None)
    ok.signing.secret_key = KEY
    ok.signing.timestamp = now_stamp() - 100
    assert [m.get_type() for p in packets for m in ok.parse_buffer(p)] == ["HEARTBEAT"] * 3
    bad = mavlink.MAVLink(None)
    bad.signing.secret_key = OTHER
    with pytest.raises(mavlink.MAVError, match="Invalid signature"):
        bad.decode(bytearray(packets[0]))


def test_a_forged_future_timestamp_does_not_make_the_genuine_stream_look_replayed():
    """A frame with a wrong signature and a timestamp a year ahead is rejected without
    touching its stream: the genuine frames that follow are still accepted (pymavlink's own
    check records the timestamp before checking the signature and would refuse them)."""
    g = Guard(KEY, require=True)
    sender = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    sign_outgoing(sender, KEY, link_id=0)
    forger = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    sign_outgoing(forger, OTHER, link_id=0)
    forger.signing.timestamp = now_stamp() + 365 * 86400 * 100_000
    assert g.check(_heartbeat().pack(forger)) == "bad_signature"
    assert g.check(_heartbeat().pack(sender)) is None
    ref = mavlink.MAVLink(None)
    ref.signing.secret_key = KEY
    ref.signing.timestamp = now_stamp()
    assert not ref.check_signature(bytearray(_heartbeat().pack(forger)), 1, 1)
    with pytest.raises(mavlink.MAVError):  # pymavlink's: the genuine stream is now blinded
        ref.decode(bytearray(_heartbeat().pack(sender)))


def test_a_stream_that_starts_more_than_a_minute_in_the_past_is_a_replay():
    g = Guard(KEY)
    old = mavlink.MAVLink(None, srcSystem=2, srcComponent=1)
    sign_outgoing(old, KEY)
    old.signing.timestamp = now_stamp() - 120 * 100_000
    old.signing.sign_outgoing = True
    packet = _heartbeat().pack(old)  # packed directly: not re-stamped by Identity
    assert g.check(packet) == "replay"


def test_a_key_file_of_the_wrong_size_is_one_line_and_exit_2(tmp_path):
    short = tmp_path / "short.key"
    short.write_bytes(bytes(31))
    with pytest.raises(SigningError, match="31 bytes"):
        read_key(short)
    airframes = tmp_path / "a.toml"
    airframes.write_text(get("crossing_90").airframe_toml(), encoding="utf-8")
    r = cli(
        "run", "--airframes", str(airframes), "--mavlink", ANY_PORT, "--signing-key", str(short)
    )
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.strip().splitlines() == [
        f"pairadvisor: error: signing key {short}: 31 bytes; a MAVLink signing key is exactly 32"
    ]
    r = cli("run", "--airframes", str(airframes), "--mavlink", ANY_PORT, "--require-signing")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_the_airframe_files_link_table_names_the_key_beside_it(tmp_path):
    from advisor.errors import ConfigError
    from advisor.formats.airframe_file import load_config

    text = get("crossing_90").airframe_toml()
    (tmp_path / "a.toml").write_text(text + '\n[link]\nsigning_key = "k.bin"\n', "utf-8")
    assert load_config(tmp_path / "a.toml").signing_key_file == str(tmp_path / "k.bin")
    (tmp_path / "b.toml").write_text(text + "\n[link]\nsigning_key = 3\n", "utf-8")
    with pytest.raises(ConfigError, match=r"\[link\].*signing_key must be a file name"):
        load_config(tmp_path / "b.toml")
    (tmp_path / "c.toml").write_text(text + '\n[link]\nkey = "k"\n', "utf-8")
    with pytest.raises(ConfigError, match="unknown key 'key'"):
        load_config(tmp_path / "c.toml")


# --- end to end: real processes over real UDP ------------------------------------------


def test_a_signed_pair_resolves_the_encounter(tmp_path):
    """``demo --fast --signing-key K --require-signing``: the simulator (its own process, the
    same key) and the advisor sign everything, nothing is rejected either way, and the pair
    passes beyond the required miss."""
    key = tmp_path / "k.key"
    key.write_bytes(KEY)
    r = cli(
        "demo",
        *("--scenario", "crossing_90", "--fast", "--json"),
        *("--signing-key", str(key), "--require-signing"),
        cwd=tmp_path,
        timeout=240,
    )
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    det = d["details"]
    assert det["engagements"] >= 1 and det["commands_sent"] > 0
    assert d["achieved_miss_m"] >= det["required_miss_m"]
    assert det["link"]["rejected"] == dict.fromkeys(
        ("unsigned", "bad_signature", "mavlink1", "replay"), 0
    )
    assert det["sim"]["counts"]["rejected"] == det["link"]["rejected"]
    assert det["link"]["received"] > 1000


def test_a_wrong_key_is_rejected_and_no_advisory_is_built_on_it(tmp_path):
    """The simulator signs with another key (real time, 6 s): every frame it sends is
    rejected as bad_signature, no vehicle state exists, nothing is commanded."""
    mine, theirs = tmp_path / "mine.key", tmp_path / "theirs.key"
    mine.write_bytes(KEY)
    theirs.write_bytes(OTHER)
    airframes = tmp_path / "a.toml"
    airframes.write_text(get("crossing_90").airframe_toml(), encoding="utf-8")
    run = cli_process(
        *("run", "--airframes", str(airframes), "--mavlink", ANY_PORT, "--json"),
        *("--duration", "5", "--signing-key", str(mine), "--require-signing"),
        cwd=tmp_path,
    )
    sim = None
    try:
        port = listening_port(run)
        sim = start_sim(
            "crossing_90",
            f"udpout:127.0.0.1:{port}",
            "--signing-key",
            str(theirs),
            fast=False,
            duration=6.0,
        )
        out, err = run.communicate(timeout=60)
        sim.communicate(timeout=60)
    finally:
        for p in (run, sim):
            if p is not None and p.poll() is None:
                p.kill()
    assert run.returncode == 3, err  # nothing accepted: received 0 (issue 13: exit 3)
    d = json.loads(out)
    d = d.get("details", d) | d
    rejected = d["link"]["rejected"]
    assert rejected["bad_signature"] > 20, rejected  # its default rates: nothing was asked
    assert d["link"]["received"] == 0 and d["commands_sent"] == 0 and not d["states"], d


def test_a_simulator_with_a_key_ignores_unsigned_commands(tmp_path):
    """The advisor without a key (lockstep crossing_90): it hears the signed telemetry and
    commands, but the simulator acts on no unsigned command, as ArduPilot with a key: its
    vehicles never enter GUIDED and the rejected frames are counted there."""
    sc = get("crossing_90")
    loop = AdvisoryLoop(sc.config(), ["udpin:127.0.0.1:0"], fast=True)
    sim = start_sim(sc.name, f"udpout:127.0.0.1:{link_port(loop)}", "--signing-key", "/dev/null")
    out, err = sim.communicate(timeout=30)
    assert sim.returncode == 2 and "0 bytes" in err  # a key file of the wrong size: refused
    key_file = tmp_path / "k.key"
    key_file.write_bytes(KEY)
    sim = start_sim(sc.name, f"udpout:127.0.0.1:{link_port(loop)}", "--signing-key", str(key_file))
    try:
        summary = loop.run(idle_timeout_s=30.0, stop=lambda: sim.poll() is not None)
        out, err = sim.communicate(timeout=60)
    finally:
        if sim.poll() is None:
            sim.kill()
        loop.link.close()
    assert sim.returncode == 0, err
    truth = json.loads(out.strip().splitlines()[-1])
    assert summary.engagements >= 1 and summary.commands_sent > 0
    assert truth["counts"]["rejected"]["unsigned"] > summary.commands_sent // 2
    guided = {s: guided_mode(sc.config().airframe_of(s).kind) for s in sc.config().vehicles}
    assert all(v["mode"] != guided[int(k)] for k, v in truth["vehicles"].items()), truth


@needs_mavproxy
def test_signed_through_mavproxy_with_the_same_key(tmp_path):
    """sim (key K) → MAVProxy (``signing key PASSPHRASE``, K = SHA-256 of it, checking what its
    master sends) → ``run --signing-key K --require-signing``: the encounter is resolved and no
    frame of the vehicles is rejected on the way (MAVProxy's own unsigned HEARTBEATs on its
    output may be: they are not the vehicles')."""
    passphrase = "pairadvisor-test"
    key = tmp_path / "k.key"
    key.write_bytes(hashlib.sha256(passphrase.encode()).digest())
    airframes = tmp_path / "a.toml"
    airframes.write_text(get("crossing_90").airframe_toml(), encoding="utf-8")
    run = cli_process(
        *("run", "--airframes", str(airframes), "--fast", "--json", "--mavlink", ANY_PORT),
        *("--signing-key", str(key), "--require-signing"),
        cwd=tmp_path,
    )
    sim = start_sim("crossing_90", ANY_PORT, "--signing-key", str(key))
    mp = None
    try:
        run_port, sim_port = listening_port(run), listening_port(sim)
        mp = subprocess.Popen(
            [
                str(EXE.parent / "mavproxy.py"),
                f"--master=udpout:127.0.0.1:{sim_port}",
                f"--out=udpout:127.0.0.1:{run_port}",
                *("--daemon", f"--state-basedir={tmp_path}", "--streamrate=-1"),
                "--default-modules=signing",
                f"--cmd=signing key {passphrase}",
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            cwd=tmp_path,
        )
        out, err = run.communicate(timeout=240)
        sim_out, _ = sim.communicate(timeout=60)
    finally:
        for p in (run, sim, mp):
            if p is not None and p.poll() is None:
                p.terminate()
                p.wait(timeout=10)
    assert run.returncode == 0, err
    d = json.loads(out)
    d = d.get("details", d) | d
    truth = json.loads(sim_out.strip().splitlines()[-1])
    assert d["strategy"] is not None and d["commands_sent"] > 0
    assert truth["min_separation_m"] >= get("crossing_90").config().alerting.required_miss_m
    rejected = d["link"]["rejected"]
    assert rejected["bad_signature"] == rejected["replay"] == rejected["mavlink1"] == 0, rejected
    assert truth["counts"]["rejected"]["bad_signature"] == 0, truth["counts"]


def test_the_key_of_the_airframe_file_is_used_unless_one_is_given(tmp_path):
    """``[link] signing_key`` (relative to the airframe file) when no ``--signing-key``; the
    command line's wins; required without either is refused in one line."""
    from advisor.errors import AdvisorError
    from advisor.formats.airframe_file import load_config
    from pairadvisor.trust import Signing, Trust

    (tmp_path / "k.bin").write_bytes(KEY)
    (tmp_path / "other.bin").write_bytes(OTHER)
    text = get("crossing_90").airframe_toml()
    (tmp_path / "a.toml").write_text(text + '\n[link]\nsigning_key = "k.bin"\n', "utf-8")
    config = load_config(tmp_path / "a.toml")
    assert Trust.of(config, None).key == KEY
    assert Trust.of(config, Signing(str(tmp_path / "other.bin"))).key == OTHER
    link = PairLink(["udpin:127.0.0.1:0"], sorted(config.vehicles), clock=time.time)
    try:
        Trust.of(config, Signing(require=True)).apply(link)
        assert link.guard is not None and link.guard.require and link.me.mav.signing.sign_outgoing
        assert {v.kind for v in link.vehicles.values()} == {"fixed_wing"}
    finally:
        link.close()
    (tmp_path / "b.toml").write_text(text, "utf-8")
    with pytest.raises(AdvisorError, match="--require-signing needs a key"):
        Trust.of(load_config(tmp_path / "b.toml"), Signing(require=True))
