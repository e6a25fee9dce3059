"""The advisory loop: the link's states into the advisor, its advisory out to both vehicles.

Real time: a cycle every 1/``cycle_hz`` s of wall clock, the advisor's clock being the wall
(telemetry timestamps are mapped onto it by the link). Lockstep (``fast``): a cycle per tick
of the simulator's clock, answered once the cycle's commands are out, so the run is
deterministic and the advisor's clock is telemetry time only.

Per cycle: the advisory; on ``engage`` both vehicles to GUIDED (their previous modes noted),
COLLISION and STATUSTEXT; while in ``resolution`` the commands, which exist only when the
states are fresh (the advisor's rule, checked again here); on ``switch`` a STATUSTEXT; on
``release`` the recovery action (previous mode, AUTO, or stay). COLLISION goes out on each
change into or within a conflict (traffic LOW, resolution HIGH) and once with threat NONE
when the conflict ends, however it ends. A conflict the advisor refuses to advise on (speed
ratio out of range, too slow, bad or stale data) is said in a WARNING STATUSTEXT once per
onset of its reason (again when the reason changes or was absent ``NO_ADVICE_REPEAT_S``).
Every refused cycle is counted by reason in the summary. The advisor's own HEARTBEAT goes
out every ``HEARTBEAT_S`` of its clock (in lockstep: every 10 ticks, so runs repeat), and a
lockstep run marks itself once at its first tick (``link.announce.lockstep_marker``: how
``replay`` knows it). The recorder is fed data, never asked to decide.
"""

from __future__ import annotations

import dataclasses
import math
import signal
import time
from collections.abc import Callable

from advisor.physical.advisory import Advisory, AlertState
from advisor.physical.airframes import Config
from advisor.physical.fleet import Fleet, FleetAdvisory
from link.announce import Severity, lockstep_marker
from link.pair import PairLink
from link.telemetry import vehicle_report

from .announcements import noncompliance_text, straight_text, switch_text
from .loop_announce import HEARTBEAT_S, NO_ADVICE_REPEAT_S, Announcing
from .loop_modes import ModeControl, caught_signals, stop_signals
from .loop_recording import Recording
from .loop_summary import LoopSummary
from .recorder import RecordingError
from .refusals import CONFLICT

#: Lockstep: how long (wall seconds) to wait for the simulator's first tick at least.
FIRST_TICK_S = 30.0

__all__ = ["FIRST_TICK_S", "HEARTBEAT_S", "NO_ADVICE_REPEAT_S", "AdvisoryLoop", "stop_signals"]


class AdvisoryLoop(Announcing, ModeControl, Recording):
    """The advisor between the vehicles: real time, or in lockstep with a simulator (``fast``).
    Every pair is advised (``advisor.physical.fleet``); with two vehicles, the one pair.

    :param config: airframes, the two vehicles' system ids and the alerting parameters.
    :param endpoints: MAVLink endpoint strings (see ``link.mavlink.parse_endpoint``).
    :param fast: lockstep: a cycle per TIMESYNC tick of the simulator.
    :param cycle_hz: real-time cycle rate, Hz.
    :param stream_hz: telemetry rate to ask first, Hz (lower ones on refusal).
    :param recorder: a ``Recorder`` fed every cycle, or None.
    :param tlog: a binary file for the raw MAVLink traffic, or None.
    :param wall: the wall clock, unix s.
    :param gcs: a ground station's endpoint for the announcements (STATUSTEXT, COLLISION),
        or None.
    """

    def __init__(
        self,
        config: Config,
        endpoints: list[str],
        *,
        fast: bool = False,
        cycle_hz: float = 10.0,
        stream_hz: float = 25.0,
        recorder=None,
        tlog=None,
        wall: Callable[[], float] = time.time,
        gcs: str | None = None,
    ):
        self.config = config
        self.fast = fast
        self.cycle_s = 1.0 / cycle_hz
        self._now = math.nan if fast else wall()
        self.wall = wall
        self.sysids = sorted(config.vehicles)
        self.link = PairLink(
            endpoints, self.sysids, clock=self.clock, stream_hz=stream_hz, tlog=tlog, gcs=gcs
        )
        if fast:
            self.link.hold_log()  # no clock before the simulator's first tick
        self.fleet = Fleet(config)
        self.last_fleet: FleetAdvisory | None = None
        self.recorder = recorder
        self.summary = LoopSummary()
        self.previous_modes: dict[int, int] = {}
        self.switched: dict[int, tuple[int, int]] = {}  # switched to GUIDED: by which pair
        self.switched_at: dict[int, float] = {}  # when (s, the advisor's clock)
        self.refused: dict[int, str | None] = {}  # why a vehicle is not commanded, by id
        self.withheld: dict[int, int] = {}  # commands not sent to it for that reason, by id
        self._last_state: AlertState | None = None  # the fleet's (the most severe pair's)
        self._last_states: dict[tuple[int, int], AlertState] = {}  # by pair
        self._seen_both = False
        self._cycled_tick: int | None = None  # the lockstep tick (ns) last cycled
        self._next_heartbeat = -math.inf  # the advisor's clock, s
        self._no_advice: dict[tuple[int, int], tuple[str, float]] = {}  # said, last seen (s)
        self._marked = False  # the lockstep marker sent
        self._source_ended = False  # the vehicles' source ended (``run``'s stop, ticks stopped)
        self.keep_advisories = False
        self.on_event: Callable[[float, Advisory], None] | None = None  # e.g. a progress printer
        self.on_cycle: Callable[[float], None] | None = None  # each cycle's start: the console
        self.advisories: list[Advisory] = []
        self.recording_error: str | None = None  # why the recorder was dropped mid-run
        self.on_recording_error: Callable[[str], None] | None = None  # e.g. delete its file
        self.on_stop_signal: Callable[[], None] | None = None  # ends a run's own simulator
        self._start_wall = time.monotonic()

    def clock(self) -> float:
        """The advisor's time: the wall, or in lockstep the simulator's latest tick."""
        if self.fast:
            return self._now if math.isfinite(self._now) else 0.0
        return self.wall()

    # --- one cycle ---------------------------------------------------------------------

    def cycle(self, now: float) -> Advisory | None:
        """One advisory cycle at ``now`` (the advisor's clock, s): every pair whose vehicles
        are known; returns the most urgent pair's advisory (None until two are known)."""
        t0 = time.perf_counter()
        states = {s: st for s in self.sysids if (st := self._state(s)) is not None}
        if self.on_cycle is not None:
            self.on_cycle(now)
        self._heartbeat(now, active=len(states) >= 2)
        if len(states) < 2:
            self._record_cycle(t0, "waiting")
            return None
        conduct = {s: self._conduct(s, st.age_s(now)) for s, st in states.items()}
        fleet = self.fleet.update(states, now, conduct)
        adv = fleet.primary
        for sysid in sorted({k for a in fleet.pairs.values() for k in a.stale}):
            self.summary.stale_cycles[sysid] = self.summary.stale_cycles.get(sysid, 0) + 1
        self.summary.note_stale(adv, now, states)
        for p in fleet.order:
            self._pair_cycle(p, fleet.pairs[p], now, {k: states[k] for k in p})
        self._send_commands(fleet, now, states)
        self.last_fleet = fleet
        if self.recorder is not None:
            self._record(now, adv, fleet, states)
        if self.keep_advisories:
            self.advisories.append(adv)
        if adv.state is not self._last_state:
            self.summary.states.append(adv.state.value)
            self._last_state = adv.state
        self._record_cycle(t0, adv.state.value)
        return adv

    def _state(self, sysid: int):
        """Vehicle ``sysid``'s latest state on the advisor's clock. In lockstep the advisor's
        clock is the simulator's tick, and the simulator's SYSTEM_TIME is that same clock: when
        the link has set SYSTEM_TIME aside as lagging its receipts (it cannot tell a slow clock
        from a slow link), the lag is the link's latency, so the state keeps its true age (a
        uniformly 1.2 s late downlink looked fresh, its positions 1.2 s behind)."""
        st = self.link.state(sysid)
        v = self.link.vehicles[sysid]
        err = v.clock_offset_error_s
        if st is None or not self.fast or v.clock_source != "receipt" or not err or err > 0:
            return st
        return dataclasses.replace(st, time_s=st.time_s + err)

    def _pair_cycle(self, pair, adv: Advisory, now: float, by_id) -> None:
        """One pair's advisory carried out: refusals counted, mode changes, announcements."""
        refused = self.summary.refusals.advisory(adv, now)
        self._act(pair, adv, now, by_id)
        self._no_advisory(pair, adv, now, refused, by_id)
        was = self._last_states.get(pair)
        if self.on_event is not None and (adv.events or adv.state is not was):
            self.on_event(now, adv)
        if adv.range_m is not None:
            self.summary.min_believed_range_m = min(self.summary.min_believed_range_m, adv.range_m)
        self._last_states[pair] = adv.state

    def _act(self, pair, adv: Advisory, now: float, by_id) -> None:
        """Carry out one pair's advisory: mode changes and announcements."""
        if "engage" in adv.events:
            self._engage(adv, now, by_id, pair)
            key = f"{pair[0]}-{pair[1]}"
            first = self.summary.pairs.setdefault(
                key,
                {
                    "strategy": adv.label,
                    "engage_time_s": now,
                    "predicted_miss_m": adv.predicted_miss_m,
                    "engagements": 0,
                },
            )
            first["engagements"] += 1
        if "switch" in adv.events:
            self.summary.switches = max(self.summary.switches, adv.switches)
            self.link.announce(switch_text(adv), Severity.WARNING)
        if "straight_flight" in adv.events:
            self.link.announce(straight_text(adv), Severity.WARNING)
        if "non_compliant" in adv.events:
            best = {"one_sided": adv.label, "best_available_m": adv.predicted_miss_m}
            self.summary.noncompliant.extend(v.to_dict() | best for v in adv.noncompliant[-1:])
            self.link.announce(noncompliance_text(adv), Severity.WARNING)
        was = self._last_states.get(pair)
        changed = bool(adv.events) or adv.state is not was
        if (adv.state in CONFLICT and changed) or (was in CONFLICT and adv.state not in CONFLICT):
            self._collision(adv, by_id)  # a new threat level, or the threat cleared
        if "release" in adv.events:
            self._release(adv, now, by_id, pair)

    def _send_commands(self, fleet: FleetAdvisory, now: float, states) -> None:
        """Each vehicle's one command this cycle (from the pair that owns it), never from
        stale data (the advisor's rule, checked again here) nor to a vehicle not to be
        commanded."""
        s = self.summary
        limit = self.config.alerting.max_state_age_s
        for sysid, cmd in sorted(fleet.commands.items()):
            adv = fleet.pairs[fleet.owners[sysid]]
            if adv.state is not AlertState.RESOLUTION or sysid in self.config.uncontrolled:
                continue
            state = states[sysid]
            if state.age_s(now) > limit:  # never from stale data (nor of unknown age)
                s.stale_commands += 1
                continue
            if self._refusal(sysid) is not None:
                self.withheld[sysid] = self.withheld.get(sysid, 0) + 1
                continue
            self.link.send_command(cmd, state, now)
            s.commands_sent += 1

    # --- the run -----------------------------------------------------------------------

    def _lockstep_cycle(self, ticks: list) -> tuple[float, Advisory | None] | None:
        """A cycle at the latest tick's time, the ticks answered after it; None while the
        simulator is held (until both vehicles are known) or the tick repeats one already
        cycled (the simulator resends a tick it waits for: one cycle per instant)."""
        if not self._marked:  # this run is lockstep: the tlog says so (for replay)
            self.link.send_own(lockstep_marker(), gcs=False)
            self._marked = True
        latest = max(t.ts1 for t in ticks)
        if latest == self._cycled_tick:
            for t in ticks:
                self.link.answer_tick(t, self._now)
            return None
        self._now = latest * 1e-9
        now = self._now
        self.link.release_log()
        ticks = ticks + self.link.settle_streams()  # stream rates set at one simulated instant
        # a tick may arrive with the telemetry of its instant still in flight:
        self.link.poll(0.0)
        adv = self.cycle(now)
        if adv is None and self.summary.engagements == 0 and not self._seen_both:
            return None  # hold the simulator until both vehicles are known
        self._seen_both = True
        self._cycled_tick = latest
        for t in ticks:
            self.link.answer_tick(t, now)
        return now, adv

    def _realtime_cycle(self, next_cycle: float) -> tuple[float, Advisory | None, float] | None:
        """Read until ``next_cycle`` (s, wall), then a cycle: (now, advisory, next cycle time);
        None when the cycle is not due yet."""
        now = self.clock()
        self.link.poll(max(0.0, min(0.01, next_cycle - now)))
        now = self.clock()
        if now < next_cycle:
            return None
        next_cycle += self.cycle_s
        if next_cycle < now:
            next_cycle = now + self.cycle_s
        for t in self.link.poll(0.0):
            self.link.answer_tick(t, now)
        self.link.probe_round_trips(now)
        return now, self.cycle(now), next_cycle

    def run(
        self,
        duration_s: float | None = None,
        *,
        stop_after_clear_s: float | None = None,
        idle_timeout_s: float = 10.0,
        stop: Callable[[], bool] | None = None,
    ) -> LoopSummary:
        """Cycle until ``duration_s`` (advisor clock), until ``stop_after_clear_s`` after a
        release, until ``stop()`` is true, or (lockstep) until the simulator stops ticking
        for ``idle_timeout_s`` (before its first tick: for ``FIRST_TICK_S`` at least,
        so a simulator or router that starts after the advisor is waited for). ``stop``
        says that the vehicles' source has ended (a run's own simulator): after it, or after
        the lockstep ticks stopped, the vehicles still held are given back without awaiting
        answers that nothing is left to send."""
        start = None
        ticked = False
        next_cycle = self.clock()
        last_tick_wall = time.monotonic()
        released_at = None
        try:
            while True:
                if caught_signals():
                    self._wind_down(stop)
                    break
                if stop is not None and stop():
                    self._source_ended = True
                    break
                if self.fast:
                    ticks = self.link.poll(0.05)
                    if not ticks:
                        limit = idle_timeout_s if ticked else max(idle_timeout_s, FIRST_TICK_S)
                        if time.monotonic() - last_tick_wall > limit:
                            self._source_ended = True
                            break
                        continue
                    ticked = True
                    last_tick_wall = time.monotonic()
                    done = self._lockstep_cycle(ticks)
                else:
                    done = self._realtime_cycle(next_cycle)
                    if done is not None:
                        next_cycle = done[2]
                if done is None:
                    continue
                now, adv = done[0], done[1]
                if start is None:
                    start = now
                if adv is not None and "release" in adv.events:
                    released_at = now
                if duration_s is not None and now - start >= duration_s:
                    break
                if (
                    stop_after_clear_s is not None
                    and released_at is not None
                    and now - released_at >= stop_after_clear_s
                ):
                    break
        finally:
            self._finish()
        return self.summary

    def _finish(self) -> None:
        """The vehicles held in GUIDED given back (``_give_back``); why the run stopped (a
        signal's name), the link's counters, each vehicle's messages, mode, clock, withheld
        commands and messages dropped as implausible (``link.telemetry``, by reason), and the
        link's events into the summary; the link closed."""
        self.link.release_log()  # a lockstep run that never ticked: what it heard, at 0
        try:  # a recording failure behind the last cycle, said while the run can say it
            getattr(self.recorder, "sync", lambda: None)()
        except RecordingError as e:
            self._drop_recording(e)
        given = {str(k): m for k, m in self._give_back().items()}
        self.summary.given_back = self.summary.given_back or given
        if caught_signals():
            self.summary.stopped_by = signal.Signals(caught_signals()[0]).name
        self.summary.link = dict(self.link.counts)
        self.summary.link["vehicles"] = {
            str(k): vehicle_report(v, self.withheld.get(k, 0))
            for k, v in self.link.vehicles.items()
        }
        self.summary.link["events"] = list(self.link.events)
        self.summary.link["streams"] = self.link.stream_report()
        self.link.close()
