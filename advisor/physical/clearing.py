"""Leaving ``traffic`` for ``clear``: the alert's persistence and hysteresis.

Entering ``traffic`` is immediate (an alert is never delayed). Leaving it is not: near the
required miss the straight-line miss of a real pair jitters with every GPS fix and every small
course change (on ArduPilot SITL: 47, 36, 2, 45, 50 m within 7 s against 50 m required), and
without a hold the state would flip traffic/clear on each. Like DAIDALUS's persistence and
hysteresis times, ``traffic`` is left for ``clear`` only when both hold:

* *persistence*: the conflict test (``detection``; on stale data, a conflict judged possible,
  ``freshness``) has been false continuously for ``clear_persistence_s``;
* *hysteresis*: the pair is clearly apart — vertically separated, or no closest approach ahead
  in straight flight (the range opening or constant), or a straight-line miss at least
  ``required_miss_m + clear_hysteresis_m``.

Until then the state stays ``traffic``, with no command, and the reason says which condition
holds it. Nothing else changes: engaging needs a conflict, and ``resolution``,
``clear_of_conflict`` and their release are their own steps (``release``).
"""

from __future__ import annotations

from .airframes import AlertSettings
from .detection import Detection


def clearly_apart(seen: Detection, settings: AlertSettings) -> bool:
    """The hysteresis condition: whether the conflict test ``seen`` shows the pair clearly
    apart, not merely just outside the conflict test.

    ``seen``: the conflict test at this instant (range m, time to the straight-line closest
    approach s, its miss m, vertical separation). ``settings``: ``required_miss_m`` and
    ``clear_hysteresis_m`` (m) are read. True when vertically separated, when no closest
    approach lies ahead (``time_to_cpa_s`` ≤ 0) or when the straight-line miss is at least
    ``required_miss_m + clear_hysteresis_m``."""
    if seen.vertically_separated or seen.time_to_cpa_s <= 0.0:
        return True
    return seen.unresolved_miss_m >= settings.required_miss_m + settings.clear_hysteresis_m


def traffic_hold(seen: Detection, cleared_for_s: float, settings: AlertSettings) -> str:
    """Why ``traffic`` is held although the conflict test is false now, or "" to clear.

    ``seen``: the conflict test at this instant (no conflict). ``cleared_for_s``: how long (s)
    the conflict test has been false without a break (``math.inf`` when it never was true).
    ``settings``: ``clear_persistence_s`` (s), ``required_miss_m`` and ``clear_hysteresis_m``
    (m) are read. Returns the advisory's reason, e.g. "holding traffic: conflict cleared 0.8 s
    ago, clears after 2 s", or "" when both persistence and hysteresis allow ``clear``."""
    need_s = settings.clear_persistence_s
    if cleared_for_s < need_s:
        return (
            f"holding traffic: conflict cleared {cleared_for_s:.1f} s ago, "
            f"clears after {need_s:g} s"
        )
    if not clearly_apart(seen, settings):
        band = settings.required_miss_m + settings.clear_hysteresis_m
        return (
            f"holding traffic: straight-line miss {seen.unresolved_miss_m:.0f} m, "
            f"clears at {band:g} m (required {settings.required_miss_m:g} m + hysteresis "
            f"{settings.clear_hysteresis_m:g} m)"
        )
    return ""
