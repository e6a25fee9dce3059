"""``run`` ends as asked: a bad ``--duration`` is one line and exit 2 (``nan`` never ended,
``-1`` ended at once with exit 0); SIGTERM / SIGINT while engaged give the vehicles back their
recovery mode and still print the summary."""

from __future__ import annotations

import json
import signal
import socket
import time

import pytest

from sim.scenarios import get

from rig import ANY_PORT, ROOT, cli, cli_process, listening_port, start_sim


@pytest.mark.parametrize("value", ["nan", "-1", "0", "inf", "abc"])
def test_bad_duration_is_one_line_and_exit_2(value, tmp_path):
    r = cli(
        "run",
        *("--airframes", str(ROOT / "examples" / "airframes.toml")),
        *("--mavlink", "udpin:127.0.0.1:0", f"--duration={value}"),
        timeout=20.0,
        cwd=tmp_path,
    )
    assert r.returncode == 2, (r.returncode, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "--duration" in lines[0] and "Traceback" not in r.stderr
    assert r.stdout == ""


def _statustexts(sock, until_s: float, want: str) -> list[str]:
    """STATUSTEXTs read from the ground-station socket until one contains ``want``."""
    from pymavlink.dialects.v20 import ardupilotmega as mav

    parser = mav.MAVLink(None)
    texts: list[str] = []
    deadline = time.monotonic() + until_s
    while time.monotonic() < deadline:
        sock.settimeout(max(0.01, deadline - time.monotonic()))
        try:
            data = sock.recv(65536)
        except TimeoutError:
            break
        for m in parser.parse_buffer(data) or []:
            if m.get_type() == "STATUSTEXT":
                texts.append(m.text)
                if want in m.text:
                    return texts
    return texts


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_stop_signal_while_engaged_gives_the_vehicles_back(sig, tmp_path):
    """A real ``run`` against a real simulator (real time, tie_break: engaged from the start,
    released 2.7 s later): the signal comes as soon as the ground station hears the engage
    announcement. The vehicles, taken to GUIDED (15) from AUTO (10), are asked back to their
    previous mode, the simulator says they are back in AUTO, and the summary is printed, exit
    0. Before: exit -15 (or a KeyboardInterrupt traceback), no summary, both left in GUIDED."""
    airframes = tmp_path / "tie_break.toml"
    airframes.write_text(get("tie_break").airframe_toml(), encoding="utf-8")
    gcs = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    gcs.bind(("127.0.0.1", 0))
    run = cli_process(
        "run",
        *("--airframes", str(airframes), "--mavlink", ANY_PORT, "--json"),
        *("--duration", "60", "--gcs", f"udpout:127.0.0.1:{gcs.getsockname()[1]}"),
        cwd=tmp_path,
    )
    sim = None
    try:
        port = listening_port(run)
        sim = start_sim("tie_break", f"udpout:127.0.0.1:{port}", fast=False, duration=20.0)
        texts = _statustexts(gcs, 20.0, " turn ")
        assert texts and " turn " in texts[-1], texts  # "PA V1 turn RIGHT, V2 turn ..."
        run.send_signal(sig)
        out, err = run.communicate(timeout=30)
        assert run.returncode == 0, err
        assert "Traceback" not in err
        d = json.loads(out)
        assert d["stopped_by"] == sig.name
        assert d["given_back"] == {"1": 10, "2": 10}, d["given_back"]
        assert "resolution" in d["states"] and d["release_time_s"] is None
        time.sleep(1.0)
        sim.send_signal(signal.SIGTERM)
        truth = json.loads(sim.communicate(timeout=30)[0])
    finally:
        gcs.close()
        for p in (run, sim):
            if p is not None and p.poll() is None:
                p.kill()
                p.wait(timeout=10)
    assert {k: v["mode"] for k, v in truth["vehicles"].items()} == {"1": 10, "2": 10}


def test_ctrl_c_in_a_terminal_keeps_the_recording(tmp_path):
    """Ctrl-C in a terminal sends SIGINT to the whole foreground process group: the loop and
    the recorder's own process (``RecorderProcess``) alike. The recorder ignores it and is
    closed by the loop as it stops: the summary names the recording, which rerun reads back
    with the engagement in it."""
    import os

    import rerun.chunk as rc

    airframes = tmp_path / "tie_break.toml"
    airframes.write_text(get("tie_break").airframe_toml(), encoding="utf-8")
    rrd = tmp_path / "flight.rrd"
    run = cli_process(
        "run",
        *("--airframes", str(airframes), "--mavlink", ANY_PORT, "--json"),
        *("--duration", "60", "--save", str(rrd)),
        cwd=tmp_path,
        own_group=True,
    )
    sim = None
    try:
        port = listening_port(run)
        sim = start_sim("tie_break", f"udpout:127.0.0.1:{port}", fast=False, duration=20.0)
        time.sleep(4.0)  # engaged at once, released 2.7 s later
        os.killpg(run.pid, signal.SIGINT)
        out, err = run.communicate(timeout=60)
    finally:
        for p in (run, sim):
            if p is not None and p.poll() is None:
                p.kill()
                p.wait(timeout=10)
    assert run.returncode == 0, err
    assert "Traceback" not in err, err
    d = json.loads(out)
    assert d["stopped_by"] == "SIGINT" and d["recording"] == str(rrd), d["recording"]
    texts = [
        str(v)
        for ch in rc.RrdReader(rrd).stream().to_chunks()
        if str(ch.entity_path) == "/events"
        for name, col in zip(
            ch.to_record_batch().schema.names, ch.to_record_batch().columns, strict=True
        )
        if name.endswith(":text")
        for v in col.to_pylist()
    ]
    assert any("engage" in t for t in texts), texts[:5]
