"""Speed of the synthesis: prints medians; not a timed test (the machine is shared and noisy).

    python3 run.py bench          (or: .venv/bin/python benchmarks/bench_synthesis.py)

Figures: scalar ``solve``; ``solve_batch`` per state (converging states only, and a grid that is
half diverging); a 500 x 500 synthesis diagram; a 200-point dispersal curve; and the ratio
against a general numerical optimal-control solve of the same states (direct shooting over
piecewise-constant controls, Nelder-Mead from several starts: tests/reference_ocp.py), all
measured in this one process.
"""

from __future__ import annotations

import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from advisor import dispersal_curve, solve, solve_batch, synthesis_diagram

from helpers import random_converging_states
from reference_ocp import best_piecewise_control


def median_time(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    rng = np.random.default_rng(42)
    states = random_converging_states(rng, 20_000)
    xs, ys, ts, ws = (np.array(c) for c in zip(*states, strict=True))
    solve(*states[0])  # load the compiled kernels
    solve_batch(xs[:10], ys[:10], ts[:10], ws[:10], threads=False)
    solve_batch(xs[:10], ys[:10], ts[:10], ws[:10], threads=True)

    per_call = []
    for x, y, th, w in states[:5000]:
        t0 = time.perf_counter()
        solve(x, y, th, w)
        per_call.append(time.perf_counter() - t0)
    scalar = statistics.median(per_call)

    batch_conv = median_time(lambda: solve_batch(xs, ys, ts, ws, threads=False), 7) / xs.size
    batch_thr = median_time(lambda: solve_batch(xs, ys, ts, ws, threads=True), 7) / xs.size
    gx, gy = np.meshgrid(np.linspace(-4, 4, 400), np.linspace(-4, 4, 400))
    batch_grid = median_time(lambda: solve_batch(gx, gy, 2.6, 4.0), 5) / gx.size
    diagram = median_time(lambda: synthesis_diagram(5 * math.pi / 6, 4.0, n=500), 3)
    curve = median_time(lambda: dispersal_curve("rr-ll", 5 * math.pi / 6, 4.0, points=200), 11)
    curve_rl = median_time(lambda: dispersal_curve("rl-ll", 5 * math.pi / 6, 0.5, points=200), 11)

    ocp_states = states[:3]
    ocp = median_time_each(
        lambda s: best_piecewise_control(*s, segments=3, starts=8, seed=0), ocp_states
    )

    rows = [
        ("scalar solve, median per call", scalar * 1e6, "us", 50.0),
        ("solve_batch, converging states, 1 thread, per state", batch_conv * 1e6, "us", 2.0),
        ("solve_batch, converging states, all cores, per state", batch_thr * 1e6, "us", 2.0),
        ("solve_batch, 400x400 grid (half diverging), per state", batch_grid * 1e6, "us", 2.0),
        ("synthesis diagram 500x500", diagram, "s", 1.0),
        ("dispersal curve rr-ll, 200 points", curve * 1e3, "ms", 50.0),
        ("dispersal curve rl-ll (omega<1 path), 200 points", curve_rl * 1e3, "ms", 50.0),
        ("general numerical OCP solve, median per state", ocp, "s", None),
    ]
    print(f"{'benchmark':<58} {'median':>12}   target")
    for name, value, unit, target in rows:
        tgt = "" if target is None else f"<= {target:g} {unit}"
        print(f"{name:<58} {value:>9.3f} {unit:<3}  {tgt}")
    print(f"{'ratio: numerical OCP solve / scalar solve':<58} {ocp / scalar:>9.3g} x")


def median_time_each(fn, items) -> float:
    times = []
    for it in items:
        t0 = time.perf_counter()
        fn(it)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


if __name__ == "__main__":
    main()
