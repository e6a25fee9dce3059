"""The pairs of a replay: one ``Advisor`` per pair of vehicles, what each said, and which pair
the summary resolves (and why).

A log with more than two vehicles has every pair examined; each pair keeps its advisories
(for the recording), the cycles it refused and why, its closest believed range and its
conflict. Times here are on the advisor's clock (``t``) with the log's own receipt clock
beside (``log_t``, unix s), from which the summary's "seconds since the start of the log"
and UTC times come.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from datetime import UTC, datetime
from typing import Any

from advisor.physical.advisory import Advisor, Advisory, AlertState
from advisor.physical.airframes import Config
from advisor.physical.encounter import VehicleState

from .recorder import LinkStats
from .refusals import Refusals

#: States that mean the pair was in conflict.
CONFLICT_STATES = frozenset({AlertState.TRAFFIC, AlertState.RESOLUTION})


def utc(unix_s: float | None) -> str | None:
    """``unix_s`` (s since 1970, UTC) as ISO 8601 to 0.1 s, e.g. "2025-03-24T18:17:45.6Z"."""
    if unix_s is None or not math.isfinite(unix_s):
        return None
    d = datetime.fromtimestamp(round(unix_s, 1), UTC)
    return d.strftime("%Y-%m-%dT%H:%M:%S.") + f"{d.microsecond // 100000}Z"


@dataclass
class Cycle:
    """One advised cycle of a pair: advisor time ``t`` and log time ``log_t`` (s), the
    ``advisory``, the ``states`` it saw and the ``link`` statistics (for the recording)."""

    t: float
    log_t: float
    advisory: Advisory
    states: list[VehicleState]
    link: LinkStats


@dataclass
class PairRun:
    """One pair (``sysids``) under its own ``Advisor`` built from ``config``.

    :param sysids: the two system ids, smaller first.
    :param config: the airframes and alerting settings.
    """

    sysids: tuple[int, int]
    config: Config
    advisor: Advisor = field(init=False)
    cycles: list[Cycle] = field(default_factory=list)
    refused: Refusals = field(default_factory=Refusals)
    slots: int = 0  # cycle instants, advised or not

    def __post_init__(self):
        self.advisor = Advisor(self.config, judge_compliance=False)  # the advice was not sent

    def step(self, t: float, log_t: float, states: dict, link: LinkStats) -> None:
        """One cycle at advisor time ``t`` and log time ``log_t`` (s) with the vehicles'
        ``states`` (system id → ``VehicleState`` or None) and the ``link`` statistics."""
        self.slots += 1
        pair = [states.get(s) for s in self.sysids]
        missing = [s for s, st in zip(self.sysids, pair, strict=True) if st is None]
        if missing:
            why = f"no position yet from vehicle {missing[0]}"
            self.refused.note(why, why, log_t)
            return
        adv = self.advisor.update(pair, t)
        self.cycles.append(Cycle(t, log_t, adv, pair, link))
        self.refused.advisory(adv, log_t)

    @property
    def advisories(self) -> list[Advisory]:
        """Every advisory of the pair, in order."""
        return [c.advisory for c in self.cycles]

    def first(self, states=CONFLICT_STATES, event: str | None = None) -> Cycle | None:
        """The first cycle in one of ``states`` (or, with ``event``, carrying that event).

        A conflict is one seen on fresh data: on stale data the advisory is at least
        ``traffic`` when one cannot be ruled out, which is caution, not a detection."""
        for c in self.cycles:
            if event:
                if event in c.advisory.events:
                    return c
            elif c.advisory.state in states and not c.advisory.stale:
                return c
        return None

    def closest(self) -> Cycle | None:
        """The cycle of the smallest horizontal range the advisor believed, None without any."""
        # only what was seen fresh: on stale data the range is a dead-reckoned guess
        seen = [c for c in self.cycles if c.advisory.range_m is not None and not c.advisory.stale]
        return min(seen, key=lambda c: c.advisory.range_m) if seen else None

    def report(self, start_s: float) -> dict[str, Any]:
        """The pair in ``replay --json``'s ``pairs``: times since the log's start ``start_s``
        (unix s) in seconds, with UTC beside."""
        conflict, engage, near = self.first(), self.first(event="engage"), self.closest()
        return {
            "sysids": list(self.sysids),
            "conflict": conflict is not None,
            "first_conflict_s": _since(conflict, start_s),
            "first_conflict_utc": None if conflict is None else utc(conflict.log_t),
            "first_conflict_state": None if conflict is None else conflict.advisory.state.value,
            "first_conflict_reason": None if conflict is None else conflict.advisory.reason,
            "closest_range_m": None if near is None else near.advisory.range_m,
            "closest_range_s": _since(near, start_s),
            "engage_s": _since(engage, start_s),
            # a one-sided engagement has no strategy: its plan's label ("V2 L alone")
            "strategy": None if engage is None else engage.advisory.label or None,
            "states": state_sequence(self.advisories, stale_label=True),
            "cycles": self.slots,
            "refused": self.refused.counts(),
        }


def _since(c: Cycle | None, start_s: float) -> float | None:
    return None if c is None else round(c.log_t - start_s, 3)


def state_sequence(advisories: list[Advisory], *, stale_label: bool = False) -> list[str]:
    """The distinct alerting states of ``advisories`` in the order they came; with
    ``stale_label`` a held state on stale data is shown as "stale" (not as what it holds)."""
    out: list[str] = []
    for a in advisories:
        label = "stale" if stale_label and a.stale else a.state.value
        if not out or out[-1] != label:
            out.append(label)
    return out


def resolved_pair(runs: list[PairRun], chosen: bool, start_s: float) -> tuple[PairRun, str]:
    """The pair of ``runs`` (every ``PairRun`` examined) the summary resolves and why:
    ``chosen`` (by ``--sysids``), the only one, the first to engage, the first in conflict, or
    the closest; ``start_s`` the log's start (unix s) for the times in the reason."""
    if chosen:
        return runs[0], "chosen with --sysids"
    if len(runs) == 1:
        return runs[0], "the only two vehicles"

    def earliest(pick):
        hits = [(c.log_t, r) for r in runs if (c := pick(r)) is not None]
        return min(hits, key=lambda h: h[0]) if hits else None

    for what, pick in (
        ("the first to engage", lambda r: r.first(event="engage")),
        ("the first in conflict", lambda r: r.first()),
    ):
        hit = earliest(pick)
        if hit is not None:
            n = sum(1 for r in runs if pick(r) is not None)
            return hit[1], (
                f"{what} ({n} of {len(runs)} pairs), at t = {hit[0] - start_s:.1f} s "
                f"({utc(hit[0])})"
            )
    near = [(c.advisory.range_m, r) for r in runs if (c := r.closest()) is not None]
    if near:
        rng, run = min(near, key=lambda h: h[0])
        return run, f"no pair in conflict; the closest ({rng:.1f} m believed)"
    return runs[0], f"no pair could be advised; the first of {len(runs)} by system id"
