"""The live loop's recorder in its own process (``RecorderProcess``) writes what the loop's own
``Recorder`` would: one lockstep run fed to both, every entity's rows read back with rerun's
reader and compared (row ids, which rerun draws at random, aside, and the synthesis diagram:
each recorder draws it in a worker thread of its own, which skips a request overtaken by a
newer one, so which of them are drawn depends on the machine's timing, not on the data)."""

from __future__ import annotations

import math

from test_recording import read_rrd

from pairadvisor.loop import AdvisoryLoop
from pairadvisor.recorder import Recorder
from pairadvisor.recorder.process import RecorderProcess
from sim.scenarios import get

from rig import link_port, start_sim

#: The synthesis diagram's entities (``plane.log_diagram``): drawn off the cycle.
DIAGRAM = (
    "/relative/regions",
    "/relative/curves",
    "/relative/triple",
    "/relative/legend",
    "/relative/title",
    "/relative/zero_range_rate",
    "/relative/axes",
    "/relative/trajectories",
)


class _Both:
    """Every call to the two recorders alike."""

    def __init__(self, *recs):
        self.recs = recs

    def cycle(self, *args):
        for r in self.recs:
            r.cycle(*args)

    def fleet(self, fleet):
        for r in self.recs:
            r.fleet(fleet)


def _plain(v):
    """``v`` with NaN as a string (NaN is not equal to itself)."""
    if isinstance(v, float) and math.isnan(v):
        return "nan"
    if isinstance(v, list):
        return [_plain(x) for x in v]
    return v


def _rows(path):
    """Every row by entity path, without rerun's random row ids."""
    return {
        k: [{c: _plain(v) for c, v in row.items() if "RowId" not in c} for row in rows]
        for k, rows in read_rrd(path).items()
        if not k.startswith("/__") and not k.startswith(DIAGRAM)
    }


def test_the_recorder_process_writes_what_the_recorder_does(tmp_path):
    here, there = Recorder(tmp_path / "here.rrd"), RecorderProcess(tmp_path / "there.rrd")
    scenario = get("tie_break")
    loop = AdvisoryLoop(
        scenario.config(), ["udpin:127.0.0.1:0"], fast=True, recorder=_Both(here, there)
    )
    sim = start_sim("tie_break", f"udpout:127.0.0.1:{link_port(loop)}", duration=20.0)
    try:
        loop.run(idle_timeout_s=30.0, stop=lambda: sim.poll() is not None)
    finally:
        here.close()
        there.close()
        sim.wait(timeout=30)
    a, b = _rows(tmp_path / "here.rrd"), _rows(tmp_path / "there.rrd")
    assert set(a) == set(b) and len(a) > 20
    for k in a:
        assert a[k] == b[k], k
    assert there.dropped == 0 and not there.failed


def test_the_recorder_process_does_not_depend_on_the_callers_main_module(tmp_path):
    """A script fed on stdin (or any main module without a ``__main__`` guard) records as well:
    the child is ``python -m pairadvisor.recorder.process``, not a re-import of the caller
    (multiprocessing's spawn re-ran the caller's main module and died on ``<stdin>``)."""
    import subprocess
    import sys

    script = (
        "from pairadvisor.recorder.process import RecorderProcess\n"
        f"r = RecorderProcess({str(tmp_path / 'x.rrd')!r})\n"
        "r.close()\n"
        "print('closed', r.failed)\n"
    )
    done = subprocess.run(
        [sys.executable, "-"], input=script, capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0 and "closed False" in done.stdout, done.stderr
    assert (tmp_path / "x.rrd").stat().st_size > 0
