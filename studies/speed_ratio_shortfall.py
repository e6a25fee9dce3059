"""How much miss the paper's constant max-rate turns leave on the table at unequal speeds.

The paper proves RR/LL/RL/LR optimal for equal speeds (ν = 1). The advisory also evaluates them
at a speed ratio ν = V2/V1 in [0.9, 1/0.9]; their predicted miss is exact for what is commanded,
but they are not always the best control. This study measures the shortfall on conflict
geometries (``tests/helpers.conflict_states``: 1-6 R1 apart, straight-line miss < 1 R1):

1. for every state, the best *constant partial-rate* pair (σ1, σ2) on a 21 x 21 grid of
   [-1, 1]², relative to the best max-rate strategy (a lower bound on the true shortfall);
2. for the worst state per ν, the piecewise-constant optimal-control search of
   ``tests/reference_ocp.py`` (3 segments, switches free), which may find more.

Prints the largest relative shortfall per ν and crossing-angle band |θ| (degrees) and how many
states had any; then the same comparison at the engagement state of the ``overtaking``
scenario (the advisory engages late, where the gap is small).

Run: ``python3 run.py study`` (about a minute and a half on two cores).
"""

from __future__ import annotations

import itertools
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from advisor import solve
from advisor.synthesis.closest_approach import first_cpa
from sim.scenarios import get

from helpers import conflict_states
from reference_ocp import best_piecewise_control

GRID = np.linspace(-1.0, 1.0, 21)
CORNERS = ((0, 0), (0, -1), (-1, 0), (-1, -1))
BANDS_DEG = (0, 5, 20, 45, 90, 181)
RATIOS = (0.9, 0.95, 0.98, 0.99, 1.0, 1 / 0.99, 1 / 0.98, 1 / 0.95, 1 / 0.9)
N_STATES = 8000
#: ``engage_time_s`` of ``pairadvisor demo --scenario overtaking --fast --json``.
OVERTAKING_ENGAGE_S = 47.1


def shortfall(x: float, y: float, th: float, w: float, nu: float) -> tuple[float, float]:
    """(best max-rate miss, best constant partial-rate miss) in R1."""
    m = np.array([[first_cpa(x, y, th, a, w * b, nu, 1e7)[1] for b in GRID] for a in GRID])
    return max(m[i, j] for i, j in CORNERS), float(m.max())


def main() -> None:
    print(f"{N_STATES} conflict states per ratio, ω log-uniform in [1/4, 4]")
    head = "  ".join(f"|θ|∈[{a},{b})" for a, b in itertools.pairwise(BANDS_DEG))
    print(f"{'ν':>6}  {head}   worst state: max-rate → partial → piecewise (R1)")
    t0 = time.perf_counter()
    for nu in RATIOS:
        states = conflict_states(np.random.default_rng(11), N_STATES, nu)
        rows = []
        for x, y, th, w in states:
            corner, best = shortfall(x, y, th, w, nu)
            ang = abs(math.degrees(math.remainder(th, 2 * math.pi)))
            rows.append((ang, (best - corner) / corner, corner, best))
        a = np.array(rows)
        cells = []
        for lo, hi in itertools.pairwise(BANDS_DEG):
            m = (a[:, 0] >= lo) & (a[:, 0] < hi)
            g = a[m, 1]
            cell = f"{g.max():8.1e} ({int((g > 1e-12).sum()):3d})"
            cells.append(cell.rjust(len(f"|θ|∈[{lo},{hi})")))
        k = int(np.argmax(a[:, 1]))
        tail = ""
        if a[k, 1] > 1e-12:
            x, y, th, w = states[k]
            bf = best_piecewise_control(x, y, th, w, segments=3, starts=12, seed=0, nu=nu)
            tail = f"{a[k, 2]:.4f} → {a[k, 3]:.4f} → {bf.miss:.4f} (|θ| {a[k, 0]:.1f}°)"
        print(f"{nu:6.3f}  {'  '.join(cells)}   {tail}", flush=True)
    print(f"cells: largest relative shortfall (states with any); {time.perf_counter() - t0:.0f} s")
    overtaking()


def overtaking() -> None:
    """Both vehicles flown straight from the scenario's start to the engagement time."""
    sc = get("overtaking")
    cfg, t = sc.config(), OVERTAKING_ENGAGE_S
    (a, b) = sc.starts
    w1 = cfg.airframe_of(a.sysid).max_turn_rate(a.speed_mps)
    w2 = cfg.airframe_of(b.sysid).max_turn_rate(b.speed_mps)
    r1 = a.speed_mps / w1
    ca, cb = math.radians(a.course_deg), math.radians(b.course_deg)
    dn = b.north_m + b.speed_mps * t * math.cos(cb) - (a.north_m + a.speed_mps * t * math.cos(ca))
    de = b.east_m + b.speed_mps * t * math.sin(cb) - (a.east_m + a.speed_mps * t * math.sin(ca))
    x = (-dn * math.sin(ca) + de * math.cos(ca)) / r1
    y = (dn * math.cos(ca) + de * math.sin(ca)) / r1
    th, w, nu = (cb - ca) % (2 * math.pi), w2 / w1, b.speed_mps / a.speed_mps
    s = solve(x, y, th, w, speed_ratio=nu)
    _, partial = shortfall(x, y, th, w, nu)
    bf = best_piecewise_control(x, y, th, w, segments=3, starts=12, seed=0, nu=nu)
    print(
        f"overtaking at t = {t} s ({math.hypot(dn, de):.1f} m apart, ν = {nu:.3f}, ω = {w:.3f}, "
        f"R1 = {r1:.1f} m): {s.strategy.value} {s.miss * r1:.1f} m, best partial "
        f"{partial * r1:.1f} m, best piecewise {bf.miss * r1:.1f} m (ideal turns, no roll-in)"
    )


if __name__ == "__main__":
    main()
