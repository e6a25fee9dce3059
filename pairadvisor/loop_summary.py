"""What an advisory run looked like from the advisor's side: the loop's summary record."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .refusals import Refusals


@dataclass
class LoopSummary:
    """What the run looked like from the advisor's side. ``stale_cycles``: by system id, the
    cycles in which that vehicle's state was too old (or too far ahead) to act on;
    ``refusals``: every cycle that gave no advice, by reason (``pairadvisor.refusals``)."""

    strategy: str | None = None
    tie_break: bool | None = None
    unresolved_miss_m: float | None = None
    predicted_miss_m: float | None = None
    ideal_miss_m: float | None = None
    maneuver_time_s: float | None = None
    engage_time_s: float | None = None
    release_time_s: float | None = None
    switches: int = 0
    engagements: int = 0
    stale_commands: int = 0
    stale_cycles: dict[int, int] = field(default_factory=dict)  # by system id
    commands_sent: int = 0
    cycles: int = 0
    cycle_ms: list[float] = field(default_factory=list)
    states: list[str] = field(default_factory=list)
    link: dict = field(default_factory=dict)
    refusals: Refusals = field(default_factory=Refusals)
    min_believed_range_m: float = math.inf
    noncompliant: list[dict] = field(default_factory=list)  # each verdict, as it came
    pairs: dict[str, dict] = field(default_factory=dict)  # each pair's first engagement, "1-2"

    def to_dict(self) -> dict:
        """The summary as JSON-ready values (cycle times as p50 and p99, ms; ``errors`` the
        first message of each reason that was an advisory error, ``refusals`` every reason's
        count, first and last time, last message and cycles in conflict)."""
        ms = np.array(self.cycle_ms) if self.cycle_ms else np.array([math.nan])
        return {
            "strategy": self.strategy,
            "tie_break": self.tie_break,
            "unresolved_miss_m": self.unresolved_miss_m,
            "predicted_miss_m": self.predicted_miss_m,
            "ideal_miss_m": self.ideal_miss_m,
            "maneuver_time_s": self.maneuver_time_s,
            "engage_time_s": self.engage_time_s,
            "release_time_s": self.release_time_s,
            "switches": self.switches,
            "engagements": self.engagements,
            "stale_commands": self.stale_commands,
            "stale_cycles": {str(k): n for k, n in sorted(self.stale_cycles.items())},
            "commands_sent": self.commands_sent,
            "cycles": self.cycles,
            "cycle_ms_p50": float(np.percentile(ms, 50)),
            "cycle_ms_p99": float(np.percentile(ms, 99)),
            "states": self.states,
            "link": self.link,
            "errors": self.refusals.errors(),
            "refusals": self.refusals.to_dict(),
            "noncompliant": self.noncompliant,
            "pairs": self.pairs,
        }
