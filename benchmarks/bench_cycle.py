"""The advisory loop's headroom: cycle-time percentiles per alerting state (issue 14).

    .venv/bin/python benchmarks/bench_cycle.py [--telemetry-hz 25]

Each run is a scenario in lockstep over real UDP (the simulator in its own process, both
vehicles streaming GLOBAL_POSITION_INT and ATTITUDE at ``--telemetry-hz``, 25 Hz by default,
the advisor's own first ask; at 50 Hz, the rate issue 14 names, the simulated autopilots run
SCHED_LOOP_RATE 100, the fault ``loop_rate=100``, as ArduPlane's 50 denies it), the advisor
cycling at 10 Hz),
without and with the rerun recording. A cycle's time is the telemetry decoding since the last
cycle plus the cycle itself (advisory, commands, recording), kept with the state it ended in
(``LoopSummary.cycle_ms_by_state``). Printed per state: the median over ``REPEAT`` runs of each
run's p50 and p99 (ms), the state's share of the goal (p99 within 5 % of the 100 ms cycle
period), and the ratio of the p50 to the same process's bare ``advisor.solve`` (one paper
strategy choice, the mathematics alone) as the baseline.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from advisor import solve
from pairadvisor import runs

REPEAT = 3
SCENARIOS = ("head_on", "crossing_90", "trainer_quad")
GOAL_MS = 5.0  # 5 % of the 100 ms cycle period


def bare_solve_ms() -> float:
    """Median (ms) of one ``advisor.solve`` over 201 states of a head-on-like encounter."""
    solve(0.3, 40.0, 3.1, 1.0)  # compiled before timing
    times = []
    for k in range(201):
        t0 = time.perf_counter()
        solve(0.3 + 1e-4 * k, 40.0 - 0.1 * k, 3.1, 1.0)
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def per_state(
    scenario: str, record: bool, telemetry_hz: float
) -> dict[str, tuple[float, float, int]]:
    """Median over ``REPEAT`` runs of ``scenario`` of each state's (p50, p99, cycles).

    :param scenario: the scenario's name.
    :param record: with the rerun recording.
    :param telemetry_hz: the position and attitude stream rate asked, Hz.
    """
    runs_by: dict[str, list[dict]] = {}
    logs = Path(tempfile.mkdtemp())
    faults = "loop_rate=100" if telemetry_hz > 40.0 else None
    for _ in range(REPEAT):
        r = runs.simulate(
            scenario, fast=True, record=record, logs=logs, stream_hz=telemetry_hz, faults=faults
        )
        rates = {s["hz"] for v in r.link["streams"].values() for s in v.values()} - {1.0}
        if rates != {telemetry_hz}:
            raise SystemExit(f"{scenario}: streams settled at {rates} Hz, not {telemetry_hz}")
        for state, d in r.cycle_ms_by_state.items():
            runs_by.setdefault(state, []).append(d)
    return {
        s: (
            statistics.median(d["p50"] for d in ds),
            statistics.median(d["p99"] for d in ds),
            int(statistics.median(d["cycles"] for d in ds)),
        )
        for s, ds in runs_by.items()
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--telemetry-hz", type=float, default=25.0, help="stream rate asked, Hz")
    hz = ap.parse_args().telemetry_hz
    base = bare_solve_ms()
    print(f"telemetry: GLOBAL_POSITION_INT and ATTITUDE at {hz:g} Hz per vehicle")
    print(f"baseline: one bare advisor.solve (median of 201): {base:.3f} ms")
    print(f"goal: p99 <= {GOAL_MS:.0f} ms in every state, recording included\n")
    for scenario in SCENARIOS:
        for record in (False, True):
            title = f"{scenario}, {'with' if record else 'without'} recording"
            print(f"{title:<44} {'cycles':>6} {'p50':>9} {'p99':>9} {'goal':>5} {'p50/solve':>10}")
            for state, (p50, p99, n) in per_state(scenario, record, hz).items():
                ok = "ok" if p99 <= GOAL_MS else "over"
                print(
                    f"  {state:<42} {n:>6} {p50:>6.2f} ms {p99:>6.2f} ms {ok:>5} "
                    f"{p50 / base:>9.1f}x"
                )
        print()


if __name__ == "__main__":
    main()
