"""Which strategy to fly: the paper's rule, the choice at engagement, and the committed
strategy with its switching hysteresis.

* The paper's rule (``closest_approach.paper_rule``): the largest miss; within ``tie_tol_m``
  of it, the shortest maneuver (the tie-break on a dispersal curve).
* At engagement: the paper's rule on the *ideal* misses, unless roll-in makes another
  strategy's *predicted* miss better by more than ``switch_margin_m``, then the paper's rule on
  the predicted misses. Two preferences may then move it to a strategy nearly as good: a firm
  one over a fragile one (``need_m``), and one whose ownship half alone — the partner doing
  nothing — still clears the required miss (``required_m``, ``robust_alternative``).
* Committed: a switch only when the strategy stops being admissible, or the best by the
  paper's rule on the predicted misses beats it by more than ``switch_margin_m``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..synthesis import closest_approach
from ..synthesis.strategies import STRATEGIES, Strategy
from .outcomes import Outcome

#: By strategy, (miss in metres, time in seconds), ``None`` where the strategy is not admissible.
MissesAndTimes = Mapping[Strategy, tuple[float | None, float | None]]


@dataclass(frozen=True)
class Switch:
    """A change of the committed strategy, and why (the advisory's reason)."""

    strategy: Strategy
    reason: str


def paper_choice(values: MissesAndTimes, tie_tol_m: float) -> tuple[Strategy | None, bool]:
    """The paper's rule on ``values`` (in the order of ``STRATEGIES``): the winner, or ``None``
    when no strategy is admissible, and whether the tie-break (within ``tie_tol_m``, m)
    decided."""
    miss = np.array([v[0] if v[0] is not None else -1.0 for v in values.values()])
    time = np.array([v[1] if v[1] is not None else 0.0 for v in values.values()])
    status = np.array(
        [
            closest_approach.OK if v[0] is not None else closest_approach.NO_ROOT
            for v in values.values()
        ]
    )
    winner, tie, _, _ = closest_approach.paper_rule(miss, time, status, tie_tol_m)
    return (None if winner < 0 else STRATEGIES[winner]), bool(tie)


def ideal(by_strategy: Mapping[Strategy, Outcome]) -> MissesAndTimes:
    """The ideal (paper's) misses and times of ``by_strategy``."""
    return {s: (o.ideal_miss_m, o.ideal_time_s) for s, o in by_strategy.items()}


def predicted(by_strategy: Mapping[Strategy, Outcome]) -> MissesAndTimes:
    """The predicted (roll-in) misses and times of ``by_strategy``."""
    return {s: (o.predicted_miss_m, o.predicted_time_s) for s, o in by_strategy.items()}


def engagement_choice(
    by_strategy: Mapping[Strategy, Outcome],
    tie_tol_m: float,
    switch_margin_m: float,
    need_m: float | None = None,
    *,
    required_m: float | None = None,
) -> tuple[Strategy | None, bool]:
    """The strategy to engage with (``None`` when none is admissible), and whether the
    tie-break decided. Tolerance and margin in metres (see the module docstring).

    ``by_strategy``: every strategy's ``Outcome`` (ideal and predicted misses in m, times in s)
    if commanded now. ``tie_tol_m``: misses within this of the best (m) are tied, the shortest
    maneuver then wins (the paper's tie-break on a dispersal curve, Section VI).
    ``switch_margin_m``: how much (m) the predicted miss of the paper's choice on the predicted
    misses must beat the predicted miss of its choice on the ideal misses for the former to be
    engaged. ``need_m``: when the choice is ``fragile`` (its closest approach a near-tangency
    that telemetry noise can remove) and a strategy that is not has a predicted miss of at least
    this (m), the paper's rule on the predicted misses of those is engaged instead (``None``:
    no such preference). ``required_m``: the required miss (m); when the choice so far would
    not keep it if either vehicle's partner did nothing (``Outcome.miss_partner_straight_m``
    below it), a strategy within ``switch_margin_m`` of it whose halves alone do keep it is
    engaged instead (``robust_alternative``; ``None``: no such preference, the choice as
    without it). Returns (strategy or ``None``, whether the tie-break decided that choice)."""
    choice, tie = _firm_choice(by_strategy, tie_tol_m, switch_margin_m, need_m)
    if required_m is None or choice is None:
        return choice, tie
    alt = _robust(by_strategy, choice, tie_tol_m, switch_margin_m, required_m)
    return (choice, tie) if alt is None else alt


def robust_alternative(
    by_strategy: Mapping[Strategy, Outcome],
    choice: Strategy,
    tie_tol_m: float,
    switch_margin_m: float,
    required_m: float,
) -> Switch | None:
    """The strategy to engage instead of ``choice`` because it keeps the required miss even if
    the partner does nothing, with the advisory's reason; ``None`` to keep ``choice``.

    ``by_strategy``: every strategy's ``Outcome`` if commanded now (predicted misses and
    ``miss_partner_straight_m`` in m, times in s). ``choice``: the strategy chosen so far.
    When its ``miss_partner_straight_m`` is below ``required_m`` (m; ``None`` counts as below),
    the candidates are the strategies whose predicted (cooperative) miss is within
    ``switch_margin_m`` (m) of the choice's and whose ``miss_partner_straight_m`` is at least
    ``required_m``, not fragile unless ``choice`` is (a firm choice is not traded for a
    fragile one); the paper's rule on their predicted misses (ties within ``tie_tol_m`` m:
    the shortest maneuver) picks one. ``None`` when ``choice`` already clears, or none
    does."""
    alt = _robust(by_strategy, choice, tie_tol_m, switch_margin_m, required_m)
    if alt is None:
        return None
    c, a = by_strategy[choice], by_strategy[alt[0]]
    alone = "none" if c.miss_partner_straight_m is None else f"{c.miss_partner_straight_m:.1f} m"
    return Switch(
        alt[0],
        f"{alt[0].value} instead of {choice.value}: {choice.value} with one vehicle alone "
        f"gives {alone}, below the required {required_m:g} m; {alt[0].value} keeps "
        f"{a.miss_partner_straight_m:.1f} m alone and {a.predicted_miss_m:.1f} m together "
        f"({c.predicted_miss_m:.1f} m)",
    )


def _robust(
    by_strategy: Mapping[Strategy, Outcome],
    choice: Strategy,
    tie_tol_m: float,
    switch_margin_m: float,
    required_m: float,
) -> tuple[Strategy, bool] | None:
    """``robust_alternative``'s strategy and whether the tie-break decided among the
    candidates, or ``None``."""
    c = by_strategy[choice]
    if c.predicted_miss_m is None:
        return None
    if c.miss_partner_straight_m is not None and c.miss_partner_straight_m >= required_m:
        return None
    floor = c.predicted_miss_m - switch_margin_m

    def ok(o: Outcome) -> bool:
        return (
            o.predicted_miss_m is not None
            and o.predicted_miss_m >= floor
            and o.miss_partner_straight_m is not None
            and o.miss_partner_straight_m >= required_m
            and (c.fragile or not o.fragile)
        )

    cands = {
        s: ((o.predicted_miss_m, o.predicted_time_s) if ok(o) else (None, None))
        for s, o in by_strategy.items()
    }
    alt, tie = paper_choice(cands, tie_tol_m)
    return None if alt is None else (alt, tie)


def _firm_choice(
    by_strategy: Mapping[Strategy, Outcome],
    tie_tol_m: float,
    switch_margin_m: float,
    need_m: float | None,
) -> tuple[Strategy | None, bool]:
    """The engagement choice with the preference of a firm strategy (``need_m``) only."""
    choice, tie = _engagement_choice(by_strategy, tie_tol_m, switch_margin_m)
    if need_m is None or choice is None or not by_strategy[choice].fragile:
        return choice, tie
    firm = {
        s: (v if not by_strategy[s].fragile and (v[0] or -1.0) >= need_m else (None, None))
        for s, v in predicted(by_strategy).items()
    }
    robust, rtie = paper_choice(firm, tie_tol_m)
    return (choice, tie) if robust is None else (robust, rtie)


def _engagement_choice(
    by_strategy: Mapping[Strategy, Outcome], tie_tol_m: float, switch_margin_m: float
) -> tuple[Strategy | None, bool]:
    by_ideal, tie = paper_choice(ideal(by_strategy), tie_tol_m)
    by_predicted, ptie = paper_choice(predicted(by_strategy), tie_tol_m)
    if by_predicted is None:
        return None, False
    if by_ideal is None or by_strategy[by_ideal].predicted_miss_m is None:
        return by_predicted, ptie
    gain = by_strategy[by_predicted].predicted_miss_m - by_strategy[by_ideal].predicted_miss_m
    if gain > switch_margin_m:
        return by_predicted, ptie
    return by_ideal, tie


def committed_choice(
    current: Strategy,
    by_strategy: Mapping[Strategy, Outcome],
    tie_tol_m: float,
    switch_margin_m: float,
) -> Switch | None:
    """The switch away from the committed ``current`` strategy, or ``None`` to hold it:
    when it is no longer admissible, or the paper's rule on the predicted misses prefers
    another by more than ``switch_margin_m`` (m).

    ``by_strategy``: every strategy's ``Outcome`` (predicted misses in m, times in s) if
    commanded now; only the predicted misses count here. ``tie_tol_m``: misses within this of
    the best (m) are tied in the paper's rule (the shortest maneuver wins, Section VI). Returns
    a ``Switch`` to the paper's choice with the advisory's reason, or ``None`` (also when no
    strategy is admissible)."""
    best, _ = paper_choice(predicted(by_strategy), tie_tol_m)
    if best is None or best is current:
        return None
    cur = by_strategy[current]
    if not cur.admissible:
        return Switch(best, f"{current.value} no longer admissible: switch to {best.value}")
    gain = by_strategy[best].predicted_miss_m - cur.predicted_miss_m
    if gain > switch_margin_m:
        return Switch(best, f"{best.value} beats {current.value} by {gain:.1f} m: switch")
    return None
