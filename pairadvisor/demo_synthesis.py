"""``pairadvisor demo --synthesis``: the synthesis against the paper's own figures.

Figure 4's printed values (θ0 = 2π/3, ω = 1) next to the computed ones, the RR-LL maneuver times
of Figures 6 and 7 (θ0 = 5π/6, r_T = 0.6) with the strategy the tie-break picks, and a text
synthesis diagram. Non-dimensional units, as in the paper.
"""

from __future__ import annotations

import json
import math
from typing import TextIO

from advisor import Curve, dispersal_point, solve, synthesis_diagram, triple_point

from . import textplot

#: The values printed in the caption of the paper's Figure 4.
FIGURE4 = {"triple_miss": 0.683, "triple_T_same": 0.771, "triple_T_RL": 1.047, "rrll_T": 0.55}


def compute() -> dict:
    """The computed values: ``figure4`` (triple point and RR-LL point at θ0 = 2π/3, ω = 1, with
    the paper's printed ones) and ``figures6_7`` (the RR-LL point with r_T = 0.6 at θ0 = 5π/6
    for ω = 4 and 0.5, and the strategy ``solve`` picks there)."""
    th4 = 2.0 * math.pi / 3.0
    tp = triple_point(th4, 1.0)
    p = dispersal_point(Curve.RR_LL, th4, 1.0, 0.3)
    fig4 = {
        "theta": th4,
        "omega": 1.0,
        "triple_miss": tp.miss,
        "triple_T_RR": tp.times["RR"],
        "triple_T_LL": tp.times["LL"],
        "triple_T_RL": tp.times["RL"],
        "rrll_miss": 0.3,
        "rrll_T_RR": p.times["RR"],
        "rrll_T_LL": p.times["LL"],
        "paper": FIGURE4,
    }
    th = 5.0 * math.pi / 6.0
    rows = []
    for w in (4.0, 0.5):
        q = dispersal_point(Curve.RR_LL, th, w, 0.6)
        s = solve(q.x, q.y, th, w)
        rows.append(
            {
                "omega": w,
                "x": q.x,
                "y": q.y,
                "T_RR": q.times["RR"],
                "T_LL": q.times["LL"],
                "chosen": s.strategy.value,
                "tie_break": s.tie_break,
                "paper_rule": "RR" if w > 1 else "LL",
            }
        )
    return {"figure4": fig4, "figures6_7": {"theta": th, "miss": 0.6, "rows": rows}}


def run(out: TextIO, *, as_json: bool = False) -> int:
    """Print the comparison on ``out``: a table and a text diagram, or one JSON line with
    ``as_json``. Returns the exit status, 0."""
    data = compute()
    if as_json:
        out.write(json.dumps(data) + "\n")
        return 0
    f4 = data["figure4"]
    w = out.write
    w("pairadvisor: the optimal-turn synthesis of Tarnopolskaya & Fulton, demonstrated\n\n")
    w("Figure 4 (theta0 = 2pi/3, omega = 1)              paper   computed\n")
    w(f"  triple point miss r_T^tp                        0.683   {f4['triple_miss']:.6f}\n")
    w(f"  T_RR = T_LL at the triple point                 0.771   {f4['triple_T_RR']:.6f}")
    w(f" / {f4['triple_T_LL']:.6f}\n")
    w(f"  T_RL at the triple point (longest)              1.047   {f4['triple_T_RL']:.6f}\n")
    w(f"  T_RR = T_LL on the RR-LL curve at r_T = 0.3     0.55    {f4['rrll_T_RR']:.6f}")
    w(f" / {f4['rrll_T_LL']:.6f}\n\n")
    f67 = data["figures6_7"]
    w("Figures 6 and 7 (theta0 = 5pi/6): the RR-LL dispersal point with r_T = 0.6\n")
    w("  omega   start (x, y)          T_RR       T_LL       solve picks   paper's rule\n")
    for r in f67["rows"]:
        tb = " (tie-break)" if r["tie_break"] else ""
        w(f"  {r['omega']:<7g} ({r['x']:+.4f}, {r['y']:.4f})   {r['T_RR']:.6f}   {r['T_LL']:.6f}")
        w(f"   {r['chosen']}{tb:<13} {r['paper_rule']}\n")
    w("\n")
    w(textplot.render(synthesis_diagram(5.0 * math.pi / 6.0, 4.0, n=2)) + "\n\n")
    w("Try: pairadvisor demo --scenario tie_break --fast\n")
    w("     pairadvisor solve --x -0.3 --y 1.1 --theta 5pi/6 --omega 4\n")
    w("     pairadvisor dispersal --curve rr-ll --theta 5pi/6 --omega 4 --miss 0.6 --json\n")
    return 0
