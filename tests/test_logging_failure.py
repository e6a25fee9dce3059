"""Logging can fail without blinding the advisor: a log directory that cannot be written is
one warning line and a run without a recording; a disk that fills mid-run drops the recording
and the tlog (each said once) while the advisory goes on; a failed run leaves no file that
looks valid. Real processes and real file systems (a tmpfs, as root; skipped otherwise).

Before: ``demo`` and ``run`` refused to start with a traceback (FileExistsError, exit 1) when
``logs`` was a regular file or ``--save`` under one; a full disk ended ``demo`` with an
OSError traceback from the tlog; a failed ``demo`` left a valid-looking .rrd and an empty .tlog.
"""

from __future__ import annotations

import contextlib
import json
import subprocess

import pytest

from rig import ROOT, cli, env_without_logs_setting

AIRFRAMES = str(ROOT / "examples" / "airframes.toml")


def _demo(cwd, *extra: str):
    """``demo`` in ``cwd`` recording under its default ``logs`` there (not the session's
    temporary folder that conftest names in ``PAIRADVISOR_LOGS``)."""
    return cli(
        "demo",
        *("--scenario", "head_on", "--fast", "--json", *extra),
        cwd=cwd,
        timeout=120,
        env=env_without_logs_setting(),
    )


def _files(d):
    return sorted(p.name for p in d.rglob("*") if p.is_file())


@contextlib.contextmanager
def _tmpfs(path, options: str):
    path.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(path)], check=False)
    if r.returncode != 0:
        pytest.skip("mounting a tmpfs needs root")
    try:
        yield path
    finally:
        subprocess.run(["umount", str(path)], check=False)


def test_logs_under_a_regular_file_warns_once_and_advises(tmp_path):
    (tmp_path / "logs").write_text("")
    r = _demo(tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stderr.splitlines() == [
        "logs: cannot write logs (File exists): running without a recording"
    ]
    d = json.loads(r.stdout)
    assert d["recording"] is None and d["details"]["tlog"] is None
    assert d["strategy"] == "LL" and d["achieved_miss_m"] > 50.0  # advised as ever


def test_run_save_under_a_regular_file_is_one_line_before_anything_runs(tmp_path):
    """An explicit ``--save`` that cannot be written is the user's bad input, not a logging
    failure: one line, exit 2, nothing started (the default log folder failing is a warning
    and a run without a recording, above)."""
    (tmp_path / "f").write_text("")
    r = cli(
        "run",
        *("--airframes", AIRFRAMES, "--mavlink", "udpin:127.0.0.1:0"),
        *("--duration", "0.5", "--json", "--save", "f/x.rrd"),
        cwd=tmp_path,
        timeout=30,
    )
    assert r.returncode == 2, r.stderr
    (line,) = r.stderr.splitlines()
    assert "--save" in line and "Traceback" not in r.stderr
    assert r.stdout == "" and _files(tmp_path) == ["f"]


def test_read_only_logs_warns_once(tmp_path):
    with _tmpfs(tmp_path / "logs", "ro,size=1m"):
        r = _demo(tmp_path)
    assert r.returncode == 0, r.stderr
    (line,) = r.stderr.splitlines()
    assert line.startswith("logs: cannot write logs") and "Read-only file system" in line
    assert json.loads(r.stdout)["strategy"] == "LL"


def test_disk_full_mid_run_drops_the_recording_and_advises_on(tmp_path):
    # a full run of head_on writes ~1.6 MB of recording and ~0.5 MB of tlog (5 MB of recording
    # before the recordings were made compact): 1.5 MB falls under the 1 MiB floor mid-run
    with _tmpfs(tmp_path / "logs", "size=1500k") as logs:
        r = _demo(tmp_path)
        left = _files(logs)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["strategy"] == "LL" and d["achieved_miss_m"] > 50.0
    assert d["details"]["commands_sent"] > 0 and d["details"]["link"]["malformed"] == 0
    events = d["details"]["link"]["events"]
    assert sum(e.startswith("recording dropped: ") for e in events) == 1
    lines = r.stderr.splitlines()
    assert len(lines) <= 2 and all(x.startswith("logs: cannot write") for x in lines), lines
    assert any("no space left on device" in x.lower() for x in lines)
    # nothing partial left behind: the recording deleted (which may free room enough for the
    # tlog to be written to the end: then it is kept, complete, and named in the result)
    assert d["recording"] is None
    assert not [n for n in left if n.endswith((".rrd", ".part"))], left
    tlog = d["details"]["tlog"]
    # with the tlog, its airframe file beside it (issue 13; a few hundred bytes)
    kept = [] if tlog is None else [tlog.split("/")[-1], tlog.split("/")[-1][:-5] + ".toml"]
    assert left == sorted(kept)


def test_failed_demo_leaves_no_files(tmp_path):
    r = _demo(tmp_path, "--faults", "bogus=1")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert _files(tmp_path) == []  # no .rrd, no empty .tlog


def test_a_write_that_fails_inside_rerun_drops_the_recorder(tmp_path, monkeypatch):
    """The disk fills between two checks of its free space: rerun's own writer fails (and
    its disconnect could wait for ever); the loop drops the recorder and cycles on."""
    import pairadvisor.recorder as recorder_module
    from pairadvisor.loop import AdvisoryLoop
    from pairadvisor.recorder import Recorder
    from sim.scenarios import get

    from rig import link_port, start_sim

    monkeypatch.setattr(recorder_module, "FREE_MIN_BYTES", 0)
    with _tmpfs(tmp_path / "disk", "size=256k") as disk:
        rec = Recorder(disk / "x.rrd")
        loop = AdvisoryLoop(get("head_on").config(), ["udpin:127.0.0.1:0"], fast=True, recorder=rec)
        dropped = []
        loop.on_recording_error = dropped.append
        sim = start_sim("head_on", f"udpout:127.0.0.1:{link_port(loop)}", duration=40.0)
        try:
            s = loop.run(idle_timeout_s=30.0, stop=lambda: sim.poll() is not None)
        finally:
            sim.wait(timeout=30)
            rec.abandon()
    assert loop.recorder is None and len(dropped) == 1, dropped
    assert "no space left on device" in dropped[0]
    assert s.cycles >= 390 and s.engagements == 1 and s.commands_sent > 0
