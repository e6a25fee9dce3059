"""Flying a committed strategy: its outcome at every update, at whatever speed ratio.

The supported speed ratios (``outcomes.speed_ratio_supported``, [0.25, 4]) limit the
*choice* of a strategy: outside them the strategy family is not shown to hold the best
control, so no new resolution is engaged there (``last_moment`` refuses). They do not limit
*flying* a strategy already committed: a speed change mid-turn (a copter slowing in its turn
against a fast plane, ν 0.26 → 0.2) must not leave the pair without a command while they
still converge — a refusal in front of a conflict is the worst answer. So once in
``resolution`` every strategy is evaluated at the actual ν (the
closest-approach kernel is exact at any ν), and the usual committed rule applies
(``choice.committed_choice``): hold, unless the committed strategy stops being admissible or
another's predicted miss beats it by more than ``switch_margin_m``. Both sides of that
comparison are exact evaluations of what would be commanded, so the switch stays sound; what
is lost outside the range is only the guarantee that no other control does better, and the
advisory's note says so.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from ..synthesis.strategies import Strategy
from .airframes import AlertSettings
from .choice import Switch, committed_choice
from .encounter import Nondimensional, Track, pair_at
from .outcomes import Outcome, outcomes, speed_ratio_note, speed_ratio_supported

#: The advisory's note while a committed strategy is flown at an unsupported speed ratio.
OUTSIDE_NOTE = (
    "speed ratio {nu:.4g} outside [0.25, 4]: {action} {strategy}; its predicted miss is "
    "exact at this ratio, optimality not guaranteed"
)


@dataclass(frozen=True)
class Committed:
    """One update of a committed resolution: the pair and every strategy's ``Outcome`` (m, s)
    when the command takes effect, the ``Switch`` to make (``None`` to hold), whether the
    speed ratio is outside the supported range, and the advisory's ``note``."""

    pair: Nondimensional
    outcomes: Mapping[Strategy, Outcome]
    switch: Switch | None
    outside: bool
    note: str


def fly_committed(
    current: Strategy,
    ref: Track,
    other: Track,
    t_eff: float,
    settings: AlertSettings,
    straight_sysid: int | None = None,
) -> Committed:
    """The committed strategy ``current`` evaluated, with the switching rule, when the command
    takes effect at ``t_eff`` (s, the advisor's clock), at any speed ratio.

    ``ref`` (the paper's vehicle 1) and ``other``: the two vehicles' ``Track`` (m, rad, s),
    dead-reckoned along their current turns to ``t_eff``. ``settings``: ``tie_tol_m`` and
    ``switch_margin_m`` (m) are read. Returns the ``Committed`` update; outside the supported
    speed ratios its note (``OUTSIDE_NOTE``) names the strategy held or switched to. Raises
    ``InvalidInputError`` where ``outcomes.outcomes`` does for another reason than the speed
    ratio (a vehicle below ``encounter.MIN_SPEED_MPS``). ``straight_sysid``: the vehicle the
    plan has already sent straight (it stays straight in every strategy, ``outcomes``)."""
    pair, by_strategy = outcomes(
        *pair_at(ref, other, t_eff), check_speed_ratio=False, straight_sysid=straight_sysid
    )
    switch = committed_choice(current, by_strategy, settings.tie_tol_m, settings.switch_margin_m)
    if speed_ratio_supported(pair.speed_ratio):
        return Committed(pair, by_strategy, switch, False, speed_ratio_note(pair))
    action, flown = (
        ("holding the committed", current) if switch is None else ("switched to", switch.strategy)
    )
    note = OUTSIDE_NOTE.format(nu=pair.speed_ratio, action=action, strategy=flown.value)
    return Committed(pair, by_strategy, switch, True, note)
