"""The conflict test: is the pair, flying straight from now, going to pass too close?

A conflict needs: not vertically separated until the closest approach, and either already
closer than the required miss (at any speed, closing or not: two hovering copters 2 m apart are
in conflict, and a pair inside the required miss is never "clear"), or a closest approach ahead
(time > 0), within the look-ahead or (slow closure) already within the alert range, with a
straight-line (*unresolved*) miss below the required miss. Straight-line prediction works at
any speed; whether a turn can be advised is decided later (``outcomes``: not below
``vehicle_state.MIN_SPEED_MPS``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .airframes import AlertSettings
from .encounter import Track, straight_line_cpa, vertically_separated


@dataclass(frozen=True)
class Detection:
    """The conflict test at one instant (metres, seconds from that instant)."""

    range_m: float  # horizontal range now
    time_to_cpa_s: float  # straight-line closest approach; ≤ 0: the range is opening
    unresolved_miss_m: float  # horizontal miss at that closest approach
    vertically_separated: bool
    conflict: bool

    @property
    def why_not(self) -> str:
        """The advisory's reason when there is no conflict."""
        if self.vertically_separated:
            return "vertically separated"
        return "no conflict within look-ahead"


def detect(ref: Track, other: Track, settings: AlertSettings) -> Detection:
    """The conflict test for two tracks at the same instant, with ``settings``'
    ``required_miss_m``, ``vertical_separation_m``, ``look_ahead_s`` and ``alert_range_m``.

    ``ref`` and ``other``: the two vehicles' ``Track`` (tangent plane, m, rad, s) at that
    instant; the range, the time to the straight-line closest approach and its miss are
    measured from ``ref`` to ``other`` (the test itself is symmetric). Returns the
    ``Detection`` (metres, seconds from that instant) with its ``conflict`` verdict."""
    rng = math.hypot(other.north_m - ref.north_m, other.east_m - ref.east_m)
    t_cpa, unresolved = straight_line_cpa(ref, other)
    separated = vertically_separated(ref, other, max(t_cpa, 0.0), settings.vertical_separation_m)
    # within the look-ahead, or (slow closure) already within the alert range
    near = t_cpa <= settings.look_ahead_s or rng <= settings.alert_range_m
    closing = t_cpa > 0.0 and near and unresolved < settings.required_miss_m
    conflict = (not separated) and (closing or rng < settings.required_miss_m)
    return Detection(rng, t_cpa, unresolved, separated, conflict)
