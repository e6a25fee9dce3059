"""The slower vehicle's switch to straight flight, executed by the advisory.

A strategy at ν ≠ 1 may carry a ``StraightPlan`` (``outcomes``): the slower vehicle stops its
max-rate turn and flies straight (bank 0, or yaw rate 0) from a scheduled moment. The plan is
recomputed from the fresh state at every update (receding horizon), so its time tracks what
the vehicles really flew; the wings-level command goes out at the first update where it is due
(``STRAIGHT_DUE_S``), and from then on that vehicle stays straight until the maneuver ends
(the commitment is latched: a recomputed plan near its own switch point must not flip the
command back and forth).
"""

from __future__ import annotations

from ..synthesis.strategies import Strategy
from .commands import Command, strategy_commands
from .encounter import Track
from .outcomes import Outcome, StraightPlan

#: The plan's command is sent at the first update where it is due within this (s): half the
#: 0.1 s cycle, so it goes out within half a cycle of its time.
STRAIGHT_DUE_S = 0.05


def plan_due(outcome: Outcome) -> StraightPlan | None:
    """The ``outcome``'s switch to straight flight when it is due now (its command within
    ``STRAIGHT_DUE_S`` of the moment a command sent now takes effect), else ``None``."""
    plan = outcome.straight
    if plan is not None and plan.command_in_s <= STRAIGHT_DUE_S:
        return plan
    return None


def plan_commands(
    strategy: Strategy, ref: Track, other: Track, straight_sysid: int | None
) -> dict[int, Command]:
    """Both vehicles' halves of ``strategy`` (``strategy_commands``: ``ref`` flies σ1,
    ``other`` σ2, their ``Track``), with the vehicle ``straight_sysid`` (if any) flying
    straight: bank 0 or yaw rate 0. By system id."""
    cmds = strategy_commands(strategy, ref, other)
    for t in (ref, other):
        if t.sysid == straight_sysid:
            cmds[t.sysid] = Command(t.sysid, t.airframe.command, 0.0)
    return cmds
