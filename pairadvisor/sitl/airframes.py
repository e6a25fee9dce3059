"""The airframe file for SITL vehicles, written from the autopilots' own parameters.

A fixed wing's bank limit is ArduPlane's ``ROLL_LIMIT_DEG`` and its cruise speed
``AIRSPEED_CRUISE``; its roll-in is ``ROLL_RATE_DPS`` with the alerting ``latency_s`` of
``LATENCY_S``, fitted to ArduPlane SITL (90700977c5, plane model, default tuning): a −65°
command showed the first 2° after 0.17 s, 90 % after 0.85 s, the full bank after 0.98 s, a
4.7° overshoot and a 91.5°/s peak rate — a 0.2 s delay then 90°/s reaches 90 % at 0.85 s and
the full bank at 0.92 s. A multirotor's path turns no faster than ArduCopter's yaw-rate
limit (``ATC_RATE_Y_MAX``, deg/s; 0 means none) nor than its horizontal acceleration allows
(``WPNAV_ACCEL``, cm/s², over its speed ``WPNAV_SPEED``, cm/s: a/V rad/s); its yaw
acceleration is ``ATC_ACCEL_Y_MAX`` (cdeg/s²). Alerting is the packaged default's but for
the latency.
"""

from __future__ import annotations

import math

from advisor.formats.airframe_file import default_airframes_text

PLANE_PARAMS = ("ROLL_LIMIT_DEG", "AIRSPEED_CRUISE")
COPTER_PARAMS = ("ATC_RATE_Y_MAX", "ATC_ACCEL_Y_MAX", "WPNAV_ACCEL", "WPNAV_SPEED")
ROLL_RATE_DPS = 90.0
LATENCY_S = 0.2


def plane_table(name: str, p: dict[str, float]) -> str:
    """The TOML table of fixed wing ``name`` from its parameters ``p`` (``PLANE_PARAMS``)."""
    return (
        f'[airframes.{name}]\nkind = "fixed_wing"\n'
        f"max_bank_deg = {p['ROLL_LIMIT_DEG']:.6g}\nroll_rate_dps = {ROLL_RATE_DPS:g}\n"
        f'command = "bank"\ncruise_speed_mps = {p["AIRSPEED_CRUISE"]:.6g}\n'
    )


def copter_turn_rate_dps(p: dict[str, float]) -> float:
    """The fastest path turn (deg/s) of a copter with parameters ``p`` at ``WPNAV_SPEED``."""
    speed = p["WPNAV_SPEED"] / 100.0
    by_accel = math.degrees(p["WPNAV_ACCEL"] / 100.0 / speed)
    yaw = p["ATC_RATE_Y_MAX"]
    return by_accel if yaw <= 0 else min(yaw, by_accel)


def copter_table(name: str, p: dict[str, float]) -> str:
    """The TOML table of multirotor ``name`` from its parameters ``p`` (``COPTER_PARAMS``)."""
    return (
        f'[airframes.{name}]\nkind = "multirotor"\n'
        f"max_yaw_rate_dps = {copter_turn_rate_dps(p):.6g}\n"
        f"yaw_accel_dps2 = {p['ATC_ACCEL_Y_MAX'] / 100.0:.6g}\n"
        f"max_accel_mps2 = {p['WPNAV_ACCEL'] / 100.0:.6g}\n"
        f'command = "yaw_rate"\ncruise_speed_mps = {p["WPNAV_SPEED"] / 100.0:.6g}\n'
    )


def alerting_table() -> str:
    """The packaged default [alerting] table with ``latency_s`` = ``LATENCY_S``."""
    text = default_airframes_text()
    table = text[text.index("[alerting]") :]
    out = []
    for line in table.splitlines():
        if line.startswith("latency_s"):
            line = f"latency_s = {LATENCY_S:g}             # fitted to ArduPlane SITL's roll-in"
        out.append(line)
    return "\n".join(out) + "\n"


def airframe_file(vehicles: dict[int, tuple[str, dict[str, float]]]) -> str:
    """The whole airframe file for ``vehicles``: sysid → (kind "plane"/"copter", params)."""
    parts = ["# Written by pairadvisor demo --sitl from the vehicles' own parameters.\n"]
    names = {}
    for sysid, (kind, params) in sorted(vehicles.items()):
        name = f"sitl_{kind}_{sysid}"
        names[sysid] = name
        parts.append(plane_table(name, params) if kind == "plane" else copter_table(name, params))
    parts.append("[vehicles]\n" + "".join(f'{s} = "{n}"\n' for s, n in names.items()))
    parts.append(alerting_table())
    return "\n".join(parts)
