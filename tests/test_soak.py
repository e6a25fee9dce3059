"""A one-hour lockstep soak (slow suite): the recording grows linearly with flight time and
the advisor's memory stays flat (RSS growth under 10 % after the first ten minutes).

Run with ``python -m pytest tests/test_soak.py -m slow -q -s`` (it prints its figures).
First run (2026-12-21): 36,000 cycles, 11.3 MB per 5 minutes throughout (150.7 MB for the
hour: linear), but RSS 375 MB at 10 min and 479 MB at 55 min (+28 %, ~2.3 MB/min): the
memory criterion fails, the leak is not found yet.
After the compact recordings (issue 13: ~8 log calls a cycle instead of ~18-30, 10 s chunks
instead of one per advisor second; 2026-12-21, 5.5 min wall): 36,000 cycles, ~2.1 MB per 5
minutes throughout (32.9 MB for the hour), RSS 343 MB at 10 min and 368 MB at 55 min (+7.4 %):
both criteria pass. A rerun-only loop (10 log calls an iteration to a FileSink) levels off at
~140 MB after ~30,000 iterations: rerun itself does not leak per call here, its memory grows
with what it holds between flushes.
Before (the recorder re-logged the whole track every 10 cycles): 103 MB after 20 min and
467 MB after 40 min of lockstep flight, quadratic."""

from __future__ import annotations

import itertools

import psutil
import pytest

from pairadvisor.loop import AdvisoryLoop
from pairadvisor.recorder import Recorder
from sim.scenarios import get

from rig import link_port, start_sim

SOAK_S = 3600.0  # simulated seconds (lockstep: as fast as the machine goes)
SAMPLE_S = 300.0  # a sample of the recording's size and the RSS every 5 simulated minutes


@pytest.mark.slow
def test_one_hour_lockstep_soak(tmp_path):
    scenario = get("head_on")  # the encounter in the first minute, then an hour of flight
    rrd = tmp_path / "soak.rrd"
    rec = Recorder(rrd)
    loop = AdvisoryLoop(scenario.config(), ["udpin:127.0.0.1:0"], fast=True, recorder=rec)
    sim = start_sim("head_on", f"udpout:127.0.0.1:{link_port(loop)}", duration=SOAK_S)
    me = psutil.Process()
    samples: list[tuple[float, int, int]] = []  # (simulated s, rrd bytes, RSS bytes)
    start: list[float] = []

    def sample() -> bool:
        if loop.summary.cycles:
            t = loop.clock()
            start.append(t) if not start else None
            k = int((t - start[0]) // SAMPLE_S)
            if k >= len(samples):
                rec.rec.flush()
                samples.append((t - start[0], rrd.stat().st_size, me.memory_info().rss))
        return sim.poll() is not None

    try:
        s = loop.run(idle_timeout_s=10.0, stop=sample)
    finally:
        rec.close()
        sim.communicate(timeout=60)  # its truth (~300 kB) must be read for it to end
    for t, b, r in samples:
        print(f"t = {t / 60:5.1f} min  recording {b / 1e6:7.1f} MB  RSS {r / 1e6:6.1f} MB")
    print(f"final recording {rrd.stat().st_size / 1e6:.1f} MB, {s.cycles} cycles")
    assert s.cycles >= SOAK_S * 10 * 0.99 and s.engagements == 1
    # linear: every 5-minute window after the encounter's costs the same within 15 %
    steps = [b1 - b0 for (_, b0, _), (_, b1, _) in itertools.pairwise(samples[1:])]
    assert len(steps) >= 9, samples
    mean = sum(steps) / len(steps)
    assert all(abs(x - mean) <= 0.15 * mean for x in steps), steps
    # flat memory: from the 10-minute sample to the last, RSS grows less than 10 %
    rss_10 = samples[2][2]
    assert samples[-1][2] < 1.10 * rss_10, [r for _, _, r in samples]
