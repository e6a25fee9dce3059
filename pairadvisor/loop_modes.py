"""The advisory loop's mode control: a mixin of ``loop.AdvisoryLoop``.

At a pair's engagement its commanded vehicles go to GUIDED (their modes noted), at its release
back (previous mode, AUTO, or stay). A vehicle that is disarmed, landed or in a mode its pilot
flies is never commanded, and what the link knows of each vehicle's answer (a refused mode
change, the mode its HEARTBEAT shows, the loop's own refusal) goes to the advisor as data
(``compliance.Conduct``), which judges compliance; the link decides nothing.
"""

from __future__ import annotations

import contextlib
import math
import signal
import time
from collections.abc import Callable, Iterator

from advisor.physical.advisory import Advisory
from advisor.physical.airframes import Recovery
from advisor.physical.compliance import Conduct
from link.announce import Severity
from link.modes import auto_mode, guided_mode, mode_name, pilot_owned

from .announcements import engage_text, release_text

#: On a stop, how long (wall s) the mode changes that give the vehicles back are awaited.
GIVE_BACK_WAIT_S = 3.0
#: After a stop signal, how long (wall s) a run's own simulator is given to end.
WIND_DOWN_S = 10.0


#: The stop signals caught (``stop_signals``), in order; every loop stops at the next cycle.
_CAUGHT: list[int] = []


@contextlib.contextmanager
def stop_signals() -> Iterator[list[int]]:
    """SIGTERM and SIGINT, while in this context, ask every ``loop.AdvisoryLoop.run`` to stop at
    its next turn (the vehicles given back, the summary made) instead of killing the process.
    Yields the list of the signals caught; the handlers before are restored at the end."""
    _CAUGHT.clear()

    def caught(signum, frame) -> None:
        _CAUGHT.append(signum)

    before = {s: signal.signal(s, caught) for s in (signal.SIGTERM, signal.SIGINT)}
    try:
        yield _CAUGHT
    finally:
        for s, h in before.items():
            signal.signal(s, h)
        _CAUGHT.clear()


def caught_signals() -> list[int]:
    """The stop signals caught so far in ``stop_signals`` (empty: none)."""
    return _CAUGHT


class ModeControl:
    """Mode changes and refusals of ``loop.AdvisoryLoop`` (module docstring)."""

    def _engage(self, adv: Advisory, now: float, by_id, pair) -> None:
        """The advisory's commanded vehicles to GUIDED (the number of their configured kind),
        modes noted, each marked as taken by ``pair``."""
        link, s = self.link, self.summary
        s.engagements += 1
        if s.engagements == 1:  # the summary describes the encounter's first resolution
            s.strategy = adv.label
            s.tie_break = adv.tie_break
            s.unresolved_miss_m = adv.unresolved_miss_m
            s.predicted_miss_m = adv.predicted_miss_m
            s.ideal_miss_m = adv.ideal_miss_m
            s.maneuver_time_s = adv.maneuver_time_s
            s.engage_time_s = now
        for sysid in by_id:
            if sysid not in adv.commands:
                continue  # not this resolution's to command (not controlled, or taken)
            v = link.vehicles[sysid]
            if self._refusal(sysid) is not None:
                continue  # the other vehicle still flies its half
            if v.custom_mode is not None:
                self.previous_modes[sysid] = v.custom_mode
            link.set_mode(sysid, guided_mode(self.config.airframe_of(sysid).kind))
            self.switched[sysid] = pair
            self.switched_at[sysid] = now
        link.announce(engage_text(adv), Severity.WARNING)

    def _release(self, adv: Advisory, now: float, by_id, pair) -> None:
        """The recovery action for the vehicles ``pair`` took at its engagement: the previous
        mode, AUTO (of the configured kind), or stay. A vehicle another pair took is left to it
        (four_way: a one-sided pair's release sent the quad another pair was turning back to
        AUTO, and it turned away from its command)."""
        if self.summary.release_time_s is None:
            self.summary.release_time_s = now
        rec = adv.recovery or Recovery.PREVIOUS_MODE
        for sysid in by_id:
            if self.switched.get(sysid) != pair:
                continue  # never taken by this pair: nothing to give back
            if rec is Recovery.PREVIOUS_MODE and sysid in self.previous_modes:
                self.link.set_mode(sysid, self.previous_modes[sysid])
            elif rec is Recovery.RESUME_MISSION:
                self.link.set_mode(sysid, auto_mode(self.config.airframe_of(sysid).kind))
            del self.switched[sysid]
        self.link.announce(release_text(rec))

    def _give_back(self) -> dict[int, int | None]:
        """The run stops (a signal, ``--duration``, the simulator's end) with vehicles held in
        GUIDED: each gets the configured recovery action as at a release (its previous mode, or
        AUTO of its kind; ``stay`` leaves it in GUIDED, as configured), said in a STATUSTEXT,
        and the mode changes are awaited up to ``GIVE_BACK_WAIT_S`` (in lockstep the ticks that
        come meanwhile are answered), unless the vehicles' source has ended (``run``). Returns
        the mode asked of each (None: stays), by id."""
        held, self.switched = sorted(self.switched), {}
        if not held:
            return {}
        rec = self.config.alerting.recovery
        asked: dict[int, int | None] = {}
        for sysid in held:
            mode = None
            if rec is Recovery.PREVIOUS_MODE and sysid in self.previous_modes:
                mode = self.previous_modes[sysid]
            elif rec is not Recovery.STAY:  # resume mission, or a previous mode never seen
                mode = auto_mode(self.config.airframe_of(sysid).kind)
            asked[sysid] = mode
            if mode is not None:
                self.link.set_mode(sysid, mode)
        self.link.announce("PA stopping: vehicles given back", Severity.WARNING)
        # the simulator that flew them has ended: nothing will answer (in process, a busy wait
        # of GIVE_BACK_WAIT_S per encounter that ended engaged; over UDP, polls)
        wait_s = 0.0 if self._source_ended else GIVE_BACK_WAIT_S
        deadline = time.monotonic() + wait_s
        while time.monotonic() < deadline:
            pending = [
                k
                for k, m in asked.items()
                if m is not None
                and (r := self.link.modes.get(k)) is not None
                and not (r.done or r.failed)
            ]
            if not pending:
                break
            for t in self.link.poll(0.05):
                if self.fast:
                    self._now = max(self._now, t.ts1 * 1e-9)
                self.link.answer_tick(t, self.clock())
        return asked

    def _wind_down(self, stop: Callable[[], bool] | None) -> None:
        """A stop signal in a run beside its own simulator (``on_stop_signal`` set, ``stop``
        its end): the vehicles given back first, then the simulator asked to end and, in
        lockstep, its last ticks answered until it has (at most ``WIND_DOWN_S``), so that it
        still reports its truth."""
        if self.on_stop_signal is None:
            return
        self.summary.given_back = {str(k): m for k, m in self._give_back().items()}
        self.on_stop_signal()
        deadline = time.monotonic() + WIND_DOWN_S
        while not (stop is not None and stop()) and time.monotonic() < deadline:
            for t in self.link.poll(0.05):
                self._now = max(self._now, t.ts1 * 1e-9) if self.fast else self._now
                self.link.answer_tick(t, self.clock())

    def _refusal(self, sysid: int) -> str | None:
        """Why vehicle ``sysid`` must not be commanded now, or None: disarmed, landed, or in a
        mode its pilot flies (unless ``command_pilot_modes``), as its HEARTBEAT and
        EXTENDED_SYS_STATE say; each new reason is said once in the link's events."""
        v, kind = self.link.vehicles[sysid], self.config.airframe_of(sysid).kind
        why = None
        if v.armed is False:
            why = "is disarmed"
        elif v.landed:
            why = "is landed"
        elif (
            v.custom_mode is not None
            and not self.config.alerting.command_pilot_modes
            and pilot_owned(kind, v.custom_mode)
        ):
            why = f"is in {mode_name(kind, v.custom_mode)}: the pilot owns it"
        if why is not None and self.refused.get(sysid) != why:
            self.link.events.append(f"vehicle {sysid} {why}, not commanded")
        self.refused[sysid] = why
        return why

    def _conduct(self, sysid: int, age_s: float = 0.0) -> Conduct:
        """What the link knows of vehicle ``sysid``'s answer, for the advisor: whether its
        HEARTBEAT shows GUIDED, and a refusal (its autopilot's COMMAND_ACK, or the loop's own:
        disarmed, landed, the pilot's mode), only while it is one this loop switched.

        A HEARTBEAT sent before the vehicle could have switched says nothing of the switch
        (``guided`` None): one received before the mode change was sent plus ``age_s`` (s, how
        old the vehicle's telemetry is now: a late downlink brings HEARTBEATs from before the
        change after it), or, once the change is acknowledged, before that COMMAND_ACK (an
        in-order link brings what the vehicle sent after the ACK after it). During a dropout
        the last one still shows the mode before, which is not a refusal either."""
        v, kind = self.link.vehicles[sysid], self.config.airframe_of(sysid).kind
        guided = None if v.custom_mode is None else v.custom_mode == guided_mode(kind)
        evidence_from = self.switched_at.get(sysid, -math.inf) + max(age_s, 0.0)
        req = self.link.modes.get(sysid)
        if req is not None and req.acked_at is not None and sysid in self.switched:
            evidence_from = max(evidence_from, req.acked_at)
        if v.last_heartbeat < evidence_from:
            guided = None
        refused = self.link.mode_refusal(sysid) if sysid in self.switched else None
        if refused is None and self.refused.get(sysid) is not None:
            refused = f"it {self.refused[sysid]}"
        return Conduct(guided=guided if sysid in self.switched else None, refused=refused)
