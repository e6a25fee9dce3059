"""The advisory's time series on a recording: several series per entity (one log call each),
their names and colours static (``SeriesLines``, logged once); a value the advisor does not
have is NaN (a gap in the plot)."""

from __future__ import annotations

import math

import rerun as rr

from advisor.physical.advisory import AlertState
from advisor.synthesis.strategies import STRATEGIES

from .plane import STRATEGY_COLORS

STATE_CODE = {
    AlertState.CLEAR: 0,
    AlertState.TRAFFIC: 1,
    AlertState.RESOLUTION: 2,
    AlertState.CLEAR_OF_CONFLICT: 3,
}
NAN = float("nan")


def value(x: float | None) -> float:
    """A series value of ``x``: None and infinities are NaN (a gap)."""
    return NAN if x is None or not math.isfinite(x) else float(x)


def styles(rec: rr.RecordingStream) -> None:
    """The series' names and colours on ``rec``, static (logged once)."""
    names = [s.value for s in STRATEGIES] + [f"{s.value} ideal" for s in STRATEGIES]
    colors = [STRATEGY_COLORS[s] for s in STRATEGIES] * 2
    widths = [2.5] * 4 + [1.0] * 4
    rec.log(
        "advisory/miss/strategies",
        rr.SeriesLines(names=names, colors=colors, widths=widths),
        static=True,
    )
    rec.log(
        "advisory/miss/advised",
        rr.SeriesLines(
            names=["chosen", "partner straight", "one-sided"],
            colors=[(255, 255, 255), (200, 200, 0), (255, 120, 200)],
            widths=[3.0, 1.5, 1.5],
        ),
        static=True,
    )
    rec.log("advisory/time", rr.SeriesLines(names=["to CPA", "to the last moment"]), static=True)
    rec.log("advisory/range", rr.SeriesLines(names=["range"]), static=True)
    rec.log("advisory/state", rr.SeriesLines(names=["alerting state"]), static=True)
    rec.log("link/counts", rr.SeriesLines(names=["malformed", "foreign"]), static=True)


def advisory(rec: rr.RecordingStream, adv) -> None:
    """The advisory ``adv`` on ``rec``: the predicted misses (per strategy, and what was
    advised), range, times, state."""
    if adv.outcomes:
        o = [adv.outcomes.get(s) for s in STRATEGIES]
        vals = [value(x.predicted_miss_m if x else None) for x in o]
        vals += [value(x.ideal_miss_m if x else None) for x in o]
        rec.log("advisory/miss/strategies", rr.Scalars(vals))
    chosen = adv.outcomes.get(adv.strategy) if adv.strategy is not None else None
    partner = chosen.miss_partner_straight_m if chosen is not None else None  # issue 11
    alone = adv.alone.miss_m if adv.alone is not None else None
    if adv.predicted_miss_m is not None or alone is not None:
        rec.log(
            "advisory/miss/advised",
            rr.Scalars([value(adv.predicted_miss_m), value(partner), value(alone)]),
        )
    if adv.range_m is not None and math.isfinite(adv.range_m):
        rec.log("advisory/range", rr.Scalars(adv.range_m))
    if adv.time_to_cpa_s is not None or adv.last_moment_s is not None:
        rec.log("advisory/time", rr.Scalars([value(adv.time_to_cpa_s), value(adv.last_moment_s)]))
    rec.log("advisory/state", rr.Scalars(STATE_CODE[adv.state]))
