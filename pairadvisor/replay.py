"""Post-flight review: rerun the advisor offline over a telemetry log, write the recording.

The log is a standard tlog ([uint64 big-endian unix µs][MAVLink packet]...), as MAVProxy,
Mission Planner, QGroundControl and this project write it. The vehicles are the systems whose
HEARTBEAT names a real autopilot (or the ``[vehicles]`` of ``--airframes``); ``sysids``
chooses a pair, otherwise every pair is examined (one ``Advisor`` each, ``replay_pairs``) and
the summary says which pair it resolves and why. Without an airframe file, fixed wings get the
example trainer's limits and multirotors the quad's.

The clock. A lockstep run of this project is recognised by its marker only: the advisor
(system 250) sends NAMED_VALUE_INT ``PA_LOCK`` = 1 at its first tick (``link.announce``,
``link.logread.survey``). Then cycles run at the ticks, the states are timed as the live link
timed them, and the advisories are those of the live run, cycle for cycle. Any other log —
ArduPilot sends TIMESYNC requests too, every ~10 s; and a log with TIMESYNC answers whose
``tc1`` equals ``ts1`` but no marker, which older runs of the project were told by, is not
taken for lockstep either (that rule is dropped) — cycles every 0.1 s of the log's own
receipt clock, from its first record (a silence over ``SILENCE_S`` skipped), and each state
is timed by its receipt in the log: vehicle clocks (SYSTEM_TIME, time_boot_ms) that lag or
lead the receive clock never make a state stale, and no age is negative (a cycle only sees
what was received before it). How far each vehicle's SYSTEM_TIME is from the receive clock
is measured and reported.
A GLOBAL_POSITION_INT at exactly (0, 0) is ArduPilot's "no fix yet" and not a position.

What the live advisor sent (its commands and STATUSTEXT, system 250) is read too, and
summarised next to what the replay says it would have sent.
"""

from __future__ import annotations

import dataclasses
import math
import os
import statistics
from collections.abc import Sequence
from itertools import combinations
from pathlib import Path
from typing import TextIO

from advisor.formats.airframe_file import default_config
from advisor.physical.airframes import Config
from link.logread import (
    COMMAND_KINDS,
    LogSurvey,
    TlogMessages,
    in_time_order,
    statustext,
    survey,
)
from link.pair import OWN_SYSID
from link.telemetry import LinkVehicle, decode, tick_ns, vehicle_state

from .recorder import LinkStats, Recorder
from .replay_pairs import PairRun, resolved_pair
from .replay_summary import summarise
from .results import ReplayResult
from .runs import RunError

CYCLE_S = 0.1
#: A silence in a log longer than this (s) is skipped, not cycled through (the cycles resume
#: at the next record): records stamped before a clock existed (0, in 1970) never make a
#: replay cycle for decades of log time.
SILENCE_S = 60.0
#: A SYSTEM_TIME within this of the receive clock (s) is said to agree with it.
CLOCK_AGREES_S = 0.25


def _default_config(found: dict[int, str]) -> Config:
    """The packaged default airframes: fixed wings fly as "trainer", multirotors as "quad"."""
    vehicles = {k: ("trainer" if kind == "fixed_wing" else "quad") for k, kind in found.items()}
    return default_config(vehicles, "default airframes (no --airframes given)")


def _pairs(
    path: Path, found: dict[int, str], config: Config | None, sysids: Sequence[int] | None
) -> tuple[Config, list[tuple[int, int]]]:
    """The configuration and the pairs to examine; ``RunError`` when there is no pair."""
    if config is None:
        if len(found) < 2:
            raise RunError(f"{path}: found {len(found)} vehicle(s) in the log, need two")
        config = _default_config(found)
    known = sorted(config.vehicles)
    if sysids is not None:
        a, b = sysids
        for s in (a, b):
            if s not in config.vehicles:
                raise RunError(f"--sysids: system id {s} is not a vehicle here (known: {known})")
        if a == b:
            raise RunError(f"--sysids: the two system ids are the same ({a})")
        return config, [(min(a, b), max(a, b))]
    if len(known) < 2:
        raise RunError(f"the airframe file must map at least two system ids, has {known}")
    return config, list(combinations(known, 2))


def _merged_survey(paths: list[Path]) -> LogSurvey:
    """The first pass over each log, merged: every vehicle, the widest span, the markers."""
    parts = [survey(p, own_sysid=OWN_SYSID) for p in paths]
    vehicles: dict[int, str] = {}
    for f in parts:
        for k, kind in f.vehicles.items():
            vehicles.setdefault(k, kind)
    starts = [f.start_s for f in parts if f.start_s is not None]
    ends = [f.end_s for f in parts if f.end_s is not None]
    return LogSurvey(
        vehicles,
        min(starts) if starts else None,
        max(ends) if ends else None,
        sum(f.lockstep_markers for f in parts) if len(parts) == 1 else 0,
        sum(f.requests for f in parts),
    )


def _entries(paths: list[Path], lockstep: bool):
    """The entries to feed, their number (None: unknown) and a function giving the packets
    framed so far and the fraction read: a lockstep log in file order (as the live advisor
    read it), otherwise every log's records merged in time order (MAVProxy writes them out of
    order, and one log per vehicle is merged by time)."""
    if lockstep:
        log = TlogMessages(paths[0])
        return iter(log), None, lambda: (log.counts.packets, log.fraction)
    merged, packets = [], 0
    for p in paths:
        ordered, counts = in_time_order(p)
        merged.extend(ordered)
        packets += counts.packets
    merged.sort(key=lambda e: e.time_s)
    return iter(merged), len(merged), lambda: (packets, None)


def replay(
    path: str | Path | Sequence[str | Path],
    *,
    config: Config | None,
    out: str | Path,
    progress: TextIO | None = None,
    sysids: Sequence[int] | None = None,
) -> ReplayResult:
    """Rerun the advisor over the tlog at ``path`` and write its recording to ``out`` (.rrd).

    ``path`` may also be several tlogs (e.g. one per vehicle, as two ``sim_vehicle.py``
    instances write), merged by time. ``config`` is the airframe file's content (None: the
    packaged defaults by vehicle kind); ``progress`` (e.g. stderr) gets a progress bar;
    ``sysids`` (two system ids) chooses the pair, otherwise every pair of vehicles is
    examined. Raises ``RunError`` for a missing file, logs or an airframe file with fewer than
    two vehicles, or ``sysids`` naming no vehicle."""
    paths = [Path(path)] if isinstance(path, str | Path) else [Path(p) for p in path]
    for p in paths:
        if not p.exists():
            raise RunError(f"{p}: no such file")
        if not p.is_file():
            raise RunError(f"{p}: not a file (a tlog is a file)")
        try:
            with p.open("rb"):
                pass
        except OSError as e:
            raise RunError(f"{p}: cannot read: {e.strerror}") from None
    name = ", ".join(str(p) for p in paths)
    found = _merged_survey(paths)
    config, pairs = _pairs(Path(name), found.vehicles, config, sysids)
    run = _Replay(config, pairs, found)
    entries, size, read = _entries(paths, run.lockstep)
    try:
        for n, entry in enumerate(entries, start=1):
            if progress is not None and n % 20000 == 0:
                done = read()[1] if size is None else n / size
                progress.write(f"\rreplay [{'#' * int(30 * done):<30}] {100 * done:5.1f} %")
                progress.flush()
            run.feed(entry)
    finally:
        if progress is not None:
            progress.write(f"\rreplay [{'#' * 30}] 100.0 %\n")
    chosen, why = resolved_pair(run.runs, sysids is not None, found.start_s or 0.0)
    names = " + ".join(p.name for p in paths)
    _record_whole(chosen, config, Path(out), f"replay of {names}")
    # every packet framed in the logs, decodable or not
    return summarise(run, chosen, why, name, out, messages=read()[0])


def _record_whole(chosen: PairRun, config: Config, out: Path, name: str) -> None:
    """The recording of ``chosen`` written to ``out`` whole or not at all: to a hidden
    ``.NAME.part`` beside it, renamed when complete, deleted on any failure (a full disk
    left a valid-looking 1 MB recording and a RuntimeError traceback); ``name`` is the
    recording's name. Raises ``RunError`` (one line) when it cannot be written."""
    part = out.with_name(f".{out.name}.part")
    try:
        _record(chosen, config, Recorder(part, recording_name=name))
        os.replace(part, out)
    except (OSError, RuntimeError) as e:  # rerun's file writer fails with RuntimeError
        part.unlink(missing_ok=True)
        why = " ".join(str(e).split())
        raise RunError(f"{out}: cannot write the recording: {why}") from None
    except BaseException:
        part.unlink(missing_ok=True)
        raise


def _record(chosen: PairRun, config: Config, recorder: Recorder) -> None:
    """The recording of the resolved pair, cycle for cycle."""
    al = config.alerting
    try:
        for i, c in enumerate(chosen.cycles):
            recorder.cycle(c.t, i, c.advisory, c.states, al.required_miss_m, al.latency_s, c.link)
    finally:
        recorder.close()


class _Replay:
    """The replay's state between log entries: the vehicles as the link would decode them, one
    advisor per pair, the clock (lockstep ticks or log time) and what the live advisor sent.

    :param config: the airframes and alerting settings.
    :param pairs: the pairs of system ids to examine.
    :param found: the log's first pass (its start and its lockstep marker).
    """

    def __init__(self, config: Config, pairs: list[tuple[int, int]], found: LogSurvey):
        self.config, self.found = config, found
        self.runs = [PairRun(p, config) for p in pairs]
        sysids = sorted({s for p in pairs for s in p})
        self.vehicles = {s: LinkVehicle(s) for s in sysids}
        self.receipt: dict[int, float] = {}  # log time of each vehicle's latest position
        self.clock_offsets: dict[int, list[float]] = {s: [] for s in sysids}
        self.live = {"commands": 0, "statustext": [], "first_command_s": None}
        self.lockstep = found.lockstep_markers > 0
        self.last_ts1: int | None = None
        self.updated = False
        self.next_cycle = found.start_s
        self.cycles = 0
        self.now = math.nan
        self.foreign = 0
        self.no_fix = 0
        self.silences = 0

    def feed(self, entry) -> None:
        """One decoded log entry (``link.logread.LogEntry``)."""
        if not self.lockstep and self.next_cycle is not None:
            if entry.time_s - self.next_cycle > SILENCE_S:
                self.silences += 1
                self.next_cycle = entry.time_s
            while entry.time_s >= self.next_cycle:  # before this entry is known
                self._cycle(self.next_cycle, self.next_cycle)
                self.next_cycle += CYCLE_S
        if entry.sysid == OWN_SYSID:
            self._live(entry)
            return
        v = self.vehicles.get(entry.sysid)
        if v is None:
            self.foreign += 1
            return
        msg = entry.msg
        if self.lockstep and (ts1 := tick_ns(msg)) is not None:
            self._tick(ts1, entry.time_s)
            return
        if entry.kind == "GLOBAL_POSITION_INT":
            if msg.lat == 0 and msg.lon == 0:
                self.no_fix += 1
                return
            self.receipt[entry.sysid] = entry.time_s
        elif entry.kind == "SYSTEM_TIME" and msg.time_unix_usec > 0:
            self.clock_offsets[entry.sysid].append(msg.time_unix_usec * 1e-6 - entry.time_s)
        clock = self.now if self.lockstep else entry.time_s
        decode(v, msg, clock if math.isfinite(clock) else entry.time_s)

    def _live(self, entry) -> None:
        """What the live advisor (system 250) sent: its commands and STATUSTEXT."""
        if entry.kind in COMMAND_KINDS:
            self.live["commands"] += 1
            if self.live["first_command_s"] is None:
                self.live["first_command_s"] = entry.time_s
        elif entry.kind == "STATUSTEXT":
            self.live["statustext"].append(statustext(entry.msg))

    def _tick(self, ts1: int, log_t: float) -> None:
        """A lockstep tick (simulator time in ns) received at ``log_t``: the live advisor
        cycled here."""
        if not self.updated or ts1 != self.last_ts1:
            self.now = ts1 * 1e-9
            self._cycle(self.now, log_t)
        self.last_ts1 = ts1

    def _state(self, sysid: int, t: float):
        """The vehicle's state at cycle time ``t``: in lockstep as the live link timed it,
        otherwise timed by its receipt in the log (never after ``t``)."""
        st = vehicle_state(self.vehicles[sysid])
        if st is None or self.lockstep:
            return st
        return dataclasses.replace(st, time_s=min(self.receipt[sysid], t))

    def _cycle(self, t: float, log_t: float) -> None:
        states = {s: self._state(s, t) for s in self.vehicles}
        if self.lockstep and any(st is None for st in states.values()):
            return  # as live: no cycle until both are known
        self.cycles += 1
        for r in self.runs:
            stats = LinkStats({k: self.vehicles[k].rate_hz(t) for k in r.sysids}, 0, self.foreign)
            r.step(t, log_t, states, stats)
            self.updated = self.updated or bool(r.cycles)

    def clock_note(self) -> str:
        """How the states were timed, and each vehicle's SYSTEM_TIME against the log."""
        if self.lockstep:
            return "lockstep ticks (the advisor's lockstep marker PA_LOCK is in the log)"
        parts = []
        for s, offs in self.clock_offsets.items():
            if not offs:
                parts.append(f"vehicle {s} sent no SYSTEM_TIME with a unix time")
                continue
            off = statistics.median(offs)
            way = "ahead of" if off > 0 else "behind"
            agrees = "agrees" if abs(off) <= CLOCK_AGREES_S else "disagrees"
            parts.append(f"vehicle {s}'s SYSTEM_TIME is {abs(off):.2f} s {way} it ({agrees})")
        if self.silences:
            parts.append(f"{self.silences} silence(s) over {SILENCE_S:g} s skipped")
        return "states timed by their receipt in the log; " + "; ".join(parts)
