"""The recorder's cost in a lockstep flight (issues 12, 13, 14): rerun log calls per cycle,
megabytes of recording per minute of flight, the recorder's own time per cycle, and the
advisor process's RSS over a long flight (a shortened copy of ``tests/test_soak.py``).

    PYTHONPATH=. .venv/bin/python benchmarks/bench_recorder.py --minutes 10 [--scenario head_on]
    PYTHONPATH=. .venv/bin/python benchmarks/bench_recorder.py --minutes 10 --no-recorder

It prints one line per simulated minute (recording MB, RSS MB) and a summary line (JSON).
Log calls are counted by wrapping the recording stream's ``log`` (the calls go through).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import psutil

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from pairadvisor.loop import AdvisoryLoop
from pairadvisor.recorder import Recorder
from sim.scenarios import get

from rig import link_port, start_sim


def _counting(rec: Recorder) -> dict:
    """Wrap ``rec``'s stream so that its log calls and the time in ``cycle`` are counted."""
    stats = {"calls": 0, "cycle_s": 0.0, "cycles": 0}
    log = rec.rec.log

    def counted(*a, **k):
        stats["calls"] += 1
        return log(*a, **k)

    rec.rec.log = counted
    cycle = rec.cycle

    def timed(*a, **k):
        t0 = time.perf_counter()
        try:
            return cycle(*a, **k)
        finally:
            stats["cycle_s"] += time.perf_counter() - t0
            stats["cycles"] += 1

    rec.cycle = timed
    return stats


def run(scenario: str, minutes: float, record: bool, out: Path) -> dict:
    """Fly ``scenario`` in lockstep for ``minutes`` simulated minutes, recorded to ``out``
    unless not ``record``; returns the figures."""
    duration = minutes * 60.0
    rec = Recorder(out) if record else None
    stats = _counting(rec) if rec is not None else {}
    loop = AdvisoryLoop(get(scenario).config(), ["udpin:127.0.0.1:0"], fast=True, recorder=rec)
    sim = start_sim(scenario, f"udpout:127.0.0.1:{link_port(loop)}", duration=duration)
    me = psutil.Process()
    samples: list[tuple[float, int]] = []
    start: list[float] = []
    wall = time.monotonic()

    def sample() -> bool:
        if loop.summary.cycles:
            t = loop.clock()
            if not start:
                start.append(t)
            if int((t - start[0]) // 60.0) >= len(samples):
                samples.append((t - start[0], me.memory_info().rss))
                size = out.stat().st_size / 1e6 if out.exists() else 0.0
                print(f"t = {(t - start[0]) / 60:5.1f} min  recording {size:6.2f} MB  "
                      f"RSS {samples[-1][1] / 1e6:6.1f} MB", flush=True)  # fmt: skip
        return sim.poll() is not None

    try:
        s = loop.run(idle_timeout_s=10.0, stop=sample)
    finally:
        if rec is not None:
            rec.close()
        sim.communicate(timeout=60)
    size = out.stat().st_size if record and out.exists() else 0
    first = samples[min(1, len(samples) - 1)][1]  # after the first minute (imports, warm-up)
    return {
        "scenario": scenario,
        "minutes": minutes,
        "cycles": s.cycles,
        "wall_s": round(time.monotonic() - wall, 1),
        "recording_mb": round(size / 1e6, 3),
        "mb_per_min": round(size / 1e6 / minutes, 3),
        "log_calls_per_cycle": round(stats["calls"] / max(1, stats["cycles"]), 2) if stats else 0,
        "recorder_ms_per_cycle": round(1e3 * stats["cycle_s"] / max(1, stats["cycles"]), 3)
        if stats
        else 0,
        "rss_mb_1min": round(first / 1e6, 1),
        "rss_mb_end": round(samples[-1][1] / 1e6, 1),
        "rss_growth_pct": round(100.0 * (samples[-1][1] / first - 1.0), 1),
    }


def main() -> None:
    """Parse the arguments and print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="head_on")
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--no-recorder", action="store_true")
    ap.add_argument("--out", default=None, help="the recording (default: a temporary file)")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(a.out) if a.out else Path(tmp) / "bench.rrd"
        print(json.dumps(run(a.scenario, a.minutes, not a.no_recorder, out)))


if __name__ == "__main__":
    main()
