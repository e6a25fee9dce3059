"""One vehicle's telemetry as the link layer delivers it: ``VehicleState``, the boundary type
(SI units and radians, the unit in each name), its checks, and the overlap of two.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import InvalidInputError
from .geodesy import TangentPlane

#: Below this ground speed a vehicle cannot be modelled as flying a path: its state is still
#: valid (conflict detection works at any speed), but no turn is advised (``nondimensional``).
MIN_SPEED_MPS = 0.5
MAX_SPEED_MPS = 400.0
ALT_MIN_M = -1000.0
ALT_MAX_M = 100_000.0
#: Two vehicles closer than this horizontally and vertically overlap (m): the size of the
#: small aircraft the advisor flies (wingspans up to ~3 m) with a margin. They are colliding,
#: or the data is wrong: no turn resolves that, and it is never "clear" (``overlap_reason``).
COLLISION_RANGE_M = 5.0


@dataclass(frozen=True)
class VehicleState:
    """One vehicle's telemetry at ``time_s`` (the advisor's clock, seconds).

    ``roll_rad`` (fixed wing) and ``yaw_rate_rps`` (multirotor) give the current turn, from
    which roll-in starts; when absent the vehicle is taken as flying straight.
    ``age_known``: False when ``time_s`` is only the latest the state can be from, its delay
    on the way not yet measured (``link.timesync``): its age is then unknown, and it is stale
    (``freshness``).
    """

    sysid: int
    time_s: float
    lat_rad: float
    lon_rad: float
    alt_m: float
    vn_mps: float
    ve_mps: float
    vd_mps: float
    heading_rad: float | None = None
    roll_rad: float | None = None
    yaw_rate_rps: float | None = None
    age_known: bool = True

    def age_s(self, now_s: float) -> float:
        """The age (s) at ``now_s`` (s, the advisor's clock); infinite when not known."""
        return now_s - self.time_s if self.age_known else math.inf

    def validate(self) -> None:
        """Raise ``InvalidInputError`` naming the vehicle and the field for impossible input."""
        who = f"vehicle {self.sysid}"
        if not (isinstance(self.sysid, int) and 1 <= self.sysid <= 255):
            raise InvalidInputError(f"system id must be an integer in 1..255, got {self.sysid!r}")
        required = (self.time_s, self.lat_rad, self.lon_rad, self.alt_m)
        required += (self.vn_mps, self.ve_mps, self.vd_mps)
        for name, v in zip(_REQUIRED, required, strict=True):
            if not (isinstance(v, _NUMBER) and math.isfinite(v)):
                raise InvalidInputError(f"{who}: {name} must be a finite number, got {v!r}")
        optional = (self.heading_rad, self.roll_rad, self.yaw_rate_rps)
        for name, v in zip(_OPTIONAL, optional, strict=True):
            if v is not None and not (isinstance(v, _NUMBER) and math.isfinite(v)):
                raise InvalidInputError(f"{who}: {name} must be a finite number, got {v!r}")
        if abs(self.lat_rad) > math.pi / 2:
            raise InvalidInputError(
                f"{who}: latitude {math.degrees(self.lat_rad):.6g} deg is outside [-90, 90]"
            )
        if abs(self.lon_rad) > math.pi:
            raise InvalidInputError(
                f"{who}: longitude {math.degrees(self.lon_rad):.6g} deg is outside [-180, 180]"
            )
        if not ALT_MIN_M <= self.alt_m <= ALT_MAX_M:
            raise InvalidInputError(f"{who}: altitude {self.alt_m:g} m is not plausible")
        if self.roll_rad is not None and abs(self.roll_rad) >= math.radians(89.0):
            raise InvalidInputError(f"{who}: roll {math.degrees(self.roll_rad):.4g} deg")
        v = math.hypot(self.vn_mps, self.ve_mps)
        if v > MAX_SPEED_MPS:
            raise InvalidInputError(f"{who}: ground speed {v:.4g} m/s is not plausible")
        if abs(self.vd_mps) > MAX_SPEED_MPS:  # 1e300 m/s down read as "vertically separated"
            raise InvalidInputError(
                f"{who}: vertical speed {self.vd_mps:.4g} m/s is not plausible "
                f"(beyond {MAX_SPEED_MPS:g} m/s)"
            )


#: ``VehicleState.validate``'s fields, in the order it checks them, and what a number is.
_REQUIRED = ("time_s", "lat_rad", "lon_rad", "alt_m", "vn_mps", "ve_mps", "vd_mps")
_OPTIONAL = ("heading_rad", "roll_rad", "yaw_rate_rps")
_NUMBER = (int, float)


def overlap_reason(a: VehicleState, b: VehicleState) -> str | None:
    """Why two states ``a`` and ``b`` (checked ones) cannot be advised on because the vehicles
    overlap: closer than ``COLLISION_RANGE_M`` horizontally and vertically, which is a
    collision already (or wrong data), not a conflict a turn can resolve. None when they do
    not overlap."""
    plane = TangentPlane(a.lat_rad, a.lon_rad, 0.0)
    n, e, _ = plane.to_ned(b.lat_rad, b.lon_rad, 0.0)
    horizontal, vertical = math.hypot(n, e), abs(b.alt_m - a.alt_m)
    if horizontal >= COLLISION_RANGE_M or vertical >= COLLISION_RANGE_M:
        return None
    return (
        f"vehicles {a.sysid} and {b.sysid} are {horizontal:.1f} m apart ({vertical:.1f} m "
        f"vertically): closer than {COLLISION_RANGE_M:g} m, already in collision (or the "
        "data is wrong); no advisory"
    )
