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
    """Rerun the advisor over the tlog at ``path`` and write its recording to ``out`` (.rrd).

    ``config`` is the airframe file's content (None: the packaged defaults by vehicle kind);
    ``progress`` (e.g. stderr) gets a progress bar. Raises ``RunError`` for a missing file, a
    log with fewer than two vehicles, or an airframe file that does not map exactly two."""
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
    log = TlogMessages(path)
    run = _Replay(config, sysids, Recorder(out, recording_name=f"replay of {path.name}"))
    try:
        for n, entry in enumerate(log, start=1):
            if progress is not None and n % 20000 == 0:
                done = log.fraction
                progress.write(f"\rreplay [{'#' * int(30 * done):<30}] {100 * done:5.1f} %")
                progress.flush()
            run.feed(entry)
    finally:
        run.recorder.close()
        if progress is not None:
            progress.write(f"\rreplay [{'#' * 30}] 100.0 %\n")
    # every packet framed in the log, decodable or not
    return run.result(path, out, messages=log.counts.packets)


class _Replay:
    """The replay's state between log entries: the vehicles as the link would decode them, the
    advisor, the clock (lockstep ticks or log time) and what the live advisor sent."""

    def __init__(self, config: Config, sysids: list[int], recorder: Recorder):
        self.config, self.sysids, self.recorder = config, sysids, recorder
        self.vehicles = {s: LinkVehicle(s) for s in sysids}
        self.advisor = Advisor(config)
        self.advisories: list[Advisory] = []
        self.live = {"commands": 0, "statustext": [], "first_command_s": None}
        self.ticked = False  # the log carries lockstep ticks: cycle at them
        self.last_ts1: int | None = None
        self.updated = False
        self.next_cycle: float | None = None
        self.cycles = 0
        self.now = math.nan
        self.foreign = 0

    def feed(self, entry) -> None:
        """One decoded log entry (``link.logread.LogEntry``)."""
        if entry.sysid == OWN_SYSID:
            self._live(entry)
            return
        v = self.vehicles.get(entry.sysid)
        if v is None:
            self.foreign += 1
            return
        ts1 = tick_ns(entry.msg)
        if ts1 is not None:
            self._tick(ts1)
            return
        clock = self.now if self.ticked else entry.time_s
        decode(v, entry.msg, clock if math.isfinite(clock) else entry.time_s)
        if not self.ticked:
            if self.next_cycle is None:
                self.next_cycle = entry.time_s
            while entry.time_s >= self.next_cycle:
                self._cycle(self.next_cycle)
                self.next_cycle += CYCLE_S

    def _live(self, entry) -> None:
        """What the live advisor (system 250) sent: its commands and STATUSTEXT."""
        if entry.kind in COMMAND_KINDS:
            self.live["commands"] += 1
            if self.live["first_command_s"] is None:
                self.live["first_command_s"] = entry.time_s
        elif entry.kind == "STATUSTEXT":
            self.live["statustext"].append(statustext(entry.msg))

    def _tick(self, ts1: int) -> None:
        """A lockstep tick (simulator time in ns): the live advisor cycled here."""
        self.ticked = True
        if not self.updated or ts1 != self.last_ts1:
            self.now = ts1 * 1e-9
            self._cycle(self.now)
        self.last_ts1 = ts1

    def _cycle(self, t: float) -> None:
        states = [vehicle_state(self.vehicles[s]) for s in self.sysids]
        if any(s is None for s in states):
            return
        adv = self.advisor.update(states, t)
        self.updated = True
        self.advisories.append(adv)
        stats = LinkStats({k: v.rate_hz(t) for k, v in self.vehicles.items()}, 0, self.foreign)
        al = self.config.alerting
        self.recorder.cycle(t, self.cycles, adv, states, al.required_miss_m, al.latency_s, stats)
        self.cycles += 1

    def result(self, path: Path, out: str | Path, *, messages: int) -> ReplayResult:
        """The summary of the replay of ``path`` recorded to ``out``, ``messages`` framed."""
        engaged = [a for a in self.advisories if "engage" in a.events]
        first = engaged[0] if engaged else None
        return ReplayResult(
            log=str(path),
            vehicles=self.sysids,
            clock="lockstep ticks" if self.ticked else f"every {CYCLE_S:g} s of log time",
            cycles=self.cycles,
            messages=messages,
            states=_state_sequence(self.advisories),
            strategy=None if first is None else first.strategy.value,
            tie_break=None if first is None else first.tie_break,
            engage_time_s=None if first is None else first.time_s,
            predicted_miss_m=None if first is None else first.predicted_miss_m,
            ideal_miss_m=None if first is None else first.ideal_miss_m,
            commands=sum(len(a.commands) for a in self.advisories),
            live=self.live,
            recording=str(out),
        )


def _state_sequence(advisories: list[Advisory]) -> list[str]:
    """The distinct alerting states in the order they came."""
    out: list[str] = []
    for a in advisories:
        if not out or out[-1] != a.state.value:
            out.append(a.state.value)
    return out
