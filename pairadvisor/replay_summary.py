"""The summary of a replay (``ReplayResult``): cycles, refusals by reason, every pair's
conflict, the resolved pair's first engagement and its timeline in seconds since the start of
the log with the UTC time beside."""

from __future__ import annotations

from typing import Any

from .replay_pairs import PairRun, state_sequence, utc
from .results import ReplayResult

#: The most timeline entries the summary lists.
TIMELINE_MAX = 50


#: Advisory events listed beside the changes of state.
EVENTS = ("engage", "tie-break", "switch", "release")


def timeline(run: PairRun, start_s: float) -> list[dict[str, Any]]:
    """``run``'s changes of alerting state (``clear``, ``traffic``, ``resolution``,
    ``clear_of_conflict``) and events (engage, tie-break, switch, release) as ``{"event",
    "t_s", "utc"}``: seconds since the log's start ``start_s`` (unix s), and UTC."""
    out: list[dict[str, Any]] = []
    last = None
    for c in run.cycles:
        a = c.advisory
        names = [a.state.value] if a.state is not last else []
        names += [e for e in a.events if e in EVENTS]
        last = a.state
        for ev in names:
            out.append({"event": ev, "t_s": round(c.log_t - start_s, 3), "utc": utc(c.log_t)})
    return out[:TIMELINE_MAX]


def summarise(rp, chosen: PairRun, why: str, path, out, *, messages: int) -> ReplayResult:
    """The ``ReplayResult`` of the replay ``rp`` (``pairadvisor.replay._Replay``) of ``path``
    recorded to ``out``, ``chosen`` the resolved pair (``why``), ``messages`` framed;
    ``path`` names the log (or the logs, comma-separated)."""
    start = rp.found.start_s or 0.0
    advisories = chosen.advisories
    engaged = chosen.first(event="engage")
    first = None if engaged is None else engaged.advisory
    reports = [r.report(start) for r in rp.runs]
    return ReplayResult(
        log=str(path),
        vehicles=list(chosen.sysids),
        clock="lockstep ticks" if rp.lockstep else "every 0.1 s of log time",
        cycles=rp.cycles,
        messages=messages,
        states=state_sequence(advisories),
        strategy=None if first is None else first.label or None,  # one-sided: "V2 L alone"
        tie_break=None if first is None else first.tie_break,
        engage_time_s=None if first is None else first.time_s,
        predicted_miss_m=None if first is None else first.predicted_miss_m,
        ideal_miss_m=None if first is None else first.ideal_miss_m,
        commands=sum(len(a.commands) for a in advisories),
        live=rp.live,
        recording=str(out),
        vehicles_found=sorted(rp.found.vehicles),
        start_utc=utc(rp.found.start_s),
        duration_s=round(rp.found.duration_s, 3),
        clock_note=rp.clock_note(),
        pair_reason=why,
        advised=chosen.slots - chosen.refused.total(),
        refused=chosen.refused.counts(),
        refusals=chosen.refused.to_dict(since=start),
        engage_s=None if engaged is None else round(engaged.log_t - start, 3),
        engage_utc=None if engaged is None else utc(engaged.log_t),
        timeline=timeline(chosen, start),
        conflicts=[p for p in reports if p["conflict"]],
        pairs=reports,
        no_fix_positions=rp.no_fix,
    )
