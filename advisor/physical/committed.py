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

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from ..synthesis.strategies import Strategy
from .airframes import AlertSettings
from .choice import Switch, committed_choice
from .encounter import Nondimensional, Track, pair_at
from .outcomes import Outcome, outcomes, speed_ratio_note, speed_ratio_supported
from .third_party import screen, third_party_miss_m

#: The advisory's note while a committed strategy is flown at an unsupported speed ratio.
OUTSIDE_NOTE = (
    "speed ratio {nu:.4g} outside [0.25, 4]: {action} {strategy}; its predicted miss is "
    "exact at this ratio, optimality not guaranteed"
)


@dataclass(frozen=True)
class Committed:
    """One update of a committed resolution: the pair and every strategy's ``Outcome`` (m, s)
    when the command takes effect, the ``Switch`` to make (``None`` to hold), whether the
    speed ratio is outside the supported range, and the advisory's ``note``;
    ``third_party``: the switch leaves a strategy that now runs into a third vehicle."""

    pair: Nondimensional
    outcomes: Mapping[Strategy, Outcome]
    switch: Switch | None
    outside: bool
    note: str
    third_party: bool = False


def fly_committed(
    current: Strategy,
    ref: Track,
    other: Track,
    t_eff: float,
    settings: AlertSettings,
    straight_sysid: int | None = None,
    thirds: Sequence[Track] = (),
) -> Committed:
    """The committed strategy ``current`` evaluated, with the switching rule, when the command
    takes effect at ``t_eff`` (s, the advisor's clock), at any speed ratio.

    ``ref`` (the paper's vehicle 1) and ``other``: the two vehicles' ``Track`` (m, rad, s),
    dead-reckoned along their current turns to ``t_eff``. ``settings``: ``tie_tol_m`` and
    ``switch_margin_m`` (m) are read (and ``required_miss_m``, ``look_ahead_s`` with
    ``thirds``). Returns the ``Committed`` update; outside the supported
    speed ratios its note (``OUTSIDE_NOTE``) names the strategy held or switched to. Raises
    ``InvalidInputError`` where ``outcomes.outcomes`` does for another reason than the speed
    ratio (a vehicle below ``vehicle_state.MIN_SPEED_MPS``). ``straight_sysid``: the vehicle the
    plan has already sent straight (it stays straight in every strategy, ``outcomes``).
    ``thirds``: the third vehicles' tracks at ``t_eff``; the switching rule then sees the
    outcomes screened against them (``third_party.screen``): a committed strategy whose paths
    now run within ``required_miss_m`` of a third vehicle — dead-reckoned along its turn
    (``third_party``) and flying straight on, both: a committed plan is not dropped for a
    third vehicle that would have to hold its turn through the look-ahead, circling, to meet
    it — is left for a clean one whose
    paths pass at least ``switch_margin_m`` further from the third vehicles (hysteresis; the
    ``Switch`` says so), and the note names what was set aside. The outcomes returned are the
    pair's own, unscreened."""
    a, b = pair_at(ref, other, t_eff)
    pair, by_strategy = outcomes(a, b, check_speed_ratio=False, straight_sysid=straight_sysid)
    choose_from, third_note, third = by_strategy, "", {}
    if thirds:
        choose_from, third, third_note = screen(a, b, by_strategy, thirds, settings)
        if current in third and third[current] < settings.required_miss_m:
            level = [dataclasses.replace(t, turn_rate=0.0) for t in thirds]
            o = by_strategy[current]
            if third_party_miss_m(a, b, current, o, level, settings) >= settings.required_miss_m:
                choose_from, third, third_note = by_strategy, {}, ""  # only if it circles
    switch = committed_choice(current, choose_from, settings.tie_tol_m, settings.switch_margin_m)
    near = third.get(current, math.inf) < settings.required_miss_m
    if (
        switch is not None
        and near
        and third.get(switch.strategy, math.inf) < third[current] + settings.switch_margin_m
    ):
        switch = None  # hysteresis: left for a third vehicle only by the switch margin
    forced = switch is not None and near
    if forced:
        switch = Switch(
            switch.strategy,
            f"{current.value} now passes {third[current]:.0f} m from a third vehicle: "
            f"switch to {switch.strategy.value}",
        )
    switch_note = f"; {third_note}" if third_note else ""
    if speed_ratio_supported(pair.speed_ratio):
        note = (speed_ratio_note(pair) + switch_note).removeprefix("; ")
        return Committed(pair, by_strategy, switch, False, note, forced)
    action, flown = (
        ("holding the committed", current) if switch is None else ("switched to", switch.strategy)
    )
    note = OUTSIDE_NOTE.format(nu=pair.speed_ratio, action=action, strategy=flown.value)
    return Committed(pair, by_strategy, switch, True, note + switch_note, forced)
