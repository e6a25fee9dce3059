"""The advisor's answer: the alerting state and the ``Advisory``, with its JSON contract.

``advisory.Advisor.update`` builds every ``Advisory`` (in one place, ``Advisor._answer``); this
module holds only the types, so that the state machine's module keeps to its steps.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

from ..synthesis.strategies import Strategy
from .airframes import Recovery
from .alone import Alone
from .commands import Command
from .compliance import Noncompliance
from .encounter import Nondimensional, Track
from .outcomes import Outcome


class AlertState(StrEnum):
    """The alerting state: nothing, a predicted conflict, a commanded resolution, released."""

    CLEAR = "clear"
    TRAFFIC = "traffic"
    RESOLUTION = "resolution"
    CLEAR_OF_CONFLICT = "clear_of_conflict"


@dataclass(frozen=True)
class Advisory:
    """The advisor's answer at ``time_s`` (s, its clock). ``commands`` (by system id) is empty
    unless in ``resolution``; on stale data only the fresh vehicle keeps its command.

    Misses in metres; ``time_to_cpa_s`` and ``last_moment_s`` from ``time_s``, and
    ``maneuver_time_s`` from ``time_s`` including the latency; ``outcomes`` every strategy's
    ``Outcome``; ``reason`` one line on why; ``events`` what changed at this update
    (``traffic``, ``engage``, ``tie-break``, ``switch``, ``straight_flight``, ``release``,
    ``clear``, ``stale``). ``straight_sysid``: the vehicle the plan has sent straight (the
    slower one, at ν ≠ 1), while in resolution."""

    time_s: float
    state: AlertState
    strategy: Strategy | None = None
    tie_break: bool = False
    predicted_miss_m: float | None = None
    ideal_miss_m: float | None = None
    unresolved_miss_m: float | None = None
    time_to_cpa_s: float | None = None
    maneuver_time_s: float | None = None
    last_moment_s: float | None = None
    range_m: float | None = None
    commands: Mapping[int, Command] = field(default_factory=dict)
    nondimensional: Nondimensional | None = None
    outcomes: Mapping[Strategy, Outcome] = field(default_factory=dict)
    reason: str = ""
    events: tuple[str, ...] = ()
    switches: int = 0
    recovery: Recovery | None = None
    stale: tuple[int, ...] = ()
    note: str = ""
    error: str | None = None  # bad input or a refusal: no command, and why
    tracks: tuple[Track, ...] = ()  # the two vehicles at ``time_s``, as the advisor saw them
    straight_sysid: int | None = None
    alone: Alone | None = None  # the one-sided plan in force: one vehicle maneuvers alone
    noncompliant: tuple[Noncompliance, ...] = ()  # the vehicles judged not to comply, and why
    pair: tuple[int, ...] = ()  # the pair's system ids (reference first), when known

    @property
    def label(self) -> str:
        """What is flown, in short: the strategy ("LL"), a one-sided plan ("V2 R alone"),
        or "" when neither."""
        if self.strategy is not None:
            return self.strategy.value
        return "" if self.alone is None else self.alone.label

    def to_dict(self) -> dict[str, Any]:
        """The JSON contract of ``pairadvisor advise --json``."""
        pair = None
        if self.nondimensional is not None:
            pair = self.nondimensional.to_dict()
            pair["equal_speed_synthesis"] = abs(self.nondimensional.speed_ratio - 1.0) < 1e-9
        return {
            "time_s": self.time_s,
            "state": self.state.value,
            "strategy": None if self.strategy is None else self.strategy.value,
            "tie_break": self.tie_break,
            "predicted_miss_m": self.predicted_miss_m,
            "ideal_miss_m": self.ideal_miss_m,
            "unresolved_miss_m": self.unresolved_miss_m,
            "time_to_cpa_s": self.time_to_cpa_s,
            "maneuver_time_s": self.maneuver_time_s,
            "last_moment_s": self.last_moment_s,
            "range_m": self.range_m,
            "commands": {str(k): c.to_dict() for k, c in sorted(self.commands.items())},
            "nondimensional": pair,
            "candidates": {
                s.value: {
                    "predicted_miss_m": o.predicted_miss_m,
                    "predicted_time_s": o.predicted_time_s,
                    "ideal_miss_m": o.ideal_miss_m,
                    "ideal_time_s": o.ideal_time_s,
                    "straight": None if o.straight is None else o.straight.to_dict(),
                    "fragile": o.fragile,
                    "miss_partner_straight_m": o.miss_partner_straight_m,
                }
                for s, o in self.outcomes.items()
            },
            "reason": self.reason,
            "events": list(self.events),
            "switches": self.switches,
            "straight_sysid": self.straight_sysid,
            "recovery": None if self.recovery is None else self.recovery.value,
            "stale": list(self.stale),
            "one_sided": None if self.alone is None else self.alone.to_dict(),
            "noncompliant": [v.to_dict() for v in self.noncompliant],
            "note": self.note,
            "error": self.error,
        }
