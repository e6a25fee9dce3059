"""Airframes, the vehicle-to-airframe map and the alerting settings (types, SI units).

A fixed wing turns at g tan(bank)/V (coordinated turn) up to its bank limit and rolls in at a
roll-rate limit or with a first-order time constant; a multirotor flies the unicycle path at its
ground speed, turning at its commanded yaw rate up to its limit, reached at a yaw-acceleration
limit or with a time constant; its path turns by its horizontal acceleration (ArduCopter's
GUIDED velocity does not follow the yaw), so with a limit ``max_accel_mps2`` on it the path
turns at most at min(max_yaw_rate, max_accel/V). The dataclasses hold SI units and radians;
the airframe file (TOML, units in the key names) is read and written by
``advisor.formats.airframe_file``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from enum import StrEnum

from ..errors import ConfigError

G = 9.80665  # standard gravity, m/s²
#: The advisor's own MAVLink system id (the link's ``OWN_SYSID``): never a vehicle's.
ADVISOR_SYSID = 250


class Recovery(StrEnum):
    """What a vehicle does once the encounter is over."""

    # keep the guided mode, commands stop: ArduPlane then loiters round the point where it
    # entered GUIDED (WP_LOITER_RAD), ArduCopter stops after GUID_TIMEOUT (seen on SITL) —
    # not "straight and level"; the advisor keeps watching both as any pair
    STAY = "stay"
    PREVIOUS_MODE = "previous_mode"  # return to the mode it was in before the advisory
    RESUME_MISSION = "resume_mission"  # switch to AUTO


@dataclass(frozen=True)
class Response:
    """How fast a turn command bites: a rate limit or a first-order time constant.

    For a fixed wing the limit is on the bank angle (rad/s), for a multirotor on the yaw rate
    (rad/s²). Exactly one of the two is set.
    """

    rate_limit: float | None = None
    time_constant_s: float | None = None


@dataclass(frozen=True)
class Airframe:
    """One airframe. ``max_bank`` is set for fixed wings, ``max_yaw_rate`` for multirotors;
    ``max_accel_mps2`` is a multirotor's horizontal acceleration limit (m/s², e.g. ArduCopter's
    WPNAV_ACCEL), None for no limit beyond the yaw rate's."""

    name: str
    kind: str  # "fixed_wing" | "multirotor"
    command: str  # "bank" | "yaw_rate"
    response: Response
    max_bank: float | None = None  # rad
    max_yaw_rate: float | None = None  # rad/s
    cruise_speed_mps: float | None = None
    max_accel_mps2: float | None = None

    @property
    def is_fixed_wing(self) -> bool:
        """True for a fixed wing (commanded in bank), False for a multirotor (yaw rate)."""
        return self.kind == "fixed_wing"

    def max_turn_rate(self, speed_mps: float) -> float:
        """Largest turn rate of the path (rad/s) at ground speed ``speed_mps`` (m/s):
        g tan(max_bank)/V for a fixed wing; for a multirotor ``max_yaw_rate``, or
        ``max_accel_mps2``/V where that is smaller (the centripetal acceleration V ω it can
        give)."""
        if self.is_fixed_wing:
            return G * math.tan(self.max_bank) / speed_mps
        if self.max_accel_mps2 is None:
            return self.max_yaw_rate
        return min(self.max_yaw_rate, self.max_accel_mps2 / speed_mps)

    def turn_rate_of(self, control: float, speed_mps: float) -> float:
        """Turn rate (rad/s) at ground speed ``speed_mps`` (m/s) for ``control``, a bank angle
        (fixed wing, rad; coordinated turn g tan(bank)/V) or a yaw rate (multirotor, rad/s)."""
        if self.is_fixed_wing:
            return G * math.tan(control) / speed_mps
        return control

    def control_of(self, turn_rate: float, speed_mps: float) -> float:
        """Inverse of ``turn_rate_of``: the bank angle (rad) or yaw rate (rad/s) that gives
        ``turn_rate`` (rad/s) at ground speed ``speed_mps`` (m/s)."""
        if self.is_fixed_wing:
            return math.atan(turn_rate * speed_mps / G)
        return turn_rate

    @property
    def max_control(self) -> float:
        """The command's limit: ``max_bank`` (rad) or ``max_yaw_rate`` (rad/s)."""
        return self.max_bank if self.is_fixed_wing else self.max_yaw_rate


@dataclass(frozen=True)
class AlertSettings:
    """When to act, how to hold and when to let go (SI units)."""

    required_miss_m: float
    vertical_separation_m: float
    look_ahead_s: float
    alert_range_m: float = 150.0
    tie_tol_m: float = 1.0
    switch_margin_m: float = 10.0
    engage_margin_m: float = 10.0
    engage_lead_s: float = 2.0
    latency_s: float = 0.3
    max_state_age_s: float = 1.0
    release_hold_s: float = 3.0
    clear_persistence_s: float = 2.0  # traffic is left only after this long without conflict
    clear_hysteresis_m: float = 10.0  # ...and a straight-line miss of required + this (clearing)
    recovery: Recovery = Recovery.PREVIOUS_MODE
    command_pilot_modes: bool = False  # command a vehicle in a mode its pilot flies
    robust_engagement: bool = False  # engage while either vehicle alone still could (last_moment)


@dataclass(frozen=True)
class Config:
    """Everything the airframe file holds."""

    airframes: Mapping[str, Airframe]
    vehicles: Mapping[int, str]  # system id → airframe name
    alerting: AlertSettings
    source: str = "<memory>"
    uncontrolled: frozenset[int] = frozenset()  # watched, never commanded (controlled = false)
    signing_key_file: str | None = None  # [link] signing_key: the MAVLink 2 signing key's file

    def airframe_of(self, sysid: int) -> Airframe:
        """The airframe of system id ``sysid``; ``ConfigError`` when [vehicles] has none."""
        try:
            return self.airframes[self.vehicles[sysid]]
        except KeyError:
            known = ", ".join(str(k) for k in sorted(self.vehicles)) or "none"
            raise ConfigError(
                f"{self.source}: no airframe for system id {sysid} in [vehicles] (known: {known})"
            ) from None
