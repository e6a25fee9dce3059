"""The last moment to act: the longest wait before commanding after which the best predicted
miss is still at least the required miss plus the engagement margin.

A coarse scan of ``SCAN_STEPS`` waits up to the straight-line closest approach finds the first
wait that is too late; bisection then narrows it to ``TOLERANCE_S``. A ``hint`` (where the last
moment should be now: the previous cycle's, one cycle on) makes the bisection's first split a
bracket of 2 ``TOLERANCE_S`` around it: when it holds, four evaluations instead of ~8, and the
answer meets the same tolerance (the scan, which guarantees the first failure on its grid, is
never skipped).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from ..synthesis.strategies import Strategy
from .airframes import AlertSettings
from .alone import Alone, robust_alone
from .encounter import Nondimensional, Track, pair_at, straight_line_cpa
from .outcomes import Outcome, outcomes

SCAN_STEPS = 12  # waits of the coarse scan, evenly up to the closest approach
BISECTIONS = 30  # at most, after the scan
TOLERANCE_S = 0.01  # the bisection stops when the bracket is narrower (s)


@dataclass(frozen=True)
class LastMoment:
    """``wait_s``: seconds from now until the last moment (0 when already late);
    ``best_now_m``: the best predicted miss (m) if commanded now; ``pair`` and ``outcomes``:
    the pair and every strategy's outcome if commanded now (``outcomes.outcomes`` at now +
    latency)."""

    wait_s: float
    best_now_m: float
    pair: Nondimensional
    outcomes: Mapping[Strategy, Outcome]


def commanded_at(
    ref: Track, other: Track, t_eff: float, *, family: bool = True, alone_misses: bool = True
) -> tuple[Nondimensional, dict[Strategy, Outcome], float]:
    """The pair, every strategy's outcome and the largest predicted (roll-in) miss (m; 0 when
    no strategy is admissible) when the command takes effect at ``t_eff`` (s, the advisor's
    clock).

    ``ref`` (the paper's vehicle 1) and ``other``: the two vehicles' ``Track`` (m, rad, s),
    dead-reckoned along their current turns to ``t_eff`` (``pair_at``) before
    ``outcomes.outcomes`` is evaluated (``family``: with the unequal-speed switches;
    ``alone_misses``: with the partner-does-nothing misses, as there).
    Raises ``InvalidInputError`` where ``outcomes`` does."""
    pair, by_strategy = outcomes(
        *pair_at(ref, other, t_eff), family=family, alone_misses=alone_misses
    )
    best = max((o.predicted_miss_m for o in by_strategy.values() if o.admissible), default=0.0)
    return pair, by_strategy, best


def alone_at(
    ref: Track,
    other: Track,
    t_eff: float,
    sysid: int,
    tie_tol_m: float,
    thirds: Sequence[Track] = (),
    settings: AlertSettings | None = None,
) -> Alone:
    """``alone.robust_alone`` for vehicle ``sysid`` (one of the two tracks ``ref`` and
    ``other``) maneuvering alone when its command takes effect at ``t_eff`` (s), misses within
    ``tie_tol_m`` (m) tied: the tracks dead-reckoned there first; with
    ``thirds`` (at ``t_eff``) and ``settings`` its paths kept clear of them too."""
    a, b = pair_at(ref, other, t_eff)
    own, partner = (a, b) if a.sysid == sysid else (b, a)
    return robust_alone(own, partner, tie_tol_m, thirds, settings)


def last_moment(
    ref: Track,
    other: Track,
    now_s: float,
    settings: AlertSettings,
    alone_sysid: int | None = None,
    hint_s: float | None = None,
) -> LastMoment:
    """The last moment to act for two tracks at ``now_s`` (s), commands taking effect
    ``settings.latency_s`` after they are sent; the miss needed is ``required_miss_m +
    engage_margin_m``. Raises ``InvalidInputError`` where ``outcomes`` does.

    ``ref`` (the paper's vehicle 1) and ``other``: the two vehicles' ``Track`` (m, rad, s).
    The waits scanned run up to the straight-line closest approach of the tracks as given
    (``straight_line_cpa``, from ``ref.time_s``). Returns the ``LastMoment``: the wait (s,
    within ``TOLERANCE_S``; 0 when commanding now already falls short) and the pair and
    outcomes if commanded now. ``alone_sysid``: only that vehicle can maneuver (its partner
    does not comply or may not be commanded): the miss is its worse case alone
    (``alone.robust_alone``), not the cooperative strategies'. ``hint_s``: where the wait is
    expected (s from now; module docstring), or None."""
    need = settings.required_miss_m + settings.engage_margin_m

    def enough(wait: float) -> bool:
        t_eff = now_s + wait + settings.latency_s
        if alone_sysid is not None:
            return (
                alone_at(ref, other, t_eff, alone_sysid, settings.tie_tol_m).miss_m or 0.0
            ) >= need
        # the constant pairs first: the switches cost more and only add where they fall short;
        # the scan needs only the best miss, not what each vehicle would give alone
        if commanded_at(ref, other, t_eff, family=False, alone_misses=False)[2] >= need:
            return True
        return commanded_at(ref, other, t_eff, alone_misses=False)[2] >= need

    pair, by_strategy, m0 = commanded_at(ref, other, now_s + settings.latency_s)
    if alone_sysid is not None:
        t_eff = now_s + settings.latency_s
        m0 = alone_at(ref, other, t_eff, alone_sysid, settings.tie_tol_m).miss_m or 0.0
    if m0 < need:
        return LastMoment(0.0, m0, pair, by_strategy)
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
        return LastMoment(hi, m0, pair, by_strategy)
    lo, hi = _hinted(enough, lo, hi, hint_s)
    for _ in range(BISECTIONS):
        if hi - lo < TOLERANCE_S:
            break
        mid = 0.5 * (lo + hi)
        if enough(mid):
            lo = mid
        else:
            hi = mid
        if hi - lo < TOLERANCE_S:
            break
    return LastMoment(lo, m0, pair, by_strategy)


def _hinted(enough, lo: float, hi: float, hint_s: float | None) -> tuple[float, float]:
    """The bracket [``lo``, ``hi``] (s; ``enough(lo)``, not ``enough(hi)``) narrowed around
    ``hint_s`` as far as ``enough`` confirms it: to 2 ``TOLERANCE_S`` when the hint is right
    (a previous answer lies up to ``TOLERANCE_S`` below the last moment, and the encounter
    drifts a few ms a cycle), else by what the two evaluations showed."""
    if hint_s is None:
        return lo, hi
    centre = hint_s + 0.5 * TOLERANCE_S
    if not lo + TOLERANCE_S < centre < hi - TOLERANCE_S:
        return lo, hi
    a, b = centre - TOLERANCE_S, centre + TOLERANCE_S
    if not enough(a):
        return lo, a
    if enough(b):
        return b, hi
    return a, b


#: A previous last moment older than this (s) gives no hint.
HINT_MAX_AGE_S = 0.5


def hint_from(previous: tuple[float, float] | None, now_s: float) -> float | None:
    """Where the last moment should be at ``now_s`` (s from then): the ``previous`` one
    (advisor time s, wait s), that much later; None without one within ``HINT_MAX_AGE_S``."""
    if previous is None or not 0.0 < now_s - previous[0] <= HINT_MAX_AGE_S:
        return None
    return previous[1] - (now_s - previous[0])
