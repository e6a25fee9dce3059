"""The advisory loop with more than two vehicles: every pair advised each cycle (``Fleet``).

    .venv/bin/python benchmarks/bench_fleet.py

Each run is a scenario in lockstep over real UDP (the simulator in its own process, every
vehicle streaming GLOBAL_POSITION_INT and ATTITUDE at 25 Hz, the advisor cycling at 10 Hz),
without the recorder: ``head_on`` (2 vehicles, 1 pair: the baseline, in the same process),
``three_way`` (3 vehicles, 3 pairs) and ``four_way`` (4 vehicles, 6 pairs, two of them resolved
one-sided). Medians over ``REPEAT`` runs of each run's cycle p50 and p99 (ms), and the ratio of
the p50 to the baseline's.
"""

from __future__ import annotations

import statistics
import tempfile
from pathlib import Path

from pairadvisor import runs

REPEAT = 3
SCENARIOS = (("head_on", 2), ("three_way", 3), ("four_way", 4))


def main() -> None:
    rows = []
    for name, n in SCENARIOS:
        p50, p99, cycles = [], [], 0
        for _ in range(REPEAT):
            r = runs.simulate(name, fast=True, record=False, logs=Path(tempfile.mkdtemp()))
            p50.append(r.cycle_ms_p50)
            p99.append(r.cycle_ms_p99)
            cycles = r.cycles
        rows.append((name, n, statistics.median(p50), statistics.median(p99), cycles))
    base = rows[0][2]
    print(
        f"{'fleet loop, 25 Hz telemetry per vehicle, 10 Hz cycle':<44} {'pairs':>5} "
        f"{'p50':>9} {'p99':>9} {'p50 ratio':>10}"
    )
    for name, n, a, b, cycles in rows:
        label = f"{name} ({n} vehicles, {cycles} cycles)"
        print(f"  {label:<42} {n * (n - 1) // 2:>5} {a:>6.2f} ms {b:>6.2f} ms {a / base:>9.2f}x")


if __name__ == "__main__":
    main()
