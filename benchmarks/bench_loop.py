"""Advisory loop cycle time at 25 Hz telemetry per vehicle: prints medians and p99.

    python3 run.py bench      (or: .venv/bin/python benchmarks/bench_loop.py)

Each run is a scenario in lockstep over real UDP (head_on at equal speeds, and trainer_quad at
ν = 0.59, where the unequal-speed family's switch search runs) (the simulator in its own process,
both vehicles streaming GLOBAL_POSITION_INT and ATTITUDE at 25 Hz, what the link asks and a
simulated ArduPlane accepts, the advisor cycling at 10 Hz). A cycle's time is the advisor's
processing: reading the states, the advisory (the last-moment search dominates in traffic),
the commands, and the recording when on. Baseline in the same process: the same cycle
without the recorder.
"""

from __future__ import annotations

import statistics
import tempfile
from pathlib import Path

import numpy as np

from pairadvisor import runs


def main() -> None:
    for scenario in ("head_on", "trainer_quad"):
        _one(scenario)


def _one(scenario: str) -> None:
    rows = []
    for record in (False, True):
        p50, p99, per_state = [], [], {}
        tmp = tempfile.mkdtemp()
        for _ in range(3):
            r = runs.simulate(scenario, fast=True, record=record, logs=Path(tmp))
            p50.append(r.cycle_ms_p50)
            p99.append(r.cycle_ms_p99)
            per_state = r
        rows.append((record, statistics.median(p50), statistics.median(p99), per_state))
    title = f"advisory loop, {scenario}, 25 Hz telemetry x 2, 10 Hz cycle"
    print(f"{title:<58} {'p50':>8} {'p99':>8}")
    for record, a, b, _ in rows:
        label = "with rerun recording" if record else "without recording"
        print(f"  {label:<56} {a:>6.2f} ms {b:>6.2f} ms")
    base = rows[0]
    print(f"  recording overhead per cycle (p50): {rows[1][1] - base[1]:.2f} ms")
    rec = rows[1][3]
    size = (
        Path(rec.recording).stat().st_size
        if rec.recording and Path(rec.recording).exists()
        else None
    )
    minutes = rec.sim["duration_s"] / 60.0
    if size:
        print(
            f"  recording size: {size / 1e6:.2f} MB for {minutes:.1f} min of flight "
            f"({size / 1e6 / minutes:.2f} MB per minute)"
        )
    r = base[3]
    msgs = sum(v["messages"] for v in r.link["vehicles"].values())
    print(
        f"  telemetry handled: {msgs} messages over {r.cycles} cycles "
        f"({msgs / max(r.cycles, 1):.0f} per cycle)"
    )
    _ = np


if __name__ == "__main__":
    main()
