"""The simulated vehicle's physical parameters (SI units, radians), read by the sim's own reader.

The numbers come from airframe-table TOML text, the same text a real vehicle's configuration
would be taken from (``[airframes.NAME]`` tables, units in the key names, angles in degrees):

    [airframes.trainer]
    kind = "fixed_wing"
    max_bank_deg = 45.0
    roll_rate_dps = 90.0          # or roll_time_constant_s

    [airframes.quad]
    kind = "multirotor"
    max_yaw_rate_dps = 45.0
    yaw_accel_dps2 = 90.0         # or yaw_time_constant_s
    max_accel_mps2 = 2.5          # horizontal acceleration (WPNAV_ACCEL); 2.5 when absent

A fixed wing may also give ``loiter_radius_m`` (ArduPlane's WP_LOITER_RAD: the GUIDED loiter
when no attitude target is in force, ``sim.guided``; 60 when absent, negative for
counter-clockwise). It is the simulator's key only: the advisor's airframe reader refuses it,
so it goes in simulator-only airframe text (``spec_named``'s ``text``) or the spec itself.

Only the data is shared with the advisor: this module parses the text with ``tomllib`` itself
and never uses the advisor's airframe model, so that a mistake there (units, g, a sign) is not
repeated in the simulator's truth. Keys the simulator does not need (``command``,
``cruise_speed_mps``) are ignored.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from .errors import VehicleSpecError

#: Standard gravity (m/s²), the simulator's own.
G_MPS2 = 9.80665

#: A multirotor's horizontal acceleration limit when its table gives none (m/s²): ArduCopter's
#: default WPNAV_ACCEL, 250 cm/s², which limits GUIDED's velocity shaping.
DEFAULT_MAX_ACCEL_MPS2 = 2.5

#: A fixed wing's loiter radius when its table gives none (m): ArduPlane's default
#: WP_LOITER_RAD, 60 m, clockwise seen from above (negative: counter-clockwise).
DEFAULT_LOITER_RADIUS_M = 60.0

FIXED_WING = "fixed_wing"
MULTIROTOR = "multirotor"


@dataclass(frozen=True)
class VehicleSpec:
    """One simulated airframe.

    A fixed wing (``kind == "fixed_wing"``) has ``max_bank_rad`` and exactly one of
    ``roll_rate_rps`` (bank-rate limit, rad/s) or ``roll_time_constant_s`` (first-order lag,
    s). A multirotor has ``max_yaw_rate_rps`` (rad/s) and exactly one of ``yaw_accel_rps2``
    (yaw-acceleration limit, rad/s²) or ``yaw_time_constant_s`` (s), and
    ``max_accel_mps2``, the limit of its horizontal acceleration (m/s²; the velocity is
    controlled apart from the yaw, as in ArduCopter's GUIDED), which a fixed wing ignores.
    ``loiter_radius_m`` is a fixed wing's GUIDED loiter radius (m, at least 1 m in size;
    positive clockwise seen from above, negative counter-clockwise: ArduPlane's
    WP_LOITER_RAD), which a multirotor ignores.
    """

    name: str
    kind: str
    max_bank_rad: float | None = None
    roll_rate_rps: float | None = None
    roll_time_constant_s: float | None = None
    max_yaw_rate_rps: float | None = None
    yaw_accel_rps2: float | None = None
    yaw_time_constant_s: float | None = None
    max_accel_mps2: float = DEFAULT_MAX_ACCEL_MPS2
    loiter_radius_m: float = DEFAULT_LOITER_RADIUS_M

    def __post_init__(self) -> None:
        if self.kind == FIXED_WING:
            limit, response = self.max_bank_rad, (self.roll_rate_rps, self.roll_time_constant_s)
            other = (self.max_yaw_rate_rps, self.yaw_accel_rps2, self.yaw_time_constant_s)
        elif self.kind == MULTIROTOR:
            limit, response = self.max_yaw_rate_rps, (self.yaw_accel_rps2, self.yaw_time_constant_s)
            other = (self.max_bank_rad, self.roll_rate_rps, self.roll_time_constant_s)
        else:
            raise VehicleSpecError(f"airframe {self.name!r}: unknown kind {self.kind!r}")
        if limit is None or not limit > 0.0:
            raise VehicleSpecError(f"airframe {self.name!r}: needs a positive control limit")
        if self.kind == FIXED_WING and not limit < 0.5 * math.pi:
            raise VehicleSpecError(f"airframe {self.name!r}: bank limit must be below 90°")
        if sum(r is not None for r in response) != 1 or any(r is not None for r in other):
            raise VehicleSpecError(
                f"airframe {self.name!r}: give exactly one response (rate limit or time "
                f"constant) of its kind, and none of the other kind"
            )
        if not all(r > 0.0 for r in response if r is not None):
            raise VehicleSpecError(f"airframe {self.name!r}: the response must be positive")
        if not self.max_accel_mps2 > 0.0:
            raise VehicleSpecError(f"airframe {self.name!r}: max_accel_mps2 must be positive")
        if not abs(self.loiter_radius_m) >= 1.0:  # ArduPlane takes |WP_LOITER_RAD| <= 1 as unset
            raise VehicleSpecError(
                f"airframe {self.name!r}: loiter_radius_m must be >= 1 m in size"
            )

    @property
    def is_fixed_wing(self) -> bool:
        """True for a fixed wing (control = bank), False for a multirotor (control = yaw rate)."""
        return self.kind == FIXED_WING

    @property
    def max_control(self) -> float:
        """The control's limit: bank (rad) for a fixed wing, yaw rate (rad/s) for a multirotor."""
        return self.max_bank_rad if self.is_fixed_wing else self.max_yaw_rate_rps

    @property
    def control_rate_limit(self) -> float | None:
        """How fast the control may change (rad/s for bank, rad/s² for yaw rate), or None."""
        return self.roll_rate_rps if self.is_fixed_wing else self.yaw_accel_rps2

    @property
    def control_time_constant_s(self) -> float | None:
        """First-order lag of the control towards its target (s), or None."""
        return self.roll_time_constant_s if self.is_fixed_wing else self.yaw_time_constant_s

    def turn_rate_of(self, control: float, speed_mps: float) -> float:
        """Course rate (rad/s) for a bank angle (rad, coordinated turn g tan φ / V) or a yaw
        rate (rad/s, multirotor), at ground speed ``speed_mps`` (m/s).

        ``control``: the bank φ (rad) for a fixed wing, the yaw rate (rad/s) for a multirotor
        (returned unchanged)."""
        if self.is_fixed_wing:
            return G_MPS2 * math.tan(control) / speed_mps
        return control

    def control_of(self, turn_rate: float, speed_mps: float) -> float:
        """Inverse of ``turn_rate_of``: the bank (rad) or yaw rate (rad/s) giving ``turn_rate``
        (rad/s) at ``speed_mps`` (m/s)."""
        if self.is_fixed_wing:
            return math.atan(turn_rate * speed_mps / G_MPS2)
        return turn_rate

    def max_turn_rate(self, speed_mps: float) -> float:
        """Largest course rate (rad/s) at ground speed ``speed_mps`` (m/s): g tan(φmax)/V for
        a fixed wing; for a multirotor its yaw-rate limit or a_max/V, whichever is smaller
        (its path turns by its horizontal acceleration, not by its yaw)."""
        if self.is_fixed_wing:
            return self.turn_rate_of(self.max_control, speed_mps)
        return min(self.max_yaw_rate_rps, self.max_accel_mps2 / speed_mps)


_FIXED_WING_KEYS = {"max_bank_deg": "max_bank_rad", "roll_rate_dps": "roll_rate_rps"}
_MULTIROTOR_KEYS = {"max_yaw_rate_dps": "max_yaw_rate_rps", "yaw_accel_dps2": "yaw_accel_rps2"}
_SECONDS_KEYS = ("roll_time_constant_s", "yaw_time_constant_s")
_SI_KEYS = ("max_accel_mps2", "loiter_radius_m")


def _number(name: str, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise VehicleSpecError(f"airframe {name!r}: {key} must be a finite number, got {value!r}")
    return float(value)


def spec_from_table(name: str, table: Mapping[str, Any]) -> VehicleSpec:
    """One ``[airframes.NAME]`` table (units in the key names, degrees) as a ``VehicleSpec``
    (radians, seconds).

    ``name``: the airframe's name (NAME), used in the spec and in error messages. ``table``:
    its keys; ``*_deg``, ``*_dps`` and ``*_dps2`` are converted to rad, rad/s and rad/s², the
    ``*_time_constant_s`` kept in s, ``max_accel_mps2`` in m/s² and ``loiter_radius_m`` in m,
    ``kind`` read as text, others ignored. Raises ``VehicleSpecError`` for a non-numeric
    value or an inconsistent spec."""
    fields: dict[str, float] = {}
    for key, field in (_FIXED_WING_KEYS | _MULTIROTOR_KEYS).items():
        if key in table:
            fields[field] = math.radians(_number(name, key, table[key]))
    for key in (*_SECONDS_KEYS, *_SI_KEYS):
        if key in table:
            fields[key] = _number(name, key, table[key])
    return VehicleSpec(name=name, kind=str(table.get("kind")), **fields)


def read_specs(text: str) -> dict[str, VehicleSpec]:
    """Every airframe of airframe-table TOML ``text``, by name."""
    tables = tomllib.loads(text).get("airframes", {})
    return {name: spec_from_table(name, t) for name, t in tables.items()}


def default_specs_text() -> str:
    """The packaged default airframe text (the data only; parsed here, not by the advisor)."""
    from advisor.formats.airframe_file import default_airframes_text

    return default_airframes_text()


def spec_named(name: str, text: str | None = None) -> VehicleSpec:
    """The airframe ``name`` from ``text`` (airframe-table TOML; default: the packaged one)."""
    specs = read_specs(default_specs_text() if text is None else text)
    try:
        return specs[name]
    except KeyError:
        raise VehicleSpecError(
            f"no airframe {name!r} (known: {', '.join(sorted(specs)) or 'none'})"
        ) from None
