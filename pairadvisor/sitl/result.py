"""What ``demo --sitl`` returns: the advisor's own summary (``pairadvisor run --json``) and
SITL's truth about the same encounter, with times in seconds from the arming (t = 0)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from advisor.physical.geodesy import TangentPlane
from link.modes import mode_name

from . import truth
from .scenarios import HOME_LAT_DEG, HOME_LON_DEG, SitlScenario

_KIND = {"plane": "fixed_wing", "copter": "multirotor"}
RELEASE_HOLD_S = 3.0  # the packaged alerting's release_hold_s: the window's tail


def _rel(t: float | None, t0: float) -> float | None:
    return None if t is None else t - t0


@dataclass
class SitlResult:
    """One SITL encounter. The advisor's side as in ``demo``: ``strategy``, ``tie_break``,
    ``unresolved_miss_m``/``predicted_miss_m``/``ideal_miss_m`` (m, at the engagement),
    ``engage_time_s``/``release_time_s`` (s from the arming), ``switches``,
    ``stale_commands``, ``commands_sent``, ``cycle_ms_p50``/``p99``, ``states``, ``errors``,
    ``refusals`` (the cycles without advice by reason, times from the arming).
    SITL's truth: ``achieved_miss_m`` (m, closest approach of SIMSTATE positions from the
    engagement to ``RELEASE_HOLD_S`` after the release), ``min_separation_m`` and
    ``time_of_min_s`` over the whole flight, and ``sitl``: per vehicle its kind, ArduPilot
    version, the parameters read, its modes in order (name, s), the commands' tracking
    (fixed wing: roll; multirotor: path turn rate), plus the isolation used. ``advisor``: the
    whole ``run --json`` summary."""

    scenario: str
    strategy: str | None
    tie_break: bool | None
    unresolved_miss_m: float | None
    predicted_miss_m: float | None
    ideal_miss_m: float | None
    achieved_miss_m: float | None
    min_separation_m: float | None
    time_of_min_s: float | None
    engage_time_s: float | None
    release_time_s: float | None
    switches: int
    stale_commands: int
    commands_sent: int
    cycle_ms_p50: float
    cycle_ms_p99: float
    states: list[str]
    recording: str | None
    errors: list[str]
    refusals: dict = field(default_factory=dict)
    sitl: dict = field(default_factory=dict)
    advisor: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """The JSON ``demo --sitl --json`` prints."""
        return dict(self.__dict__)

    @classmethod
    def measure(cls, scen: SitlScenario, summary: dict, links, commands, t0: float, how: str):
        """Build the result of scenario ``scen`` from the advisor's ``summary`` (run JSON),
        the setup ``links`` (what each vehicle showed), the advisor's ``commands`` (sysid →
        [(host s, value)]), the arming's host time ``t0`` and the isolation ``how``."""
        origin = TangentPlane(math.radians(HOME_LAT_DEG), math.radians(HOME_LON_DEG), 0.0)
        a, b = (truth.local_track(ln.seen.truth, origin) for ln in links)
        engage, release = summary.get("engage_time_s"), summary.get("release_time_s")
        held = None
        if engage is not None:
            end = math.inf if release is None else release + RELEASE_HOLD_S
            held = truth.closest(a, b, engage, end)
        whole = truth.closest(a, b, t0)
        vehicles = {}
        for ln, v in zip(links, scen.vehicles, strict=True):
            vehicles[str(v.sysid)] = _vehicle(ln, v.kind, commands.get(v.sysid, []), t0)
        return cls(
            scenario=scen.name,
            strategy=summary.get("strategy"),
            tie_break=summary.get("tie_break"),
            unresolved_miss_m=summary.get("unresolved_miss_m"),
            predicted_miss_m=summary.get("predicted_miss_m"),
            ideal_miss_m=summary.get("ideal_miss_m"),
            achieved_miss_m=None if held is None else held.miss_m,
            min_separation_m=None if whole is None else whole.miss_m,
            time_of_min_s=None if whole is None else whole.time_s - t0,
            engage_time_s=_rel(engage, t0),
            release_time_s=_rel(release, t0),
            switches=summary.get("switches", 0),
            stale_commands=summary.get("stale_commands", 0),
            commands_sent=summary.get("commands_sent", 0),
            cycle_ms_p50=summary.get("cycle_ms_p50", math.nan),
            cycle_ms_p99=summary.get("cycle_ms_p99", math.nan),
            states=summary.get("states", []),
            recording=summary.get("recording"),
            errors=summary.get("errors", []),
            refusals=_refusals_since(summary.get("refusals", {}), t0),
            sitl={"isolation": how, "vehicles": vehicles},
            advisor=summary,
        )


def _refusals_since(refusals: dict, t0: float) -> dict:
    """The advisor's refusals by reason with their first/last times from the arming (s)."""
    out = {}
    for key, why in refusals.items():
        why = dict(why)
        for k in ("first_s", "last_s"):
            if isinstance(why.get(k), float):
                why[k] = why[k] - t0
        out[key] = why
    return out


def _vehicle(ln, kind: str, commands: list[tuple[float, float]], t0: float) -> dict:
    """One vehicle's part of ``sitl``: kind, version, modes, commands and their tracking."""
    seen = ln.seen
    modes = [(mode_name(_KIND[kind], m), round(t - t0, 2)) for t, m in seen.modes]
    out = {
        "kind": kind,
        "version": seen.version,
        "params": dict(ln.params),
        "modes": modes,
        "commands": len(commands),
        "first_command_s": _rel(commands[0][0], t0) if commands else None,
        "truth_samples": len(seen.truth),
    }
    if kind == "plane":
        tr = truth.roll_tracking(commands, seen.roll)
        out["roll_tracking"] = None if tr is None else tr.to_dict()
    elif commands:
        t_first, t_last = commands[0][0], commands[-1][0]
        flown = truth.course_rate(seen.velocity, t_first + 1.5, t_last)
        out["turn_tracking"] = {
            "commanded_dps": math.degrees(commands[0][1]),
            "flown_course_rate_dps": None if flown is None else math.degrees(flown),
        }
    return out
