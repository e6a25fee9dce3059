"""The stale-data policy: which states are too old, or stamped in the future, to act on.

A state older than ``max_state_age_s``, stamped more than ``FUTURE_TOL_S`` ahead of the
advisor's clock (a clock mismatch), or of unknown age (``VehicleState.age_known``: its link's
delay not measured yet) is stale. On stale data the advisor gives no command to the
stale vehicle and never releases; stale is never shown as ``clear``: when the last known
states, dead-reckoned to now, show a conflict — or could, the stale vehicle having flown
``speed × age`` metres unseen (``stale_conflict``) — the state is at least ``traffic``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from .airframes import AlertSettings
from .detection import Detection, detect
from .encounter import Track, VehicleState

#: A state stamped further than this ahead of the advisor's clock is treated as stale (a clock
#: mismatch), like one that is too old.
FUTURE_TOL_S = 0.25


def stale_sysids(
    states: Sequence[VehicleState], now_s: float, max_state_age_s: float
) -> tuple[int, ...]:
    """System ids, in the order given, of the states not fresh at ``now_s`` (s): older than
    ``max_state_age_s`` (s), of unknown age, or stamped more than ``FUTURE_TOL_S`` ahead."""
    return tuple(
        s.sysid
        for s in states
        if s.age_s(now_s) > max_state_age_s or s.time_s - now_s > FUTURE_TOL_S
    )


def stale_reason(
    states: Sequence[VehicleState], stale: Sequence[int], now_s: float, max_state_age_s: float
) -> str:
    """The advisory's reason on stale data: who, every state's age (s) and the limit (s).

    ``states``: every vehicle's latest ``VehicleState``, each age being ``now_s`` minus its
    ``time_s`` (s; negative for one stamped ahead). ``stale``: the system ids found stale
    (``stale_sysids``). ``now_s``: the advisor's clock (s). ``max_state_age_s``: the age limit
    (s), quoted in the text. Returns the reason as one line of text, e.g. "stale data:
    vehicle 2 telemetry 1.4 s old, no command to it (limit 1 s)"."""

    def age(s: VehicleState) -> str:
        if not s.age_known:
            return "of unknown age (its link's delay not measured: no TIMESYNC answer)"
        a = now_s - s.time_s
        return f"{a:.1f} s old" if a >= 0 else f"stamped {-a:.1f} s ahead"

    who = ", ".join(f"vehicle {s.sysid} telemetry {age(s)}" for s in states if s.sysid in stale)
    return f"stale data: {who}, no command to it (limit {max_state_age_s:g} s)"


def stale_conflict(
    tracks: tuple[Track, Track],
    states: Sequence[VehicleState],
    stale: Sequence[int],
    now_s: float,
    settings: AlertSettings,
) -> tuple[bool, Detection]:
    """Whether a conflict is possible for all the advisor knows, on stale data.

    ``tracks``: both vehicles' last known states dead-reckoned to ``now_s`` (tangent plane, m,
    s); ``states``: those states (their ``time_s`` and velocity, s and m/s); ``stale``: the
    stale system ids;
    ``now_s``: the advisor's clock (s); ``settings``: the alerting settings (required miss m,
    look-ahead s, vertical separation m). A stale vehicle may be anywhere within
    ``speed × age`` (m) of where it is reckoned (anywhere, of unknown age). Returns
    (possible, the ``Detection`` of the dead-reckoned pair): possible when that detection is a
    conflict, or when, not vertically separated, the range or (closest approach ahead within
    the look-ahead) the straight-line miss less that uncertainty is below the required
    miss."""
    seen = detect(*tracks, settings)
    blind = [s for s in states if s.sysid in stale]
    blind_m = (
        math.inf
        if any(not s.age_known for s in blind)  # not speed × inf: NaN for a vehicle at rest
        else sum(math.hypot(s.vn_mps, s.ve_mps) * max(0.0, now_s - s.time_s) for s in blind)
    )
    near = 0.0 < seen.time_to_cpa_s <= settings.look_ahead_s
    could = (seen.range_m - blind_m < settings.required_miss_m) or (
        near and seen.unresolved_miss_m - blind_m < settings.required_miss_m
    )
    return seen.conflict or (could and not seen.vertically_separated), seen
