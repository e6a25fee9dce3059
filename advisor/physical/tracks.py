"""Step 1 of the advisory: the two vehicles' states as tracks in one tangent plane at *now*.

Each state is checked (``VehicleState.validate``), put in the tangent plane and dead-reckoned
along its current turn to now (``encounter``); the reference (the paper's vehicle 1) first.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from ..errors import InvalidInputError
from .airframes import Config
from .encounter import Track, VehicleState, pair_at, to_track
from .geodesy import TangentPlane

#: The two vehicles at one instant, the reference (the paper's vehicle 1) first.
Pair = tuple[Track, Track]


#: The tangent plane is moved to the vehicles when the first is farther than this from its
#: origin (m): the flat-plane error is ≈ s³/(6R²), 4 mm at 10 km (``geodesy``). ArduPilot
#: reports positions before its first GPS fix (here 0.0003°, -0.00006°: near 0, 0), then
#: the true one, 15 000 km away; a plane kept at the first origin turned SITL's courses by
#: 20° and its speeds by 13 % and predicted a 106 m miss that came out 31 m.
ANCHOR_RANGE_M = 10_000.0


def _far_from(plane: TangentPlane, s: VehicleState) -> bool:
    """True when state ``s`` is more than ``ANCHOR_RANGE_M`` from ``plane``'s origin."""
    n, e, _ = plane.to_ned(s.lat_rad, s.lon_rad, 0.0)
    return math.hypot(n, e) > ANCHOR_RANGE_M


def _reference_first(a: Track, b: Track, reference: int | None) -> Pair:
    ref = min(a.sysid, b.sysid) if reference is None else reference
    return (a, b) if a.sysid == ref else (b, a)


def pair_tracks(
    states: Sequence[VehicleState],
    now_s: float,
    plane: TangentPlane | None,
    config: Config,
    reference: int | None,
) -> tuple[TangentPlane, Pair]:
    """Both vehicles' ``states`` as tracks at ``now_s`` (s), the reference first.

    ``plane``: the tangent plane so far (``None`` at the start); it is anchored at the first
    vehicle on a 0.001° grid, and moved when that vehicle is farther than ``ANCHOR_RANGE_M``
    from its origin. ``config``: the airframes; ``reference``: the paper's vehicle 1 (default:
    the smaller system id). Returns the plane and the pair. Raises ``InvalidInputError`` for
    other than two vehicles, a repeated system id or a state that fails its checks."""
    if len(states) != 2:
        raise InvalidInputError(f"need exactly two vehicles, got {len(states)}")
    a, b = states
    if a.sysid == b.sysid:
        raise InvalidInputError(f"both vehicles have system id {a.sysid}")
    for s in states:
        s.validate()
    if plane is None or _far_from(plane, a):
        # the origin on a 0.001° grid: where the first fix happened to fall (GPS noise,
        # which sample came first) must not change the arithmetic of the whole run
        plane = TangentPlane(
            *(math.radians(round(math.degrees(v), 3)) for v in (a.lat_rad, a.lon_rad)), 0.0
        )
    ta = to_track(a, plane, config.airframe_of(a.sysid))
    tb = to_track(b, plane, config.airframe_of(b.sysid))
    return plane, _reference_first(*pair_at(ta, tb, now_s), reference)
