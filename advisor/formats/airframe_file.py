"""The airframe file (TOML): airframes, the vehicle-to-airframe map and the alerting settings.

A fixed wing turns at g tan(bank)/V (coordinated turn) up to its bank limit and rolls in at a
roll-rate limit or with a first-order time constant; a multirotor flies the unicycle path at its
ground speed, turning at its commanded yaw rate up to its limit, reached at a yaw-acceleration
limit or with a time constant; its path turns at most at min(max_yaw_rate, max_accel/V) when
``max_accel_mps2`` (its horizontal acceleration limit) is given. File keys carry their units
(``max_bank_deg``); the dataclasses hold SI units and radians.

    [airframes.trainer]
    kind = "fixed_wing"
    max_bank_deg = 35.0
    roll_rate_dps = 60.0            # or roll_time_constant_s
    command = "bank"

    [airframes.quad]
    kind = "multirotor"
    max_yaw_rate_dps = 45.0
    yaw_accel_dps2 = 180.0          # or yaw_time_constant_s
    max_accel_mps2 = 2.5            # optional: horizontal acceleration (WPNAV_ACCEL)
    command = "yaw_rate"

    [vehicles]
    1 = "trainer"
    2 = "quad"

    [alerting]
    required_miss_m = 50.0
    vertical_separation_m = 30.0
    look_ahead_s = 30.0
    command_pilot_modes = false     # true: command a vehicle even in MANUAL, FBWA, ALT_HOLD…

    [link]                          # optional
    signing_key = "link.key"        # MAVLink 2 signing: 32 raw bytes, beside this file

Every field is validated; an error names the file, the table and the key.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

from ..errors import ConfigError
from ..physical.airframes import (
    ADVISOR_SYSID,
    Airframe,
    AlertSettings,
    Config,
    Recovery,
    Response,
)

#: The packaged default airframes and alerting settings (no [vehicles] table).
DEFAULT_FILE = "default_airframes.toml"
#: An airframe file is a few kB; a larger one is refused unread (e.g. /dev/zero, which hung).
MAX_FILE_BYTES = 1 << 20


_FIXED_WING_KEYS = {
    "kind",
    "max_bank_deg",
    "roll_rate_dps",
    "roll_time_constant_s",
    "command",
    "cruise_speed_mps",
}
_MULTIROTOR_KEYS = {
    "kind",
    "max_yaw_rate_dps",
    "yaw_accel_dps2",
    "yaw_time_constant_s",
    "max_accel_mps2",
    "command",
    "cruise_speed_mps",
}
_ALERTING_KEYS = {
    "required_miss_m": (1.0, 1e5, None),
    "vertical_separation_m": (0.0, 1e5, None),
    "look_ahead_s": (1.0, 3600.0, None),
    "alert_range_m": (0.0, 1e5, 150.0),
    "tie_tol_m": (0.0, 1e3, 1.0),
    "switch_margin_m": (0.0, 1e4, 10.0),
    "engage_margin_m": (0.0, 1e4, 10.0),
    "engage_lead_s": (0.0, 600.0, 2.0),
    "latency_s": (0.0, 10.0, 0.3),
    "max_state_age_s": (0.05, 60.0, 1.0),
    "release_hold_s": (0.0, 600.0, 3.0),
    "clear_persistence_s": (0.0, 600.0, 2.0),
    "clear_hysteresis_m": (0.0, 1e4, 10.0),
}
#: The [alerting] keys that are true or false (false by default).
_ALERTING_FLAGS = ("command_pilot_modes", "robust_engagement")


class _Reader:
    def __init__(self, source: str):
        self.source = source

    def fail(self, where: str, msg: str) -> ConfigError:
        return ConfigError(f"{self.source}: {where}: {msg}")

    def number(
        self,
        table: Mapping[str, Any],
        where: str,
        key: str,
        lo: float,
        hi: float,
        default: float | None = None,
        required: bool = True,
    ) -> float | None:
        if key not in table:
            if default is not None or not required:
                return default
            raise self.fail(where, f"{key} is required")
        v = table[key]
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise self.fail(where, f"{key} must be a number, got {v!r}")
        try:
            v = float(v)
        except OverflowError:  # an integer of hundreds of digits
            digits = len(str(abs(v)))
            raise self.fail(
                where, f"{key} must be in [{lo:g}, {hi:g}], got {digits} digits"
            ) from None
        if not (math.isfinite(v) and lo <= v <= hi):
            raise self.fail(where, f"{key} must be in [{lo:g}, {hi:g}], got {v!r}")
        return v

    def unknown(self, table: Mapping[str, Any], where: str, allowed: set[str]) -> None:
        extra = sorted(set(table) - allowed)
        if extra:
            raise self.fail(
                where, f"unknown key {extra[0]!r} (allowed: {', '.join(sorted(allowed))})"
            )


def _airframe(rd: _Reader, name: str, t: Any) -> Airframe:
    where = f"[airframes.{name}]"
    if not isinstance(t, dict):
        raise rd.fail(where, "must be a table")
    kind = t.get("kind")
    command = t.get("command")
    if kind == "fixed_wing":
        rd.unknown(t, where, _FIXED_WING_KEYS)
        if command != "bank":
            raise rd.fail(where, f'command must be "bank" for a fixed wing, got {command!r}')
        bank = rd.number(t, where, "max_bank_deg", 1.0, 80.0)
        rate = rd.number(t, where, "roll_rate_dps", 1.0, 720.0, required=False)
        tau = rd.number(t, where, "roll_time_constant_s", 0.01, 10.0, required=False)
        if (rate is None) == (tau is None):
            raise rd.fail(where, "give exactly one of roll_rate_dps and roll_time_constant_s")
        response = Response(None if rate is None else math.radians(rate), tau)
        speed = rd.number(t, where, "cruise_speed_mps", 0.5, 400.0, required=False)
        return Airframe(
            name, kind, command, response, max_bank=math.radians(bank), cruise_speed_mps=speed
        )
    if kind == "multirotor":
        rd.unknown(t, where, _MULTIROTOR_KEYS)
        if command != "yaw_rate":
            raise rd.fail(where, f'command must be "yaw_rate" for a multirotor, got {command!r}')
        yaw = rd.number(t, where, "max_yaw_rate_dps", 1.0, 720.0)
        acc = rd.number(t, where, "yaw_accel_dps2", 1.0, 1e4, required=False)
        tau = rd.number(t, where, "yaw_time_constant_s", 0.01, 10.0, required=False)
        if (acc is None) == (tau is None):
            raise rd.fail(where, "give exactly one of yaw_accel_dps2 and yaw_time_constant_s")
        response = Response(None if acc is None else math.radians(acc), tau)
        speed = rd.number(t, where, "cruise_speed_mps", 0.5, 400.0, required=False)
        accel = rd.number(t, where, "max_accel_mps2", 0.01, 100.0, required=False)
        return Airframe(
            name,
            kind,
            command,
            response,
            max_yaw_rate=math.radians(yaw),
            cruise_speed_mps=speed,
            max_accel_mps2=accel,
        )
    raise rd.fail(where, f'kind must be "fixed_wing" or "multirotor", got {kind!r}')


def parse_config(data: Mapping[str, Any], source: str = "<memory>") -> Config:
    """Validate an already-parsed TOML document ``data`` (a dict from ``tomllib``) into a
    ``Config``; ``source`` (a file name) starts every error message. Raises ``ConfigError``
    naming the table and the key."""
    rd = _Reader(source)
    rd.unknown(data, "top level", {"airframes", "vehicles", "alerting", "link"})
    frames = data.get("airframes")
    if not isinstance(frames, dict) or not frames:
        raise rd.fail("[airframes]", "at least one airframe table is required")
    airframes = {name: _airframe(rd, name, t) for name, t in frames.items()}

    vt = data.get("vehicles")
    if not isinstance(vt, dict) or not vt:
        raise rd.fail("[vehicles]", 'required: system id = airframe name, e.g. 1 = "trainer"')
    vehicles: dict[int, str] = {}
    uncontrolled: set[int] = set()
    keys: dict[int, str] = {}
    for key, entry in vt.items():
        sysid = _sysid(rd, key, keys)
        keys[sysid] = key
        name, controlled = _vehicle_entry(rd, key, entry)
        if name not in airframes:
            known = ", ".join(sorted(airframes))
            raise rd.fail("[vehicles]", f"{key} = {name!r} names no airframe (defined: {known})")
        vehicles[sysid] = name
        if not controlled:
            uncontrolled.add(sysid)

    at = data.get("alerting")
    if not isinstance(at, dict):
        raise rd.fail(
            "[alerting]", "required: required_miss_m, vertical_separation_m, look_ahead_s"
        )
    rd.unknown(at, "[alerting]", set(_ALERTING_KEYS) | {"recovery", *_ALERTING_FLAGS})
    values = {
        k: rd.number(at, "[alerting]", k, lo, hi, dflt)
        for k, (lo, hi, dflt) in _ALERTING_KEYS.items()
    }
    rec = at.get("recovery", Recovery.PREVIOUS_MODE.value)
    try:
        recovery = Recovery(rec)
    except ValueError:
        allowed = ", ".join(r.value for r in Recovery)
        raise rd.fail("[alerting]", f"recovery must be one of {allowed}, got {rec!r}") from None
    for k in _ALERTING_FLAGS:
        values[k] = at.get(k, False)
        if not isinstance(values[k], bool):
            raise rd.fail("[alerting]", f"{k} must be true or false, got {values[k]!r}")
    settings = AlertSettings(**values, recovery=recovery)
    key_file = _signing_key_file(rd, data.get("link"), source)
    return Config(airframes, vehicles, settings, source, frozenset(uncontrolled), key_file)


def _signing_key_file(rd: _Reader, table: Any, source: str) -> str | None:
    """The optional ``[link]`` table: ``signing_key = "FILE"``, the MAVLink 2 signing key's
    file (32 raw bytes, read by the link), relative to the airframe file's folder. Returns
    the path, or None without one."""
    if table is None:
        return None
    if not isinstance(table, dict):
        raise rd.fail("[link]", f"must be a table, got {table!r}")
    rd.unknown(table, "[link]", {"signing_key"})
    key = table.get("signing_key")
    if key is None:
        return None
    if not isinstance(key, str) or not key:
        raise rd.fail("[link]", f"signing_key must be a file name, got {key!r}")
    base = Path(source).parent if source and not source.startswith("<") else Path()
    return str(base / key)


def _sysid(rd: _Reader, key: str, seen: Mapping[int, str]) -> int:
    """The system id of the ``[vehicles]`` key ``key`` (decimal digits, 1..255, not the
    advisor's own ``ADVISOR_SYSID``); ``seen`` maps the ids read so far to their keys, so that
    "1" and "01" cannot both name vehicle 1."""
    where = "[vehicles]"
    if not (key.isascii() and key.isdigit()):
        raise rd.fail(where, f"key {key!r} is not a MAVLink system id (1..255)")
    if len(key.lstrip("0")) > 3:
        raise rd.fail(where, f"system id {key} is outside 1..255")
    sysid = int(key)
    if sysid in seen:
        raise rd.fail(where, f"keys {seen[sysid]!r} and {key!r} are both system id {sysid}")
    if key != str(sysid):
        raise rd.fail(where, f"key {key!r}: write system id {sysid} without leading zeros")
    if not 1 <= sysid <= 255:
        raise rd.fail(where, f"system id {sysid} is outside 1..255")
    if sysid == ADVISOR_SYSID:
        raise rd.fail(where, f"system id {sysid} is the advisor's own, not a vehicle's")
    return sysid


def _vehicle_entry(rd: _Reader, key: str, entry: Any) -> tuple[str, bool]:
    """One ``[vehicles]`` entry: ``1 = "trainer"``, or ``3 = { airframe = "surveyor",
    controlled = false }`` for a vehicle the advisor may watch but never command (a manned
    aircraft, another operator's drone). Returns (airframe name, controlled)."""
    where = "[vehicles]"
    if isinstance(entry, str):
        return entry, True
    if not isinstance(entry, dict):
        raise rd.fail(where, f"{key} = {entry!r}: an airframe name or {{ airframe = NAME }}")
    rd.unknown(entry, f"{where} {key}", {"airframe", "controlled"})
    name = entry.get("airframe")
    if not isinstance(name, str):
        raise rd.fail(where, f"{key}: airframe = NAME is required, got {name!r}")
    controlled = entry.get("controlled", True)
    if not isinstance(controlled, bool):
        raise rd.fail(where, f"{key}: controlled must be true or false, got {controlled!r}")
    return name, controlled


def load_config(path: str | Path) -> Config:
    """Read and validate the airframe file at ``path`` (UTF-8 TOML); ``ConfigError`` if it is
    missing, unreadable, not TOML or invalid."""
    p = Path(path)
    try:
        with p.open("rb") as f:
            raw = f.read(MAX_FILE_BYTES + 1)  # /dev/zero never ends
    except OSError as e:
        raise ConfigError(f"{p}: cannot read: {e.strerror}") from None
    if len(raw) > MAX_FILE_BYTES:
        raise ConfigError(f"{p}: larger than {MAX_FILE_BYTES} bytes: not an airframe file")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ConfigError(
            f"{p}: not UTF-8 text (byte {e.start}: 0x{raw[e.start]:02x}); TOML is UTF-8"
        ) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{p}: not valid TOML: {_one_line(e)}") from None
    except RecursionError:  # tomllib recurses once per nesting level
        raise ConfigError(f"{p}: not valid TOML: nested too deeply") from None
    return parse_config(data, str(p))


def _one_line(e: Exception) -> str:
    """The message of ``e`` on one line (a message may quote the input's newlines)."""
    return " ".join(str(e).split())


def default_airframes_text() -> str:
    """The packaged default airframe file's text (airframes and [alerting], no [vehicles])."""
    return resources.files(__package__).joinpath(DEFAULT_FILE).read_text(encoding="utf-8")


def vehicles_table(vehicles: Mapping[int, str]) -> str:
    """A ``[vehicles]`` table mapping MAVLink system ids to airframe names, as TOML text."""
    lines = "\n".join(f'{sysid} = "{name}"' for sysid, name in sorted(vehicles.items()))
    return f"[vehicles]\n{lines}\n"


def default_file_text(vehicles: Mapping[int, str]) -> str:
    """A complete airframe file: the packaged defaults with ``vehicles`` (system id → name)."""
    return f"{default_airframes_text()}\n{vehicles_table(vehicles)}"


def default_config(vehicles: Mapping[int, str], source: str = "default airframes") -> Config:
    """The packaged defaults with ``vehicles`` (system id → airframe name), validated;
    ``source`` names it in error messages."""
    return parse_config(tomllib.loads(default_file_text(vehicles)), source)
