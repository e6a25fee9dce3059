"""What ``demo``, ``run``, ``eval`` and ``replay`` return: typed results, each projected once to
the JSON its command prints (``to_dict``). Units are in the names: metres, seconds,
milliseconds; times are seconds of the run's clock (of the simulator's epoch for ``demo``)."""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any

#: ``demo --json``'s top level, in order; every other field of a simulated encounter goes
#: under ``details``.
_DEMO_TOP = (
    "scenario",
    "strategy",
    "tie_break",
    "unresolved_miss_m",
    "predicted_miss_m",
    "achieved_miss_m",
    "maneuver_time_s",
    "engage_time_s",
    "switches",
    "stale_commands",
    "cycle_ms_p50",
    "cycle_ms_p99",
    "recording",
    "vehicles",
    "min_separation_m",
    "noncompliant",
)

#: A simulated encounter's fields in the order of its JSON (``_DEMO_TOP`` taken out first).
_DEMO_ALL = (
    "scenario",
    "strategy",
    "tie_break",
    "unresolved_miss_m",
    "predicted_miss_m",
    "ideal_miss_m",
    "achieved_miss_m",
    "min_separation_m",
    "maneuver_time_s",
    "engage_time_s",
    "release_time_s",
    "time_of_min_s",
    "vertical_at_min_m",
    "switches",
    "engagements",
    "stale_commands",
    "stale_cycles",
    "stale",
    "stopped_by",
    "given_back",
    "commands_sent",
    "cycle_ms_p50",
    "cycle_ms_p99",
    "cycle_ms_by_state",
    "cycles",
    "states",
    "expected_strategy",
    "required_miss_m",
    "recording",
    "tlog",
    "link",
    "sim",
    "errors",
    "refusals",
    "vehicles",
    "pair_min_separation_m",
    "pairs",
    "noncompliant",
)

#: ``run --json``, in order.
_RUN = (
    "strategy",
    "tie_break",
    "unresolved_miss_m",
    "predicted_miss_m",
    "ideal_miss_m",
    "maneuver_time_s",
    "switches",
    "stale_commands",
    "stale_cycles",
    "stale",
    "stopped_by",
    "given_back",
    "commands_sent",
    "cycle_ms_p50",
    "cycle_ms_p99",
    "cycle_ms_by_state",
    "cycles",
    "states",
    "link",
    "errors",
    "refusals",
    "engage_time_s",
    "release_time_s",
    "min_believed_range_m",
    "recording",
    "tlog",
)


@dataclass(frozen=True)
class EncounterResult:
    """One advisory run: ``pairadvisor run`` against real endpoints, or ``demo``'s simulated
    encounter, which adds the simulator's truth (``scenario`` and the fields after it).

    The advisor's side: ``strategy`` (``"RR"``… or None when nothing was needed), ``tie_break``,
    the misses of the first engagement (``unresolved_miss_m`` straight on, ``predicted_miss_m``
    with roll-in, ``ideal_miss_m`` of the paper's model, m), ``maneuver_time_s`` and
    ``engage_time_s``/``release_time_s`` (s; of the simulator's epoch in a demo), counts of
    ``switches``, ``engagements``, ``stale_commands`` and ``commands_sent``, ``stale_cycles``
    (by system id: the cycles its state was too old to act on), ``stale`` (those cycles in
    words: ``cycles``, ``in_conflict``, ``unknown_age``: those with a state of unknown age,
    ``max_age_s`` of the known ages, ``first_reason``, ``reason``),
    ``stopped_by`` (the signal that stopped the run, or None), ``given_back`` (the vehicles
    held in GUIDED when the run stopped: the mode asked of each, None for ``stay``), the cycle
    time percentiles ``cycle_ms_p50``/``cycle_ms_p99`` (ms) over ``cycles`` and by the state
    each cycle ended in (``cycle_ms_by_state``: ``cycles``, ``p50``, ``p99``, ``max``), the alerting
    ``states`` in order, the ``link`` counters, ``errors`` (the first message of each reason
    that was an advisory error), ``refusals`` (every cycle that gave no advice, by reason:
    ``count``, ``first_s`` and ``last_s``, the last full ``message`` and how many of them were
    ``in_conflict``, in traffic or resolution; ``pairadvisor.refusals``), and the
    ``recording`` (.rrd) and ``tlog`` paths (None when not recorded).
    ``min_believed_range_m`` (m, None when never seen) is reported by ``run`` only.

    The truth of a demo: ``achieved_miss_m`` (m, the closest approach while the advisory held),
    ``min_separation_m`` and ``time_of_min_s`` over the whole run (and ``vertical_at_min_m``, the
    pair's height difference then, m), ``expected_strategy`` of the
    scenario, ``required_miss_m`` of its alerting settings and ``sim``, the simulator's report
    (faults, message counts, vehicles, duration).

    Issue 11: the configured ``vehicles`` (system ids), each pair's first engagement
    (``pairs``, keyed "1-2": the strategy or one-sided plan, its time, predicted miss, how
    many engagements), each partner found not to comply (``noncompliant``: who, why, when,
    how long after its command, and the one-sided plan's ``best_available_m`` at that
    moment), and in a demo every pair's closest approach (``pair_min_separation_m``;
    ``min_separation_m`` is the smallest over all pairs).
    """

    strategy: str | None
    tie_break: bool | None
    unresolved_miss_m: float | None
    predicted_miss_m: float | None
    ideal_miss_m: float | None
    maneuver_time_s: float | None
    engage_time_s: float | None
    release_time_s: float | None
    switches: int
    engagements: int
    stale_commands: int
    commands_sent: int
    cycle_ms_p50: float
    cycle_ms_p99: float
    cycles: int
    states: list[str]
    link: dict[str, Any]
    errors: list[str]
    recording: str | None
    tlog: str | None
    min_believed_range_m: float | None = None
    scenario: str | None = None
    achieved_miss_m: float | None = None
    min_separation_m: float | None = None
    time_of_min_s: float | None = None
    expected_strategy: str | None = None
    required_miss_m: float | None = None
    sim: dict[str, Any] | None = None
    stale_cycles: dict[str, int] = field(default_factory=dict)
    stale: dict[str, Any] = field(default_factory=dict)
    stopped_by: str | None = None
    given_back: dict[str, int | None] = field(default_factory=dict)
    refusals: dict[str, dict[str, Any]] = field(default_factory=dict)
    vehicles: list[int] = field(default_factory=list)
    pair_min_separation_m: dict[str, float] = field(default_factory=dict)
    pairs: dict[str, dict[str, Any]] = field(default_factory=dict)
    noncompliant: list[dict[str, Any]] = field(default_factory=list)
    cycle_ms_by_state: dict[str, dict[str, float]] = field(default_factory=dict)
    vertical_at_min_m: float | None = None

    @property
    def simulated(self) -> bool:
        """True for a demo's encounter (it carries the simulator's truth)."""
        return self.scenario is not None

    def to_dict(self) -> dict[str, Any]:
        """The command's JSON: ``demo --json`` (the headline keys and ``details``) for a
        simulated encounter, ``run --json`` otherwise."""
        if not self.simulated:
            return {k: getattr(self, k) for k in _RUN}
        top = {k: getattr(self, k) for k in _DEMO_TOP}
        return top | {"details": {k: getattr(self, k) for k in _DEMO_ALL if k not in top}}


@dataclass(frozen=True)
class RatioQuantiles:
    """Quantiles of achieved over optimal miss (dimensionless; None when nothing engaged)."""

    min: float | None
    p5: float | None
    p50: float | None
    p95: float | None
    max: float | None

    def to_dict(self) -> dict[str, float | None]:
        """``{"min", "p5", "p50", "p95", "max"}``."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True)
class EvalResult:
    """``pairadvisor eval``: ``n`` seeded random encounters with ``faults`` (the option's text,
    or None), how many ``engaged`` (of them ``one_sided``: one vehicle resolving alone, no
    ideal miss, outside ``achieved_over_optimal``), how many ended ``below_required`` (the
    achieved miss under ``required_miss_m``, m), the quantiles of ``achieved_over_optimal``,
    the summed ``stale_commands`` and ``switches``, and each encounter's row in ``runs`` (up to
    ``montecarlo.summary.RUNS_LISTED`` encounters, else empty);
    ``noncompliant`` the encounters where a partner was found not to comply, and for them the
    quantiles of the achieved miss over the best one-sided miss available when that was found
    (``achieved_over_best_available``).

    The safety figures (``pairadvisor.montecarlo.safety``): ``encounters`` (= n), whether each
    seed's own faults were drawn (``model_faults``), the NMAC distances ``nmac_m`` and
    ``nmac_vert_m``, the NMACs with the logic (``nmac``) and flying straight
    (``nmac_unequipped``), their ``risk_ratio`` (None without an unequipped NMAC) and its
    ``risk_ratio_ci95`` ([low, high]), the rate ``encounters_per_min`` over ``wall_s``; the
    quantiles of the ``achieved_miss_m`` (the truth's, while the advisory held the pair),
    ``unequipped_miss_m`` and ``min_separation_m`` (m); the encounters that alerted
    (``alerts``) and engaged late (``late_engagements``: predicted below the required miss at
    engagement); the ``worst`` encounters (closest), each with its replay command; every
    encounter's row in ``rows`` (for ``--plot``; not printed); the encounters that could not be
    flown (``failed``: seed and error), outside every figure; how many rows came from earlier
    pieces of the run (``resumed``, ``eval --resume``; ``wall_s`` covers the timed pieces and
    ``encounters_per_min`` the encounters they flew); whether the encounters had altitude
    offsets (``altitudes``: ``random3d_SEED``, ``eval --altitude-offsets``); whether the
    advisor engaged robustly (``robust_engagement``, ``eval --robust-engagement``)."""

    n: int
    faults: str | None
    engaged: int
    below_required: int
    required_miss_m: float
    achieved_over_optimal: RatioQuantiles
    stale_commands: int
    switches: int
    runs: list[dict]
    noncompliant: int = 0
    achieved_over_best_available: RatioQuantiles | None = None
    one_sided: int = 0
    encounters: int = 0
    model_faults: bool = False
    nmac_m: float | None = None
    nmac_vert_m: float | None = None
    nmac: int = 0
    nmac_unequipped: int = 0
    risk_ratio: float | None = None
    risk_ratio_ci95: list = field(default_factory=lambda: [None, None])
    encounters_per_min: float | None = None
    wall_s: float | None = None
    achieved_miss_m: RatioQuantiles | None = None
    unequipped_miss_m: RatioQuantiles | None = None
    min_separation_m: RatioQuantiles | None = None
    alerts: int = 0
    late_engagements: int = 0
    worst: list[dict] = field(default_factory=list)
    rows: list[dict] = field(default_factory=list, repr=False)  # every row, not in the JSON
    failed: list[dict] = field(default_factory=list)
    resumed: int = 0
    altitudes: bool = False
    robust_engagement: bool = False

    def to_dict(self) -> dict[str, Any]:
        """``eval --json``: the totals, the safety figures, the worst encounters and each
        encounter's row (``runs`` the last)."""

        def q(x: RatioQuantiles | None):
            return None if x is None else x.to_dict()

        return {
            "n": self.n,
            "faults": self.faults,
            "engaged": self.engaged,
            "below_required": self.below_required,
            "required_miss_m": self.required_miss_m,
            "achieved_over_optimal": self.achieved_over_optimal.to_dict(),
            "stale_commands": self.stale_commands,
            "switches": self.switches,
            "one_sided": self.one_sided,
            "noncompliant": self.noncompliant,
            "achieved_over_best_available": q(self.achieved_over_best_available),
            "encounters": self.encounters,
            "model_faults": self.model_faults,
            "nmac_m": self.nmac_m,
            "nmac_vert_m": self.nmac_vert_m,
            "nmac": self.nmac,
            "nmac_unequipped": self.nmac_unequipped,
            "risk_ratio": self.risk_ratio,
            "risk_ratio_ci95": self.risk_ratio_ci95,
            "encounters_per_min": self.encounters_per_min,
            "wall_s": self.wall_s,
            "resumed": self.resumed,
            "altitudes": self.altitudes,
            "robust_engagement": self.robust_engagement,
            "achieved_miss_m": q(self.achieved_miss_m),
            "unequipped_miss_m": q(self.unequipped_miss_m),
            "min_separation_m": q(self.min_separation_m),
            "alerts": self.alerts,
            "late_engagements": self.late_engagements,
            "worst": self.worst,
            "failed": self.failed,
            "runs": self.runs,
        }


@dataclass(frozen=True)
class ReplayResult:
    """``pairadvisor replay``: the ``log`` read (its ``messages``), the resolved pair's system
    ids (``vehicles``), the ``clock`` the cycles ran at and their number (``cycles``), the
    resolved pair's alerting ``states`` in order, its first engagement (``strategy``,
    ``tie_break``, ``engage_time_s`` on the advisor's clock, s, ``predicted_miss_m`` and
    ``ideal_miss_m``, m; None when the advisor would not have acted), the number of
    ``commands`` the replay would have sent, what the ``live`` advisor sent (``commands``,
    ``statustext``, ``first_command_s``) and the ``recording`` written.

    Added for logs of others: every vehicle (``vehicles_found``), the log's start
    (``start_utc``) and ``duration_s`` (s), how the states were timed (``clock_note``), why
    this pair was resolved (``pair_reason``), its cycles ``advised`` and ``refused`` (count by
    reason; ``refusals`` the same reasons as ``run`` gives them, times in seconds since the
    log's start), its engagement in seconds since the log's start (``engage_s``) and UTC
    (``engage_utc``), its ``timeline`` of events (``event``, ``t_s`` since the start, ``utc``),
    every pair examined (``pairs``: system ids, first conflict time and state, closest
    believed range in m, engagement, states, refusals) and those in conflict (``conflicts``),
    and the positions dropped as "no fix" (``no_fix_positions``, at exactly 0, 0)."""

    log: str
    vehicles: list[int]
    clock: str
    cycles: int
    messages: int
    states: list[str]
    strategy: str | None
    tie_break: bool | None
    engage_time_s: float | None
    predicted_miss_m: float | None
    ideal_miss_m: float | None
    commands: int
    live: dict[str, Any]
    recording: str
    vehicles_found: list[int] = field(default_factory=list)
    start_utc: str | None = None
    duration_s: float = 0.0
    clock_note: str = ""
    pair_reason: str = ""
    advised: int = 0
    refused: dict[str, int] = field(default_factory=dict)
    refusals: dict[str, dict[str, Any]] = field(default_factory=dict)
    engage_s: float | None = None
    engage_utc: str | None = None
    timeline: list[dict[str, Any]] = field(default_factory=list)
    conflicts: list[dict[str, Any]] = field(default_factory=list)
    pairs: list[dict[str, Any]] = field(default_factory=list)
    no_fix_positions: int = 0

    def to_dict(self) -> dict[str, Any]:
        """``replay --json``: every field, in order."""
        return {f.name: getattr(self, f.name) for f in fields(self)}
