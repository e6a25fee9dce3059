"""The paper's plane on a recording: the synthesis diagram under ``relative/`` (regions, with a
paler shade where the slower vehicle switches to straight flight, legend, title, zero range-rate
line, dispersal curves and triple point at ν = 1, trajectories). Part of the recorder: fed a
diagram, it decides nothing; rerun's 2D y points down, so everything is logged as (x, -y).
"""

from __future__ import annotations

import math

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from advisor import Curve, SynthesisDiagram, synthesis_diagram, triple_point
from advisor.errors import AdvisorError
from advisor.synthesis.diagram import SWITCH_CLASS, class_label, default_extent
from advisor.synthesis.strategies import STRATEGIES, Strategy

STRATEGY_COLORS = {
    Strategy.RR: (214, 39, 40),
    Strategy.LL: (31, 119, 180),
    Strategy.RL: (44, 160, 44),
    Strategy.LR: (148, 103, 189),
}
#: Grid of the relative plane in a flight (equal speeds).
DIAGRAM_GRID = 61
#: Grid of the relative plane at ν ≠ 1 in a flight: a cell costs 10-20 times more there (each
#: strategy searches its switch time, ~30-45 µs a cell on this machine), and the recorder runs
#: inside the advisory loop: 25 x 25 keeps a redraw near 20-30 ms, 61 x 61 at ν = 1 is ~9 ms.
DIAGRAM_GRID_UNEQUAL = 25
#: Class ids of the regions: strategies 0..3, diverging 4, strategy k with switch SWITCH_ID + k.
DIVERGING_ID = 4
SWITCH_ID = 5


def _pale(color: tuple[int, int, int]) -> tuple[int, int, int]:
    """The strategy's colour halfway to white: the same strategy with a switch to straight."""
    return tuple((c + 255 + 1) // 2 for c in color)  # type: ignore[return-value]


def diagram_blueprint(title: str = "") -> rrb.Blueprint:
    """The synthesis diagram alone (``pairadvisor diagram``); ``title`` (e.g. θ0, ω, ν) goes
    into the view's name."""
    name = "synthesis of optimal control (units of R1)"
    return rrb.Blueprint(
        rrb.Spatial2DView(origin="relative", name=f"{name}: {title}" if title else name),
        collapse_panels=True,
    )


def diagram_title(theta: float, omega: float, speed_ratio: float = 1.0) -> str:
    """The title "theta0 = ... rad (... pi), omega = ..., nu = ..." of a diagram for ``theta``
    (θ0, rad), ``omega`` (ω) and ``speed_ratio`` (ν)."""
    return (
        f"theta0 = {theta:.4g} rad ({theta / math.pi:.4g} pi), omega = {omega:.4g}, "
        f"nu = {speed_ratio:.4g}"
    )


def annotation_context() -> rr.AnnotationContext:
    """The region classes' names and colours (logged once, static, on ``relative``)."""
    return rr.AnnotationContext(
        [(s.code, s.value, STRATEGY_COLORS[s]) for s in STRATEGIES]
        + [(DIVERGING_ID, "diverging", (60, 60, 60))]
        + [
            (SWITCH_ID + s.code, class_label(SWITCH_CLASS + s.code), _pale(STRATEGY_COLORS[s]))
            for s in STRATEGIES
        ]
    )


def region_class_ids(d: SynthesisDiagram) -> np.ndarray:
    """The recording's class id of every cell of ``d`` (``STRATEGY_COLORS`` codes 0..3,
    ``DIVERGING_ID``, ``SWITCH_ID`` + code where the chosen maneuver switches)."""
    return _class_ids(d.classes)


def _class_ids(classes) -> np.ndarray:
    """``SynthesisDiagram.classes`` values to the recording's class ids."""
    cls = np.asarray(classes, dtype=np.int64)
    ids = np.where(cls >= SWITCH_CLASS, cls - SWITCH_CLASS + SWITCH_ID, cls)
    return np.where(cls < 0, DIVERGING_ID, ids).astype(np.uint16)


def _diagram_extent(
    theta: float, omega: float, around: tuple[float, float] | None, speed_ratio: float = 1.0
):
    """Half-width (R1) of a diagram holding the triple point (at ν = 1; at ν ≠ 1 the
    diagram's default extent) and the point ``around`` (None: the diagram's own default)."""
    if around is None:
        return None
    extent = max(2.0, 1.3 * math.hypot(*around))
    if speed_ratio != 1.0:
        try:
            return min(40.0, max(extent, default_extent(theta, omega, speed_ratio)))
        except (AdvisorError, ZeroDivisionError, ValueError):
            return min(40.0, extent)
    try:
        tp = triple_point(theta, omega)
    except AdvisorError:
        return extent
    return min(40.0, max(extent, 1.3 * math.hypot(tp.x, tp.y)))


def log_diagram(
    rec: rr.RecordingStream,
    theta: float,
    omega: float,
    *,
    speed_ratio: float = 1.0,
    around: tuple[float, float] | None = None,
    n: int = DIAGRAM_GRID,
    trajectories: bool = False,
    strict: bool = False,
    note_event: bool = False,
) -> None:
    """The synthesis diagram for ``theta`` (θ0, rad), ``omega`` (ω) and ``speed_ratio`` (ν) on
    the recording ``rec`` under ``relative/`` (units of R1), wide enough to hold the triple
    point (ν = 1) and the point ``around`` (x, y in R1), on an ``n`` x ``n`` grid, with the
    optimal ``trajectories`` if asked (ν = 1: they start on the dispersal curves). Where no
    diagram exists (θ0 = 0 at ν = 1, an unsupported ω or ν) an event says so, or with
    ``strict`` the error is raised. ``note_event``: also say in ``events`` what a ν ≠ 1
    diagram leaves out (the title says it briefly in any case)."""
    try:
        d = synthesis_diagram(
            theta,
            omega,
            speed_ratio=speed_ratio,
            n=n,
            extent=_diagram_extent(theta, omega, around, speed_ratio),
        )
    except AdvisorError as e:
        if strict:
            raise
        for name in ("regions", "legend", "title"):
            rec.log(f"relative/{name}", rr.Clear(recursive=True))
        rec.log("events", rr.TextLog(f"no synthesis diagram here: {e}", level="INFO"))
        return
    _log_regions(rec, d)
    _log_axes(rec, d)
    _log_legend(rec, d)
    _log_curves(rec, d)
    if trajectories:
        _log_trajectories(rec, d)
    if note_event and d.note is not None:
        rec.log("events", rr.TextLog(d.note, level="INFO"))


def _log_regions(rec: rr.RecordingStream, d: SynthesisDiagram) -> None:
    """Each grid start coloured by its optimal strategy (paler where the slower vehicle
    switches to straight flight), and the zero range-rate line."""
    X, Y = np.meshgrid(d.x, d.y)
    codes = region_class_ids(d)
    cell = (d.x[1] - d.x[0]) * 0.5
    rec.log(
        "relative/regions",
        rr.Points2D(
            np.c_[X.ravel(), -Y.ravel()], class_ids=codes.ravel(), radii=[cell], draw_order=1.0
        ),  # under every line (rerun draws points at 30, lines at 20 by default)
    )
    z = d.zero_range_rate
    rec.log(
        "relative/zero_range_rate", rr.LineStrips2D([np.c_[z.x, -z.y]], colors=[(255, 255, 255)])
    )


def _log_axes(rec: rr.RecordingStream, d: SynthesisDiagram) -> None:
    """The x and y axes through vehicle 1 (the origin), named at their ends with their values
    (R1), drawn over the regions."""
    e = d.extent
    rec.log(
        "relative/axes",
        rr.LineStrips2D(
            [[[-e, 0.0], [e, 0.0]], [[0.0, e], [0.0, -e]]],
            colors=[(230, 230, 230)],
            radii=rr.Radius.ui_points(1.0),
            draw_order=15.0,
        ),
    )
    rec.log(
        "relative/axes/ends",
        rr.Points2D(
            [[-e, 0.0], [e, 0.0], [0.0, e], [0.0, -e]],
            labels=[f"{-e:.3g}", f"x = {e:.3g} R1 (right)", f"{-e:.3g}", f"y = {e:.3g} R1 (ahead)"],
            colors=[(230, 230, 230)],
            radii=rr.Radius.ui_points(2.0),
            show_labels=True,
            draw_order=15.0,
        ),
    )


def _log_legend(rec: rr.RecordingStream, d: SynthesisDiagram) -> None:
    """A title above the grid (θ0, ω, ν) and, right of it, one labelled swatch per region class
    present (the switching vehicle named)."""
    e = d.extent
    title = diagram_title(d.theta, d.omega, d.speed_ratio)
    if d.note is not None:
        title += " (no dispersal curves: equal-speed theory)"
    rec.log(
        "relative/title",
        rr.Points2D(
            [[-e, -1.1 * e]],
            labels=[title],
            radii=[0.0],
            colors=[(255, 255, 255)],
            show_labels=True,
        ),
    )
    present = [int(c) for c in np.unique(d.classes)]
    present = [c for c in present if c >= 0] + [c for c in present if c < 0]  # diverging last
    ids = _class_ids(present)
    labels = [class_label(c, d.switching_vehicle) for c in present]
    k = np.arange(len(ids))
    rec.log(
        "relative/legend",
        rr.Points2D(
            np.c_[np.full(len(ids), 1.1 * e), -e + 0.12 * e * k],
            class_ids=ids,
            labels=labels,
            radii=[0.03 * e],
            show_labels=True,
        ),
    )


def _log_curves(rec: rr.RecordingStream, d: SynthesisDiagram) -> None:
    """The dispersal curves clipped to the diagram's frame, and the triple point; curves and
    a triple point that do not exist for this (θ0, ω) are cleared."""
    box = d.extent * 1.05
    for c, curve in d.curves.items():
        inside = (np.abs(curve.x) <= box) & (np.abs(curve.y) <= box)  # the diagram's frame
        rec.log(
            f"relative/curves/{c.value}",
            rr.LineStrips2D(
                [np.c_[curve.x[inside], -curve.y[inside]]], colors=[(255, 215, 0)], radii=[0.02]
            ),
        )
    for name in (c.value for c in Curve):
        if Curve(name) not in d.curves:
            rec.log(f"relative/curves/{name}", rr.Clear(recursive=False))
    if d.triple is None:
        rec.log("relative/triple", rr.Clear(recursive=False))
        return
    rec.log(
        "relative/triple",
        rr.Points2D(
            [[d.triple.x, -d.triple.y]],
            labels=["triple point"],
            colors=[(255, 215, 0)],
            radii=[0.05],
        ),
    )


def _log_trajectories(rec: rr.RecordingStream, d: SynthesisDiagram) -> None:
    """The optimal trajectories from the reference dispersal point and the triple point, and
    the terminal zero range-rate lines (16) on which they end."""
    for i, tr in enumerate(d.trajectories):
        strip = np.c_[tr.x, -tr.y]
        base = f"relative/trajectories/{i}_{tr.strategy.value}"
        # white over a dark outline, over the regions: never lost in its own region's colour
        rec.log(
            f"{base}/outline",
            rr.LineStrips2D([strip], colors=[(0, 0, 0)], radii=rr.Radius.ui_points(4.0),
                            draw_order=19.0),
        )  # fmt: skip
        rec.log(
            base,
            rr.LineStrips2D([strip], colors=[(255, 255, 255)], radii=rr.Radius.ui_points(1.8),
                            draw_order=20.0),
        )  # fmt: skip
        rec.log(  # named where it ends (the starts coincide: labels there overlap)
            f"{base}/end",
            rr.Points2D([strip[-1]], labels=[f"{tr.label} ({tr.strategy.value})"],
                        colors=[STRATEGY_COLORS[tr.strategy]], radii=rr.Radius.ui_points(4.0),
                        show_labels=True, draw_order=21.0),
        )  # fmt: skip
    for s, line in d.terminal_lines.items():
        rec.log(
            f"relative/terminal_zero_range_rate/{s.value}",
            rr.LineStrips2D([np.c_[line.x, -line.y]], colors=[STRATEGY_COLORS[s]]),
        )
