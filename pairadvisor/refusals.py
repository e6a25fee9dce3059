"""Why cycles gave no advice, counted by reason: one implementation for the live loop's
summary (``run``, ``demo``, ``eval``) and for ``replay``.

A reason is the advisory's error with its numbers generalised ("ground speed 0.0141 m/s" and
"ground speed 0.2 m/s" are one reason; "vehicle 2" keeps its id), or the stale vehicles, or
a reason the caller names ("no position yet from vehicle 1"). Every cycle is counted, none is
dropped: a run that began with thousands of pre-takeoff refusals still shows the later ones
met in front of a conflict. Per reason: the count, the first and last time (s, the caller's
clock), the first and the last full message, and how many of those cycles were in conflict.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

from advisor.physical.advisory import Advisory, AlertState

#: The alerting states in which a refusal stands in front of a conflict.
CONFLICT = frozenset({AlertState.TRAFFIC, AlertState.RESOLUTION})

_NUMBER = re.compile(r"(?<!vehicle )(?<![\w.])-?\d+(\.\d+)?(e[-+]?\d+)?")


def refusal_key(adv: Advisory) -> str | None:
    """Why the cycle of ``adv`` gave no advice: its error with the numbers as "#" (a vehicle's
    system id kept), or the stale vehicles; None when it was advised."""
    if adv.error:
        return _NUMBER.sub("#", adv.error)
    if adv.stale:
        return "stale state of vehicle " + ", ".join(str(s) for s in adv.stale)
    return None


@dataclass
class Reason:
    """One reason's cycles: ``count``, ``first_s`` and ``last_s`` (s), the ``first_message``
    and the last ``message`` in full, ``in_conflict`` (cycles in traffic or resolution) and
    whether it is the advisory's ``error`` (not stale data or a missing vehicle)."""

    count: int
    first_s: float
    last_s: float
    first_message: str
    message: str
    in_conflict: int
    error: bool

    def to_dict(self, since: float = 0.0) -> dict[str, Any]:
        """``{"count", "first_s", "last_s", "message", "in_conflict"}``, times less ``since``.

        :param since: subtracted from the times (s), e.g. a simulator's epoch.
        """
        return {
            "count": self.count,
            "first_s": round(self.first_s - since, 3),
            "last_s": round(self.last_s - since, 3),
            "message": self.message,
            "in_conflict": self.in_conflict,
        }


class Refusals:
    """The refused cycles of a run, by reason, in the order the reasons first came."""

    def __init__(self):
        self.reasons: dict[str, Reason] = {}

    def note(
        self, key: str, message: str, t: float, *, conflict: bool = False, error: bool = False
    ) -> None:
        """Count one refused cycle.

        :param key: the reason (``refusal_key``, or a phrase of the caller's).
        :param message: the cycle's message in full.
        :param t: the cycle's time, s.
        :param conflict: the cycle was in conflict (traffic or resolution).
        :param error: the message is the advisory's error.
        """
        r = self.reasons.get(key)
        if r is None:
            r = self.reasons[key] = Reason(0, t, t, message, message, 0, error)
        r.count += 1
        r.last_s, r.message = t, message
        r.in_conflict += conflict

    def advisory(self, adv: Advisory, t: float) -> str | None:
        """Count the cycle of ``adv`` at ``t`` (s) if it gave no advice; its reason or None."""
        key = refusal_key(adv)
        if key is not None:
            message = adv.error or key
            self.note(key, message, t, conflict=adv.state in CONFLICT, error=bool(adv.error))
        return key

    def total(self) -> int:
        """Every refused cycle."""
        return sum(r.count for r in self.reasons.values())

    def counts(self) -> dict[str, int]:
        """Cycles by reason, the most frequent first."""
        ordered = sorted(self.reasons.items(), key=lambda kv: -kv[1].count)
        return {k: r.count for k, r in ordered}

    def errors(self) -> list[str]:
        """The first message of each reason that is an advisory error, in order of first
        coming (one per reason: later reasons are never crowded out)."""
        return [r.first_message for r in self.reasons.values() if r.error]

    def to_dict(self, since: float = 0.0) -> dict[str, dict[str, Any]]:
        """Reason → ``Reason.to_dict``, in order of first coming.

        :param since: subtracted from the times (s).
        """
        return {k: r.to_dict(since) for k, r in self.reasons.items()}
