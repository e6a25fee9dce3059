"""The stale-data policy: which states are too old, or stamped in the future, to act on.

A state older than ``max_state_age_s`` or stamped more than ``FUTURE_TOL_S`` ahead of the
advisor's clock (a clock mismatch) is stale. On stale data the advisor gives no command to the
stale vehicle and holds its alerting state (never releasing on stale data).
"""

from __future__ import annotations

from collections.abc import Sequence

from .encounter import VehicleState

#: A state stamped further than this ahead of the advisor's clock is treated as stale (a clock
#: mismatch), like one that is too old.
FUTURE_TOL_S = 0.25


def stale_sysids(
    states: Sequence[VehicleState], now_s: float, max_state_age_s: float
) -> tuple[int, ...]:
    """System ids, in the order given, of the states not fresh at ``now_s`` (s): older than
    ``max_state_age_s`` (s) or stamped more than ``FUTURE_TOL_S`` ahead."""
    return tuple(
        s.sysid
        for s in states
        if now_s - s.time_s > max_state_age_s or s.time_s - now_s > FUTURE_TOL_S
    )


def stale_reason(
    states: Sequence[VehicleState], stale: Sequence[int], now_s: float, max_state_age_s: float
) -> str:
    """The advisory's reason on stale data: who, every state's age (s) and the limit (s).

    ``states``: every vehicle's latest ``VehicleState``, each age being ``now_s`` minus its
    ``time_s`` (s; negative for one stamped ahead). ``stale``: the system ids found stale
    (``stale_sysids``). ``now_s``: the advisor's clock (s). ``max_state_age_s``: the age limit
    (s), quoted in the text. Returns the reason as one line of text."""
    ages = ", ".join(f"{s.sysid}: {now_s - s.time_s:.2f} s" for s in states)
    return (
        f"stale state of {', '.join(map(str, stale))}, no command to it "
        f"(ages {ages}; limit {max_state_age_s:g} s)"
    )
