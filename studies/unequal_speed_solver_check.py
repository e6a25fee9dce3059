"""The solver against the brute force at unequal speeds and turn rates (issue 10's evidence).

Reads the rows saved by ``studies/unequal_speed_controls.py --save`` (each: a state, the
6-segment brute force's best miss — on its own grid and re-scored on a 20x finer one — and the
study's own family), solves every state with ``advisor.solve(..., speed_ratio=ν)`` and prints
the relative gap (brute force − solver) / solver, largest and median, by ν and by |θ| band,
and the states where it is largest. The brute force imports nothing from ``advisor``; this
script is only the comparison.

    .venv/bin/python studies/unequal_speed_solver_check.py ROWS.json [ROWS.json ...]

Producing the rows (about 3 s of CPU a state; shard it): ``python
studies/unequal_speed_controls.py --per-cell 58 --seed 9000 --shard i/8 --save s_i.json``
for i = 0..7 gives 2030 states over ν in {0.25, 0.5, 0.8, 0.9, 1.25, 2, 4} and ω in
{1/8, 1/2, 1, 2, 8}.
"""

from __future__ import annotations

import itertools
import json
import math
import sys
from pathlib import Path

import numpy as np

from advisor import solve

BANDS_DEG = (0.0, 20.0, 60.0, 120.0, 180.0)


def _band(theta: float) -> str:
    a = abs(math.degrees(math.remainder(theta, 2 * math.pi)))
    for lo, hi in itertools.pairwise(BANDS_DEG):
        if lo <= a < hi or (hi == BANDS_DEG[-1] and a == hi):
            return f"[{lo:.0f},{hi:.0f})"
    raise AssertionError(a)


def gaps(rows: list[dict]) -> list[dict]:
    """Per row: the solver's choice and the relative gap of the brute force's best over it."""
    out = []
    for r in rows:
        s = solve(r["x"], r["y"], r["theta"], r["omega"], speed_ratio=r["nu"])
        bf = max(r["bf"], r["bf_fine"])
        out.append(
            dict(
                nu=r["nu"], omega=r["omega"], theta=r["theta"], x=r["x"], y=r["y"],
                band=_band(r["theta"]), strategy=s.strategy.value, miss=s.miss, bf=bf,
                switch=None if s.switch is None else s.switch.to_dict(),
                gap=(bf - s.miss) / s.miss,
            )
        )  # fmt: skip
    return out


def report(out: list[dict]) -> None:
    """Print the tables of ``gaps``' rows."""
    bands = [f"[{lo:.0f},{hi:.0f})" for lo, hi in itertools.pairwise(BANDS_DEG)]
    g_all = np.array([o["gap"] for o in out])
    n_sw = sum(o["switch"] is not None for o in out)
    print(f"{len(out)} states; gap = (brute force - solve) / solve; positive: brute force better")
    print(f"largest gap {g_all.max():.2e}, above 1e-3: {(g_all > 1e-3).sum()}, above 1e-6: "
          f"{(g_all > 1e-6).sum()}; the solver's choice has a switch in {n_sw} states")  # fmt: skip
    print(f"\nlargest gap (n) by ν and |θ| band (degrees)\n{'ν':>5}  " + "  ".join(
        f"{b:>18}" for b in bands) + f"  {'all':>18}")  # fmt: skip
    for nu in sorted({o["nu"] for o in out}):
        cells = []
        for b in [*bands, None]:
            g = [o["gap"] for o in out if o["nu"] == nu and (b is None or o["band"] == b)]
            cells.append(f"{max(g):>11.1e} ({len(g):>4})" if g else f"{'-':>18}")
        print(f"{nu:>5}  " + "  ".join(cells))
    print("\nlargest gaps:")
    for o in sorted(out, key=lambda o: -o["gap"])[:5]:
        print(f"  {o['gap']:.2e}  ν={o['nu']} ω={o['omega']} θ={o['theta']:.4f} "
              f"x={o['x']:.4f} y={o['y']:.4f}  {o['strategy']} {o['switch']}")  # fmt: skip


def main(argv: list[str]) -> None:
    if not argv:  # run.py study runs every study bare: this one needs the saved rows
        print(__doc__.split("\n\n")[2].strip())
        return
    rows = [r for f in argv for r in json.loads(Path(f).read_text())["rows"]]
    report(gaps(rows))


if __name__ == "__main__":
    main(sys.argv[1:])
