"""The live console of ``run`` and ``demo`` (issue 13), through the real executable: once per
event on stderr, never per cycle, timed like the summary; and a ``run`` that receives nothing
says so, and exits 3 with ``received 0`` in its summary."""

from __future__ import annotations

import collections
import itertools
import json
import re
import signal
import time

from sim.scenarios import get

from rig import ANY_PORT, ROOT, cli, cli_process, listening_port, start_sim

_LINE = re.compile(r"^t = +(-?\d+\.\d) s  (.*)$")


def _console(stderr: str) -> list[tuple[float, str]]:
    """The console's lines of ``stderr``: (t s, text)."""
    return [(float(m.group(1)), m.group(2)) for x in stderr.splitlines() if (m := _LINE.match(x))]


def _run_against_sim(tmp_path, scenario: str, *run_args: str):
    """``run --fast`` (text summary) against the lockstep simulator: (run, its stderr)."""
    airframes = tmp_path / f"{scenario}.toml"
    airframes.write_text(get(scenario).airframe_toml(), encoding="utf-8")
    run = cli_process(
        "run", "--airframes", str(airframes), "--fast", "--mavlink", ANY_PORT, *run_args,
        cwd=tmp_path,
    )  # fmt: skip
    sim = None
    try:
        port = listening_port(run)
        sim = start_sim(scenario, f"udpout:127.0.0.1:{port}")
        out, err = run.communicate(timeout=120)
        sim.communicate(timeout=60)
    finally:
        for p in (run, sim):
            if p is not None and p.poll() is None:
                p.kill()
                p.wait(timeout=10)
    assert run.returncode == 0, err
    return out, err


def test_run_against_sim_prints_each_event_once(tmp_path):
    """crossing_90 in lockstep (900 cycles): both vehicles detected from their HEARTBEAT
    ("vehicle 2: fixed-wing, AUTO"), one engage line with the strategy in words (RL: the
    simulator's expected answer for a 90° crossing from the left, ``sim.scenarios``), one
    release, the mode changes to GUIDED and back; a few dozen lines in all, none per cycle; the
    engage time is the summary's. Before: ``run`` printed nothing but its "listening" line."""
    out, err = _run_against_sim(tmp_path, "crossing_90")
    lines = _console(err)
    texts = [t for _, t in lines]
    assert "vehicle 1: fixed-wing, AUTO" in texts and "vehicle 2: fixed-wing, AUTO" in texts
    engage = [(t, x) for t, x in lines if x.startswith("ENGAGE")]
    assert len(engage) == 1, texts
    assert re.fullmatch(
        r"ENGAGE RL: vehicle 1 turns RIGHT, vehicle 2 turns LEFT · predicted \d+ m", engage[0][1]
    ), engage
    assert sum(x.startswith("RELEASE 1-2: clear_of_conflict") for x in texts) == 1, texts
    assert "vehicle 1: mode AUTO -> GUIDED" in texts and "vehicle 2: mode GUIDED -> AUTO" in texts
    cycles = int(re.search(r"over (\d+) cycles", out).group(1))
    assert cycles > 500 and len(lines) <= 40, (cycles, len(lines))
    assert max(collections.Counter(texts).values()) <= 3, collections.Counter(texts)
    # the same clock as the summary: "engaged at t = 33.8 s" and "t =   33.8 s  ENGAGE"
    summary_t = float(re.search(r"engaged at t = (\d+\.\d) s", out).group(1))
    assert engage[0][0] == summary_t
    said = int(re.search(r"predicted (\d+) m", engage[0][1]).group(1))
    assert abs(float(re.search(r"predicted (\d+\.\d) m", out).group(1)) - said) <= 0.5


def test_quiet_silences_the_console(tmp_path):
    """``--quiet``: no console line, the summary as ever; and the run keeps the airframe file
    it was given beside its tlog (``FILE.toml``, the same text)."""
    rrd = tmp_path / "quiet.rrd"
    out, err = _run_against_sim(tmp_path, "head_on", "--quiet", "--save", str(rrd))
    assert _console(err) == [], err
    assert "strategy   " in out and "engaged at t = " in out
    assert rrd.with_suffix(".tlog").stat().st_size > 1000
    kept = rrd.with_suffix(".toml").read_text(encoding="utf-8")
    assert kept == (tmp_path / "head_on.toml").read_text(encoding="utf-8")


def test_demo_console_and_summary_share_the_clock(tmp_path):
    """``demo --fast`` in text mode: the console's engage line at the summary's time, from the
    simulator's epoch."""
    p = cli("demo", "--fast", "--scenario", "head_on", "--save", str(tmp_path / "h.rrd"))
    assert p.returncode == 0, p.stderr
    lines = _console(p.stderr)
    engage = [(t, x) for t, x in lines if x.startswith("ENGAGE")]
    assert len(engage) == 1 and " turns " in engage[0][1], lines
    assert engage[0][0] == float(re.search(r"engaged at t = (\d+\.\d) s", p.stdout).group(1))
    assert any(x == "vehicle 1: fixed-wing, AUTO" for _, x in lines)


def test_nothing_arriving_is_said_and_exits_3(tmp_path):
    """``run`` on a port nobody sends to, for 7 s: after 5 s one line naming the port, and at
    the end ``received   0`` and exit 3. Before: silence, "strategy   none: no resolution was
    needed" and exit 0."""
    airframes = str(ROOT / "examples" / "airframes.toml")
    t0 = time.monotonic()
    p = cli("run", "--airframes", airframes, "--mavlink", ANY_PORT, "--duration", "7",
            cwd=tmp_path, timeout=60)  # fmt: skip
    assert time.monotonic() - t0 < 30
    assert p.returncode == 3, (p.returncode, p.stderr)
    port = re.search(r"listening on udpin:127\.0\.0\.1:(\d+)", p.stderr).group(1)
    said = [x for _, x in _console(p.stderr)]
    assert said == [
        f"nothing received on udpin:127.0.0.1:{port} for 5 s "
        "— is the vehicle's output pointed here?"
    ], p.stderr
    t_said = _console(p.stderr)[0][0]
    assert 4.9 <= t_said <= 6.0
    assert "received   0 messages" in p.stdout
    assert "no resolution was needed" not in p.stdout
    assert "nothing was received" in p.stdout


def test_ctrl_c_without_duration_prints_the_summary(tmp_path):
    """Issue 12 kept: SIGINT to a ``run`` without ``--duration`` (nothing sending, ``--json``,
    ``--quiet``): no traceback, the JSON summary with ``received`` 0 and ``stopped_by``
    SIGINT, exit 3 (nothing was received)."""
    airframes = str(ROOT / "examples" / "airframes.toml")
    run = cli_process("run", "--airframes", airframes, "--mavlink", ANY_PORT, "--json",
                      "--quiet", cwd=tmp_path)  # fmt: skip
    try:
        listening_port(run)
        time.sleep(6.0)  # past the 5 s of "nothing received": --quiet keeps it unsaid
        run.send_signal(signal.SIGINT)
        out, err = run.communicate(timeout=30)
    finally:
        if run.poll() is None:
            run.kill()
            run.wait(timeout=10)
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert _console(err) == [], err
    d = json.loads(out)
    assert d["stopped_by"] == "SIGINT" and d["link"]["received"] == 0
    assert run.returncode == 3


def test_rejected_frames_are_said_at_most_once_per_5_s(tmp_path):
    """``run --require-signing`` against a simulator that does not sign (real time, 8 s):
    every frame rejected as unsigned (its HEARTBEATs, ~80); the console says so on a line at
    most every 5 s (two or three lines, each counting the new ones), and that nothing was
    accepted, not that nothing arrived. Exit 3: nothing was received."""
    airframes = tmp_path / "c90.toml"
    airframes.write_text(get("crossing_90").airframe_toml(), encoding="utf-8")
    key = tmp_path / "k.key"
    key.write_bytes(bytes(range(32)))
    run = cli_process("run", "--airframes", str(airframes), "--mavlink", ANY_PORT,
                      "--duration", "8", "--signing-key", str(key), "--require-signing",
                      "--json", cwd=tmp_path)  # fmt: skip
    sim = None
    try:
        port = listening_port(run)
        sim = start_sim("crossing_90", f"udpout:127.0.0.1:{port}", fast=False, duration=12.0)
        out, err = run.communicate(timeout=60)
    finally:
        for p in (run, sim):
            if p is not None and p.poll() is None:
                p.kill()
                p.wait(timeout=10)
    assert run.returncode == 3, err
    d = json.loads(out)
    rejected = d["link"]["rejected"]["unsigned"]
    assert rejected > 20, d["link"]  # its HEARTBEATs: no stream is asked of a vehicle unseen
    lines = _console(err)
    said = [(t, x) for t, x in lines if x.startswith("link: ") and "rejected (unsigned)" in x]
    assert 1 <= len(said) <= 3, lines
    assert all(b[0] - a[0] >= 5.0 - 0.11 for a, b in itertools.pairwise(said)), said
    totals = [int(re.search(r"\((\d+) in all\)", x).group(1)) for _, x in said]
    assert totals == sorted(totals) and totals[-1] <= rejected
    nothing = [x for _, x in lines if x.startswith("nothing ")]
    assert len(nothing) == 1 and nothing[0].startswith("nothing accepted on udpin:"), lines


def test_a_silent_vehicle_is_said_once_and_its_return(tmp_path):
    """Lockstep head_on with vehicle 1 silent for 6 s from t = 5 s (``1.dropout=5:6``): one
    line when its data goes stale (at the onset, about 1 s old), one when nothing at all has
    been heard for 3 s, one when it is fresh again; nothing per cycle, nothing about
    vehicle 2."""
    airframes = tmp_path / "head_on.toml"
    airframes.write_text(get("head_on").airframe_toml(), encoding="utf-8")
    run = cli_process("run", "--airframes", str(airframes), "--fast", "--mavlink", ANY_PORT,
                      cwd=tmp_path)  # fmt: skip
    sim = None
    try:
        port = listening_port(run)
        sim = start_sim("head_on", f"udpout:127.0.0.1:{port}", faults="1.dropout=5:6")
        _, err = run.communicate(timeout=120)
        sim.communicate(timeout=60)
    finally:
        for p in (run, sim):
            if p is not None and p.poll() is None:
                p.kill()
                p.wait(timeout=10)
    lines = _console(err)
    stale = [(t, x) for t, x in lines if x.startswith("vehicle 1: ") and "(stale)" in x]
    silent = [(t, x) for t, x in lines if x.startswith("vehicle 1: silent for ")]
    fresh = [(t, x) for t, x in lines if x == "vehicle 1: fresh data again"]
    assert len(stale) == 1 and len(silent) == 1 and len(fresh) == 1, lines
    assert 5.0 < stale[0][0] < 7.5 and 11.0 <= fresh[0][0] < 12.5, (stale, fresh)
    assert 8.0 <= silent[0][0] < 8.5, silent  # nothing heard for 3 s: from t = 5 s
    assert not any(x.startswith("vehicle 2: ") and "(stale)" in x for _, x in lines), lines


def test_real_time_demo_console_counts_from_the_simulators_start():
    """``demo --scenario tie_break`` in real time (engaged at once, released 2.7 s later): the
    console's engage and release at the summary's times, which the simulator's epoch gives
    (the console starts its clock at the first message, not at the advisor's start, a second
    or so earlier while the simulator process starts)."""
    p = cli("demo", "--scenario", "tie_break", timeout=120)
    assert p.returncode == 0, p.stderr
    lines = _console(p.stderr)
    engage = [t for t, x in lines if x.startswith("ENGAGE LL: ")]
    release = [t for t, x in lines if x.startswith("RELEASE 1-2: ")]
    m = re.search(r"engaged at t = (\d+\.\d) s, released at t = (\d+\.\d) s", p.stdout)
    assert m and len(engage) == 1 and len(release) == 1, (p.stdout, lines)
    assert abs(engage[0] - float(m.group(1))) <= 0.15, (engage, m.group(0))
    assert abs(release[0] - float(m.group(2))) <= 0.15, (release, m.group(0))
