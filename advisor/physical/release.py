"""Letting go of a resolution: the release criteria and the way back.

The advisory is released (``clear_of_conflict``, the recovery action) when the range is
opening, straight flight from here has no closest approach ahead, the range is at least
``required_miss_m``, and, unless the recovery is ``stay``, turning back to the courses flown
when the advisory engaged would not bring the pair within ``required_miss_m`` again — or the
pair is already ``RELEASE_RANGE_FACTOR`` alert ranges apart or has flown straight past the
closest approach for ``MAX_STRAIGHT_S`` (then a way back that closes is a new encounter).
Until then each holds its turn where the turns keep the pair ``required_miss_m`` apart
(``circling_miss_m``), else both fly straight (``Advisor``: the maneuver is over).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..synthesis.kinematics import advance
from .airframes import AlertSettings, Recovery
from .detection import Detection
from .encounter import Track, range_rate_mps

#: Opening and this many alert ranges apart, or flying straight past the maneuver's closest
#: approach for ``MAX_STRAIGHT_S``, the pair is released even when the way back would close
#: again: flying straight on would take both away from their missions for ever (a symmetric
#: crossing; a pair left nearly parallel opens at 2.7 m/s); the way back, if it closes, is a
#: new encounter, detected and resolved as one.
RELEASE_RANGE_FACTOR = 2.0
MAX_STRAIGHT_S = 20.0
RECOVERY_HORIZON_S = 60.0  # the way back is sampled over this long (s) ...
RECOVERY_STEP_S = 0.05  # ... at this step (s)


@dataclass(frozen=True)
class Release:
    """Whether to release now; ``hold_note`` says why not when only the way back holds it
    (appended to the advisory's reason), else empty."""

    release: bool
    hold_note: str = ""


def recovery_miss_m(
    ref: Track, other: Track, engaged_courses: Mapping[int, float], recovery: Recovery
) -> float:
    """Closest approach (m) if both turned back now, at their maximum rate, to the courses
    (rad, by system id) they flew when the advisory engaged, then flew straight; ``math.inf``
    for the ``stay`` recovery (straight on) or when no courses were recorded.

    Sampled over the return and ``RECOVERY_HORIZON_S`` beyond at ``RECOVERY_STEP_S`` along
    exact arcs (``kinematics.advance``); the range only grows after the last turn ends and the
    pair is opening (straight flight).

    ``ref`` and ``other``: the two vehicles' ``Track`` (m, rad, s) now. ``engaged_courses``:
    by system id, the course (rad, clockwise from north) each flew at engagement; a vehicle
    missing from it holds its current course. ``recovery``: the configured ``Recovery``
    (``stay`` has no way back). Each vehicle turns the shorter way at its ``max_turn_rate``
    (rad/s)."""
    if recovery is Recovery.STAY or not engaged_courses:
        return math.inf
    t = np.arange(0.0, RECOVERY_HORIZON_S, RECOVERY_STEP_S)
    paths = []
    for tr in (ref, other):
        target = engaged_courses.get(tr.sysid, tr.course)
        err = (target - tr.course + math.pi) % (2.0 * math.pi) - math.pi
        w = math.copysign(tr.max_turn_rate, err)
        t_turn = abs(err) / tr.max_turn_rate
        tt = np.minimum(t, t_turn)
        # the turn back for tt, then straight for t - tt
        p, c_end = advance(complex(tr.north_m, tr.east_m), tr.course, tr.speed_mps, w, tt)
        p, _ = advance(p, c_end, tr.speed_mps, 0.0, t - tt)
        paths.append(p)
    return float(np.abs(paths[0] - paths[1]).min())


def circling_miss_m(ref: Track, other: Track) -> float:
    """Closest approach (m) if both held their current turns (rate, speed) from now: sampled
    at ``RECOVERY_STEP_S`` over one full circle of the slower turner (at most
    ``RECOVERY_HORIZON_S``), along exact arcs (``kinematics.advance``); a straight flier's
    part of it is a line.

    ``ref`` and ``other``: the two vehicles' ``Track`` (m, rad, s) now."""
    rates = [abs(t.turn_rate) for t in (ref, other) if abs(t.turn_rate) > 1e-9]
    period = 2.0 * math.pi / min(rates) if rates else RECOVERY_HORIZON_S
    t = np.arange(0.0, min(period, RECOVERY_HORIZON_S) + RECOVERY_STEP_S, RECOVERY_STEP_S)
    paths = [
        advance(complex(tr.north_m, tr.east_m), tr.course, tr.speed_mps, tr.turn_rate, t)[0]
        for tr in (ref, other)
    ]
    return float(np.abs(paths[0] - paths[1]).min())


def release_check(
    ref: Track,
    other: Track,
    seen: Detection,
    settings: AlertSettings,
    engaged_courses: Mapping[int, float],
    straight_s: float = 0.0,
) -> Release:
    """The release criteria (module docstring) for two tracks at one instant, with the
    conflict test ``seen`` at that instant.

    ``ref`` and ``other``: the two vehicles' ``Track`` (m, rad, s) at that instant.
    ``settings``: the alerting settings; ``required_miss_m`` (m) and ``recovery`` are read.
    ``engaged_courses``: by system id, the courses (rad) flown when the advisory engaged, for
    the way back (``recovery_miss_m``). ``straight_s``: how long (s) both have flown straight
    past the maneuver's closest approach. Returns the ``Release``, with a ``hold_note`` when only
    the way back holds it."""
    if not (
        range_rate_mps(ref, other) > 0.0
        and seen.time_to_cpa_s <= 0.0
        and seen.range_m >= settings.required_miss_m
    ):
        return Release(False)
    back = recovery_miss_m(ref, other, engaged_courses, settings.recovery)
    far = RELEASE_RANGE_FACTOR * settings.alert_range_m
    if back < settings.required_miss_m and seen.range_m < far and straight_s < MAX_STRAIGHT_S:
        # returning to the courses flown before would close again
        return Release(
            False, f"; holding: the way back to the previous courses comes {back:.0f} m close"
        )
    return Release(True)
