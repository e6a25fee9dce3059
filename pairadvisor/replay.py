"""Post-flight review: rerun the advisor offline over a telemetry log, write the recording.

The log is a standard tlog ([uint64 big-endian unix µs][MAVLink packet]...), as MAVProxy,
Mission Planner, QGroundControl and this project write it. The two vehicles are the systems
whose HEARTBEAT names a real autopilot (or the ``[vehicles]`` of ``--airframes``). Without an
airframe file, fixed wings get the example trainer's limits and multirotors the quad's.

Cycles run at telemetry time: at every lockstep tick (TIMESYNC request from a vehicle) when
the log has them — then the advisories are those of the live run, cycle for cycle — and
otherwise every 0.1 s of log time. What the live advisor sent (its commands and STATUSTEXT,
system 250) is read too, and summarised next to what the replay says it would have sent.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TextIO

from advisor.formats.airframe_file import default_config
from advisor.physical.advisory import Advisor, Advisory
from advisor.physical.airframes import Config
from link.logread import COMMAND_KINDS, TlogMessages, statustext, vehicles_in
from link.pair import OWN_SYSID
from link.telemetry import LinkVehicle, decode, tick_ns, vehicle_state

from .recorder import LinkStats, Recorder
from .results import ReplayResult
from .runs import RunError

CYCLE_S = 0.1


def _vehicles_in(path: Path) -> dict[int, str]:
    """System ids whose HEARTBEAT names an autopilot, with their airframe kind (first pass)."""
    return vehicles_in(path, exclude={OWN_SYSID})


def _default_config(found: dict[int, str]) -> Config:
    """The packaged default airframes: fixed wings fly as "trainer", multirotors as "quad"."""
    vehicles = {k: ("trainer" if kind == "fixed_wing" else "quad") for k, kind in found.items()}
    return default_config(vehicles, "default airframes (no --airframes given)")


def replay(
    path: str | Path, *, config: Config | None, out: str | Path, progress: TextIO | None = None
) -> ReplayResult:
    path = Path(path)
    if not path.exists():
        raise RunError(f"{path}: no such file")
    found = _vehicles_in(path)
    if config is None:
        if len(found) < 2:
            raise RunError(f"{path}: found {len(found)} vehicle(s) in the log, need two")
        config = _default_config(found)
    sysids = sorted(config.vehicles)
    if len(sysids) != 2:
        raise RunError(f"the airframe file must map exactly two system ids, has {sysids}")
    vehicles = {s: LinkVehicle(s) for s in sysids}
    advisor = Advisor(config)
    recorder = Recorder(out, recording_name=f"replay of {path.name}")
    log = TlogMessages(path)
    al = config.alerting
    advisories: list[Advisory] = []
    live = {"commands": 0, "statustext": [], "first_command_s": None}
    ticked = False
    last_ts1 = None
    updated = False
    next_cycle = None
    cycle = 0
    n = 0
    now = math.nan
    foreign = 0

    def run_cycle(t: float) -> None:
        nonlocal cycle, updated
        states = [vehicle_state(vehicles[s]) for s in sysids]
        if any(s is None for s in states):
            return
        adv = advisor.update(states, t)
        updated = True
        advisories.append(adv)
        stats = LinkStats({k: v.rate_hz(t) for k, v in vehicles.items()}, 0, foreign)
        recorder.cycle(t, cycle, adv, states, al.required_miss_m, al.latency_s, stats)
        cycle += 1

    try:
        for entry in log:
            n += 1
            if progress is not None and n % 20000 == 0:
                done = log.fraction
                progress.write(f"\rreplay [{'#' * int(30 * done):<30}] {100 * done:5.1f} %")
                progress.flush()
            src, kind, msg, stamp = entry.sysid, entry.kind, entry.msg, entry.time_s
            if src == OWN_SYSID:  # what the live advisor sent
                if kind in COMMAND_KINDS:
                    live["commands"] += 1
                    if live["first_command_s"] is None:
                        live["first_command_s"] = stamp
                elif kind == "STATUSTEXT":
                    live["statustext"].append(statustext(msg))
                continue
            v = vehicles.get(src)
            if v is None:
                foreign += 1
                continue
            ts1 = tick_ns(msg)
            if ts1 is not None:
                ticked = True
                t = ts1 * 1e-9
                if not updated or ts1 != last_ts1:
                    now = t
                    run_cycle(t)
                last_ts1 = ts1
                continue
            clock = now if ticked else stamp
            if not math.isfinite(clock):
                clock = stamp
            decode(v, msg, clock)
            if not ticked:
                if next_cycle is None:
                    next_cycle = stamp
                while stamp >= next_cycle:
                    run_cycle(next_cycle)
                    next_cycle += CYCLE_S
    finally:
        recorder.close()
        if progress is not None:
            progress.write(f"\rreplay [{'#' * 30}] 100.0 %\n")
    n = log.counts.packets  # every packet framed in the log, decodable or not
    engaged = [a for a in advisories if "engage" in a.events]
    first = engaged[0] if engaged else None
    sent = sum(len(a.commands) for a in advisories)
    return ReplayResult(
        log=str(path),
        vehicles=sysids,
        clock="lockstep ticks" if ticked else f"every {CYCLE_S:g} s of log time",
        cycles=cycle,
        messages=n,
        states=_state_sequence(advisories),
        strategy=None if first is None else first.strategy.value,
        tie_break=None if first is None else first.tie_break,
        engage_time_s=None if first is None else first.time_s,
        predicted_miss_m=None if first is None else first.predicted_miss_m,
        ideal_miss_m=None if first is None else first.ideal_miss_m,
        commands=sent,
        live=live,
        recording=str(out),
    )


def _state_sequence(advisories: list[Advisory]) -> list[str]:
    out: list[str] = []
    for a in advisories:
        if not out or out[-1] != a.state.value:
            out.append(a.state.value)
    return out
