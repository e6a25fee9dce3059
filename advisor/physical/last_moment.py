"""The last moment to act: the longest wait before commanding after which the best predicted
miss is still at least the required miss plus the engagement margin.

A coarse scan of ``SCAN_STEPS`` waits up to the straight-line closest approach finds the first
wait that is too late; bisection then narrows it to ``TOLERANCE_S``.
"""

from __future__ import annotations

from dataclasses import dataclass

from .airframes import AlertSettings
from .encounter import Track, straight_line_cpa
from .outcomes import outcomes

SCAN_STEPS = 12  # waits of the coarse scan, evenly up to the closest approach
BISECTIONS = 30  # at most, after the scan
TOLERANCE_S = 0.01  # the bisection stops when the bracket is narrower (s)


@dataclass(frozen=True)
class LastMoment:
    """``wait_s``: seconds from now until the last moment (0 when already late);
    ``best_now_m``: the best predicted miss (m) if commanded now."""

    wait_s: float
    best_now_m: float


def best_predicted_miss_m(ref: Track, other: Track, t_eff: float) -> float:
    """The largest predicted (roll-in) miss (m) over the admissible strategies when the command
    takes effect at ``t_eff`` (s, the advisor's clock); 0 when none is admissible."""
    _, by_strategy = outcomes(ref.at(t_eff), other.at(t_eff))
    return max((o.predicted_miss_m for o in by_strategy.values() if o.admissible), default=0.0)


def last_moment(ref: Track, other: Track, now_s: float, settings: AlertSettings) -> LastMoment:
    """The last moment to act for two tracks at ``now_s`` (s), commands taking effect
    ``settings.latency_s`` after they are sent; the miss needed is ``required_miss_m +
    engage_margin_m``. Raises ``InvalidInputError`` where ``outcomes`` does."""
    need = settings.required_miss_m + settings.engage_margin_m

    def enough(wait: float) -> bool:
        return best_predicted_miss_m(ref, other, now_s + wait + settings.latency_s) >= need

    m0 = best_predicted_miss_m(ref, other, now_s + settings.latency_s)
    if m0 < need:
        return LastMoment(0.0, m0)
    t_cpa, _ = straight_line_cpa(ref, other)
    hi = max(t_cpa, 0.0)
    lo = 0.0
    for k in range(1, SCAN_STEPS + 1):
        w = hi * k / SCAN_STEPS
        if not enough(w):
            hi = w
            break
        lo = w
    else:
        return LastMoment(hi, m0)
    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi)
        if enough(mid):
            lo = mid
        else:
            hi = mid
        if hi - lo < TOLERANCE_S:
            break
    return LastMoment(lo, m0)
