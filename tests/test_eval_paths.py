"""``eval`` on its three paths gives one summary: in process (default), over UDP (``--udp``)
and on a two-worker Dask ``LocalCluster``; and its command line."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from pairadvisor.montecarlo import evaluate
from tests.rig import ROOT, cli

#: What depends on the wall clock, not on the encounters.
_WALL = ("encounters_per_min", "wall_s")


def _summary(**kw) -> dict:
    d = evaluate(**kw).to_dict()
    for k in _WALL:
        d.pop(k)
    for r in d["runs"]:
        r.pop("cycle_ms_p99")
    return d


def test_same_seeds_same_summary_in_process_and_over_udp():
    for n, faults in ((2, None), (1, "2.no_turn")):
        a = _summary(n=n, seed=30, faults=faults)
        b = _summary(n=n, seed=30, faults=faults, udp=True)
        assert a == b
        assert a["engaged"] == n and len(a["worst"]) == n


def test_same_seeds_same_summary_on_a_two_worker_local_cluster():
    pytest.importorskip("dask.distributed")
    serial = _summary(n=2, seed=7, faults="2.wrong_way")
    dask = _summary(n=2, seed=7, faults="2.wrong_way", workers=2, batch=1)
    assert dask == serial
    assert serial["encounters"] == 2 and serial["noncompliant"] >= 1


def test_eval_json_has_the_safety_figures(tmp_path):
    rows = tmp_path / "rows.jsonl"
    png = tmp_path / "eval.png"
    args = ["--json", "--rows", str(rows), "--plot", str(png)]
    p = cli("eval", "--n", "2", "--seed", "11", *args, cwd=ROOT, timeout=300)
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    for k in ("encounters", "risk_ratio", "risk_ratio_ci95", "encounters_per_min", "worst"):
        assert k in d
    assert d["encounters"] == 2 and d["encounters_per_min"] > 0
    assert d["worst"][0]["replay"].startswith("pairadvisor demo --scenario random_1")
    assert "enc/min" in p.stderr and "eta" in p.stderr  # the progress bar
    lines = [json.loads(x) for x in rows.read_text().splitlines()]
    assert "segment" in lines[0] and "clock" in lines[-1]  # the piece's start, its last batch
    got = [x for x in lines if "seed" in x]
    assert [x["seed"] for x in got] == [11, 12] and got == d["runs"]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000


@pytest.mark.parametrize("flag", ["--save", "--spawn", "--connect"])
def test_eval_writes_no_recording_and_says_how_to_replay_one(flag):
    args = ["eval", "--n", "1", flag] + (["x.rrd"] if flag == "--save" else [])
    p = cli(*args, cwd=ROOT, timeout=60)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "pairadvisor demo --scenario random_SEED" in lines[0]


def test_workers_without_dask_is_one_line():
    code = (
        "import sys; sys.modules['dask'] = None; sys.modules['dask.distributed'] = None; "
        "from pairadvisor.cli import main; sys.exit(main(['eval', '--n', '1', '--workers', '2']))"
    )
    p = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    assert p.returncode == 2
    assert p.stderr.strip().splitlines()[-1] == (
        "pairadvisor: error: eval --workers/--scheduler needs Dask: "
        "pip install 'pairadvisor[cluster]'"
    )


def test_bad_faults_are_one_line_before_any_encounter():
    p = cli("eval", "--n", "3", "--faults", "loss=2", cwd=ROOT, timeout=60)
    assert p.returncode == 2 and "eval [" not in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and "loss" in p.stderr
