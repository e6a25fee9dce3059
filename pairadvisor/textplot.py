"""A synthesis diagram as text, for terminals: regions, dispersal curves, triple point."""

from __future__ import annotations

import math

import numpy as np

from advisor import SynthesisDiagram, solve_batch

REGION_CHARS = {0: "r", 1: "l", 2: "+", 3: "-", -1: " "}
LEGEND = (
    "r RR   l LL   + RL   - LR   (blank: diverging start)   # dispersal curves   "
    "T triple point   ^ vehicle 1 at the origin, heading up"
)


def render(diagram: SynthesisDiagram, cols: int = 72, rows: int = 30) -> str:
    """Regions of ``diagram`` on a ``cols`` x ``rows`` character grid (cells twice as tall)."""
    # centred near the triple point, where the three regions meet; vehicle 1 in view
    if diagram.triple is not None:
        cx, cy = 0.8 * diagram.triple.x, 0.8 * diagram.triple.y
        hx = max(1.5, 1.2 * math.hypot(diagram.triple.x, diagram.triple.y))
    else:
        cx, cy, hx = 0.0, 1.0, 2.0
    # a character cell is about twice as tall as wide
    hy = hx * (2.0 * rows / cols)
    xs = cx + np.linspace(-hx, hx, cols)
    ys = cy + np.linspace(hy, -hy, rows)
    X, Y = np.meshgrid(xs, ys)
    sol = solve_batch(X, Y, diagram.theta, diagram.omega, speed_ratio=diagram.speed_ratio)
    grid = [[REGION_CHARS[int(c)] for c in row] for row in sol.code]

    def put(x: float, y: float, ch: str) -> None:
        i = round((x - cx + hx) / (2 * hx) * (cols - 1))
        j = round((cy + hy - y) / (2 * hy) * (rows - 1))
        if 0 <= i < cols and 0 <= j < rows:
            grid[j][i] = ch

    for c in diagram.curves.values():
        for x, y in zip(c.x, c.y, strict=True):
            put(float(x), float(y), "#")
    if diagram.triple is not None:
        put(diagram.triple.x, diagram.triple.y, "T")
    put(0.0, 0.0, "^")
    lines = ["".join(r) for r in grid]
    frame = "+" + "-" * cols + "+"
    body = "\n".join("|" + ln + "|" for ln in lines)
    scale = (
        f"x in [{cx - hx:.2g}, {cx + hx:.2g}], y in [{cy - hy:.2g}, {cy + hy:.2g}] (units of R1)"
    )
    th = f"{diagram.theta / math.pi:.4g} pi"
    head = f"synthesis diagram, theta0 = {th}, omega = {diagram.omega:g}; {scale}"
    return f"{head}\n{frame}\n{body}\n{frame}\n{LEGEND}"
