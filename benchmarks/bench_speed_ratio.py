"""Speed of the unequal-speed family: scalar ``solve`` and ``solve_batch`` per state at ν ≠ 1,
each with the ratio to the equal-speed solve of the same states measured in this process.
Prints medians; not a timed test (the machine is shared and noisy).

    .venv/bin/python benchmarks/bench_speed_ratio.py

The states are conflict geometries (``tests/helpers.conflict_states``, 1-6 R1 apart, closing,
straight-line miss below 1 R1) over ω in {1/8, 1/2, 2, 8}, drawn for each ν (closing at that
ν); the baseline is the equal-speed solve of geometries drawn the same way for ν = 1. At ν ≠ 1
each strategy also searches the slower vehicle's switch to straight flight
(``advisor.synthesis.switching.best_switch``).
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from advisor import solve, solve_batch

from helpers import conflict_states

RATIOS = (0.25, 0.59, 0.8, 1.25, 2.0, 4.0)


def _states(nu: float, n: int) -> list[tuple[float, float, float, float]]:
    rng = np.random.default_rng(7)
    out = []
    for w in (0.125, 0.5, 2.0, 8.0):
        out += [(x, y, th, w) for x, y, th, _ in conflict_states(rng, n // 4, nu)]
    return out


def _scalar(states, nu: float) -> float:
    times = []
    for x, y, th, w in states:
        t0 = time.perf_counter()
        solve(x, y, th, w, speed_ratio=nu)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def _batch(states, nu: float, repeat: int = 5) -> float:
    xs, ys, ts, ws = (np.array(c) for c in zip(*states, strict=True))
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        solve_batch(xs, ys, ts, ws, speed_ratio=nu, threads=False)
        times.append(time.perf_counter() - t0)
    return statistics.median(times) / xs.size


def main() -> None:
    warm = _states(0.8, 8)
    for nu in (1.0, 0.8):
        _scalar(warm, nu)
        _batch(warm, nu, 1)
    print("speed ratio   scalar solve (median)        solve_batch per state (1 thread)")
    print("              nu != 1    nu = 1   ratio     nu != 1    nu = 1   ratio")
    base = _states(1.0, 2000)
    for nu in RATIOS:
        states = _states(nu, 2000)
        s_nu, s_1 = _scalar(states, nu), _scalar(base, 1.0)
        b_nu, b_1 = _batch(states, nu), _batch(base, 1.0)
        print(
            f"{nu:>8.3g}    {s_nu * 1e6:7.1f} us {s_1 * 1e6:7.1f} us {s_nu / s_1:6.2f}x"
            f"    {b_nu * 1e6:7.2f} us {b_1 * 1e6:6.2f} us {b_nu / b_1:6.1f}x"
        )


if __name__ == "__main__":
    main()
