"""``eval --scheduler tcp://HOST:PORT`` on an existing Dask cluster, started as the README
says (``dask scheduler``, ``dask worker``: real processes on loopback), gives the serial run's
summary; a scheduler that is not there is one line."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.rig import ROOT, cli

pytest.importorskip("dask.distributed")
DASK = Path(sys.executable).with_name("dask")
_WALL = ("encounters_per_min", "wall_s")


def _plain(d: dict) -> dict:
    for k in _WALL:
        d.pop(k)
    d["runs"] = [{k: v for k, v in r.items() if k != "cycle_ms_p99"} for r in d["runs"]]
    return d


@pytest.fixture
def scheduler(tmp_path):
    """A scheduler on a port of its own choosing (it writes its address to a file) and one
    worker of one thread; their address; both stopped after."""
    sf = tmp_path / "scheduler.json"
    procs = [
        subprocess.Popen(
            [str(DASK), "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
             "--scheduler-file", str(sf)],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )
    ]  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        while not sf.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        assert sf.exists(), "dask scheduler did not start"
        address = json.loads(sf.read_text())["address"]
        procs.append(
            subprocess.Popen(
                [str(DASK), "worker", address, "--nworkers", "1", "--nthreads", "1",
                 "--no-dashboard"],
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=tmp_path,
            )
        )  # fmt: skip
        yield address
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()


def test_an_existing_cluster_gives_the_serial_summary(scheduler):
    args = ("eval", "--n", "2", "--seed", "7", "--faults", "2.wrong_way", "--json")
    on_cluster = cli(*args, "--scheduler", scheduler, cwd=ROOT, timeout=300)
    assert on_cluster.returncode == 0, on_cluster.stderr
    serial = cli(*args, cwd=ROOT, timeout=300)
    assert serial.returncode == 0, serial.stderr
    a, b = json.loads(on_cluster.stdout), json.loads(serial.stdout)
    assert a["encounters"] == 2 and _plain(a) == _plain(b)


def test_no_scheduler_there_is_one_line():
    p = cli("eval", "--n", "1", "--scheduler", "tcp://127.0.0.1:9", cwd=ROOT, timeout=120)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "--scheduler tcp://127.0.0.1:9: cannot connect" in lines[0]
