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
    ``refusals``: every cycle that gave no advice, by reason (``pairadvisor.refusals``);
    ``stale``: those stale cycles in words (``note_stale``), empty when there were none."""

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
    cycle_states: list[str] = field(default_factory=list)  # each cycle's state, as cycle_ms
    states: list[str] = field(default_factory=list)
    link: dict = field(default_factory=dict)
    refusals: Refusals = field(default_factory=Refusals)
    min_believed_range_m: float = math.inf
    noncompliant: list[dict] = field(default_factory=list)  # each verdict, as it came
    pairs: dict[str, dict] = field(default_factory=dict)  # each pair's first engagement, "1-2"
    stale: dict = field(default_factory=dict)  # the stale cycles in words (``note_stale``)
    stopped_by: str | None = None  # the signal that stopped the run ("SIGTERM"), if one did
    given_back: dict[str, int | None] = field(default_factory=dict)  # held at the end: mode asked

    def note_stale(self, adv, now: float, states) -> None:
        """Count the cycle of the advisory ``adv`` at ``now`` (s) if it was on stale data:
        ``stale`` = cycles, those in conflict (traffic or resolution), those with a state of
        unknown age (``VehicleState.age_known``), the oldest known age seen (s, from the
        ``states`` by system id) and the first and last reason in full."""
        if adv is None or not adv.stale:
            return
        s = self.stale
        ages = [states[k].age_s(now) for k in adv.stale if k in states]
        known = [a for a in ages if math.isfinite(a)]
        if not s:
            s.update(cycles=0, in_conflict=0, max_age_s=0.0, first_reason=adv.reason)
            s["unknown_age"] = 0
        s["cycles"] += 1
        s["in_conflict"] += adv.state.value in ("traffic", "resolution")
        s["unknown_age"] += len(known) < len(ages)
        s["max_age_s"] = round(max(s["max_age_s"], *known, 0.0), 3)
        s["reason"] = adv.reason

    def cycle_ms_by_state(self) -> dict[str, dict[str, float]]:
        """The cycle times (ms) of each alerting state the cycles ended in: ``cycles``,
        ``p50``, ``p99`` and ``max``, by state name ("waiting": fewer than two vehicles known)."""
        by: dict[str, list[float]] = {}
        for ms, state in zip(self.cycle_ms, self.cycle_states, strict=True):
            by.setdefault(state, []).append(ms)
        return {
            k: {
                "cycles": len(v),
                "p50": float(np.percentile(v, 50)),
                "p99": float(np.percentile(v, 99)),
                "max": float(np.max(v)),
            }
            for k, v in by.items()
        }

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
            "cycle_ms_by_state": self.cycle_ms_by_state(),
            "states": self.states,
            "link": self.link,
            "errors": self.refusals.errors(),
            "refusals": self.refusals.to_dict(),
            "noncompliant": self.noncompliant,
            "pairs": self.pairs,
            "stale": self.stale,
            "stopped_by": self.stopped_by,
            "given_back": self.given_back,
        }
