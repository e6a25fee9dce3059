"""Speed of the synthesis diagram at a speed ratio ν ≠ 1 against the equal-speed one (issue 10).

    .venv/bin/python benchmarks/bench_diagram_speed_ratio.py [--repeat 3] [--n 500]

Prints the median wall time (of ``--repeat`` runs, all in this one process) of an n x n
``synthesis_diagram`` at θ0 = 5π/6 and θ0 = 1 (where cells switch), ω = 2, for ν = 1 and
ν = 0.6, and their ratio; the goal is
ν ≠ 1 within 5 s for 500 x 500. Then where the time goes at ν ≠ 1: the same grid through
``solve_batch`` alone (so the diagram's own overhead shows), and per converging state the cost
of the four constant pairs (``first_cpa``) against the slower vehicle's switch search
(``switching.best_switch``), timed in a compiled loop; and what each of numba's two per-thread
blocks costs in row order and in the diagram's shuffled order (on a loaded machine the threads
share cores, so the wall time alone hides an imbalance). Not a timed test: the machine is shared.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time

import numpy as np
from numba import njit

from advisor import solve_batch, synthesis_diagram
from advisor.synthesis import closest_approach, switching
from advisor.synthesis.domain import T_MAX

THETA, OMEGA, NU = 5 * math.pi / 6, 2.0, 0.6
#: A second heading where many cells switch (θ0 = 5π/6 has none at ν = 0.6, ω = 2).
THETA_SWITCHING = 1.0
GOAL_S = 5.0


def median_time(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


@njit(cache=True)
def _constant_pairs(x, y, th, w, nu, t_max, out_T):
    """first_cpa for the four direction pairs of every state; their times into ``out_T``."""
    for i in range(x.shape[0]):
        for k in range(4):
            s1, s2 = closest_approach._S1[k], w * closest_approach._S2[k]
            T, _r, code = closest_approach.first_cpa(x[i], y[i], th, s1, s2, nu, t_max)
            out_T[i, k] = T if code == closest_approach.OK else -1.0


@njit(cache=True)
def _switch_search(x, y, th, w, nu, t_max, T0, counts):
    """best_switch for every state and pair whose constant pair is admissible (T0 > 0);
    ``counts[i, k]``: how many stationary switch times it scored."""
    buf = np.empty(switching.MAX_SWITCH_CANDIDATES)
    total = 0
    for i in range(x.shape[0]):
        for k in range(4):
            if T0[i, k] <= 0.0:
                continue
            s1, s2 = closest_approach._S1[k], w * closest_approach._S2[k]
            counts[i, k] = switching.switch_times(x[i], y[i], th, s1, s2, nu, T0[i, k], buf)
            # the floor a switch must beat: the constant pair's miss (as evaluate_state)
            r0 = closest_approach.first_cpa(x[i], y[i], th, s1, s2, nu, t_max)[1]
            v, _ts, _T, _r = switching.best_switch(
                x[i], y[i], th, s1, s2, nu, T0[i, k], r0 + 1e-9, t_max, buf
            )
            total += v
    return total


@njit(cache=True)
def _jumps(x, y, th, w, nu, t_max, T0, jumps):
    """How many jumps of the first closest approach ``best_switch``'s grid sees per pair (each
    costs up to ``BISECT_STEPS`` more scorings): its grid and test, repeated here to count."""
    vehicle = 2 if nu < 1.0 else 1
    g = switching.SWITCH_GRID
    for i in range(x.shape[0]):
        for k in range(4):
            if T0[i, k] <= 0.0:
                continue
            s1, s2 = closest_approach._S1[k], w * closest_approach._S2[k]
            step = T0[i, k] / g
            ta = 0.0
            Ta, _ra, ca = switching.switched_cpa(x[i], y[i], th, s1, s2, nu, vehicle, ta, t_max)
            for j in range(g):
                tb = (j + 1) * step if j + 1 < g else T0[i, k] * (1.0 - 1e-15)
                Tb, _rb, cb = switching.switched_cpa(x[i], y[i], th, s1, s2, nu, vehicle, tb, t_max)
                both = ca == closest_approach.OK and cb == closest_approach.OK
                if both and abs(Tb - Ta) > 3.0 * (tb - ta):
                    jumps[i, k] += 1
                ta, Ta, ca = tb, Tb, cb


def where_time_goes(extent: float, n: int, repeat: int) -> None:
    """The per-state costs at ν = NU on the converging cells of the diagram's grid."""
    xs = np.linspace(-extent, extent, n)
    X, Y = np.meshgrid(xs, xs)
    x, y = X.ravel(), Y.ravel()
    r = np.hypot(x, y)
    with np.errstate(invalid="ignore", divide="ignore"):
        rdot = (x * NU * math.sin(THETA) + y * (NU * math.cos(THETA) - 1.0)) / r
    conv = (rdot < 0) & (r > 0)
    x, y = np.ascontiguousarray(x[conv]), np.ascontiguousarray(y[conv])
    T0 = np.empty((x.size, 4))
    counts = np.zeros((x.size, 4), dtype=np.int64)
    _constant_pairs(x[:4], y[:4], THETA, OMEGA, NU, T_MAX, T0[:4])  # compile
    _switch_search(x[:4], y[:4], THETA, OMEGA, NU, T_MAX, T0[:4], counts[:4])
    t_pairs = median_time(lambda: _constant_pairs(x, y, THETA, OMEGA, NU, T_MAX, T0), repeat)
    t_switch = median_time(
        lambda: _switch_search(x, y, THETA, OMEGA, NU, T_MAX, T0, counts), repeat
    )
    adm = T0 > 0
    jumps = np.zeros((x.size, 4), dtype=np.int64)
    _jumps(x[:4], y[:4], THETA, OMEGA, NU, T_MAX, T0[:4], jumps[:4])
    jumps[:4] = 0
    t_grid = median_time(lambda: _jumps(x, y, THETA, OMEGA, NU, T_MAX, T0, jumps), 1)
    print(
        f"  converging cells: {x.size} of {n * n};"
        f" admissible pairs per cell {adm.sum() / x.size:.2f}"
    )
    print(
        "  1 thread, per converging cell: constant pairs (first_cpa x4)"
        f" {t_pairs / x.size * 1e6:.2f} us,"
        f" switch search (best_switch per admissible pair) {t_switch / x.size * 1e6:.2f} us"
    )
    print(
        f"  stationary switch times scored per admissible pair: mean {counts[adm].mean():.2f},"
        f" max {counts[adm].max()}; every pair also scores {switching.SWITCH_GRID + 1} grid"
        f" times (+{switching.BISECT_STEPS} per located jump)"
    )
    print(
        f"  located jumps per admissible pair: mean {jumps[adm].mean():.2f}"
        f" ({np.mean(jumps[adm] > 0):.0%} of pairs have one); the {switching.SWITCH_GRID + 1}"
        f" grid scorings alone take {t_grid / x.size * 1e6:.2f} us per converging cell"
    )
    T0_plain = np.where(jumps > 0, -1.0, T0)  # the pairs without a jump only
    t_plain = median_time(
        lambda: _switch_search(x, y, THETA, OMEGA, NU, T_MAX, T0_plain, counts), repeat
    )
    print(
        f"  switch search split: pairs without a jump {t_plain / x.size * 1e6:.2f} us,"
        f" the {np.mean(jumps[adm] > 0):.0%} with one (bisection near a tangency)"
        f" {(t_switch - t_plain) / x.size * 1e6:.2f} us per converging cell"
    )
    print(f"  switch search / constant pairs: {t_switch / t_pairs:.1f} x")


def compare(theta: float, n: int, repeat: int) -> tuple[float, object]:
    """Median diagram times at ν = 1 and ν = NU for ``theta``, printed; returns (time, diagram)."""
    d1 = synthesis_diagram(theta, OMEGA, n=n)
    dn = synthesis_diagram(theta, OMEGA, speed_ratio=NU, n=n)
    t1 = median_time(lambda: synthesis_diagram(theta, OMEGA, n=n), repeat)
    tn = median_time(lambda: synthesis_diagram(theta, OMEGA, speed_ratio=NU, n=n), repeat)
    print(f"theta0 = {theta / math.pi:.4g} pi, omega = {OMEGA:g}, {n} x {n}, median of {repeat}")
    print(f"{'  synthesis diagram, nu = 1':<44} {t1:8.3f} s   (extent {d1.extent:.3g} R1)")
    print(
        f"{f'  synthesis diagram, nu = {NU:g}':<44} {tn:8.3f} s   (extent {dn.extent:.3g} R1;"
        f" goal <= {GOAL_S:g} s; {int(np.count_nonzero(dn.switch))} cells switch)"
    )
    print(f"{'  ratio nu = ' + f'{NU:g}' + ' / nu = 1':<44} {tn / t1:8.2f} x")
    return tn, dn


def thread_blocks(n: int) -> None:
    """What numba's static split gives each of 2 threads (1 thread timing each block), in row
    order and in the diagram's shuffled order, on an n x n grid at ν = NU, θ0 = 5π/6."""
    xs = np.linspace(-4.0, 4.0, n)
    X, Y = np.meshgrid(xs, xs)
    x, y = X.ravel(), Y.ravel()
    order = np.random.default_rng(0).permutation(x.size)
    h = x.size // 2
    print(f"per-thread blocks of 2 threads, {n} x {n} at nu = {NU:g}, 1 thread each:")

    def block(xb: np.ndarray, yb: np.ndarray) -> float:
        t0 = time.perf_counter()
        solve_batch(xb, yb, THETA, OMEGA, speed_ratio=NU, threads=False)
        return time.perf_counter() - t0

    for name, xo, yo in (("row order", x, y), ("shuffled (the diagram's)", x[order], y[order])):
        a, b = block(xo[:h], yo[:h]), block(xo[h:], yo[h:])
        print(f"  {name:<26} {a:7.3f} s + {b:7.3f} s: an idle 2-core wall {max(a, b):.3f} s")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--n", type=int, default=500)
    args = ap.parse_args()
    n, repeat = args.n, max(3, args.repeat)
    synthesis_diagram(THETA, OMEGA, n=8)  # load the compiled kernels
    synthesis_diagram(THETA, OMEGA, speed_ratio=NU, n=8)
    print(f"cores {os.cpu_count()}")
    tn, dn = compare(THETA, n, repeat)
    compare(THETA_SWITCHING, n, repeat)
    X, Y = np.meshgrid(dn.x, dn.y)
    tb = median_time(lambda: solve_batch(X, Y, THETA, OMEGA, speed_ratio=NU), repeat)
    tb1 = median_time(lambda: solve_batch(X, Y, THETA, OMEGA), repeat)
    print(f"theta0 = 5pi/6 on the nu = {NU:g} grid, solve_batch alone:")
    print(f"{'  nu = 1':<44} {tb1:8.3f} s")
    print(f"{f'  nu = {NU:g}':<44} {tb:8.3f} s   ({tb / tb1:.1f} x)")
    thread_blocks(n // 2)
    if tn > GOAL_S:
        print(f"nu != 1 is over {GOAL_S:g} s; where the time goes (theta0 = 5pi/6):")
        where_time_goes(dn.extent, n, repeat)


if __name__ == "__main__":
    main()
