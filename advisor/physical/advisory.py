"""The physical advisory: from two vehicles' states to an alerting state and a command for each.

``Advisor.update`` is the list of its steps, each in a module of its own:

1. Tracks: each state is checked (``VehicleState.validate``), put in the tangent plane and
   dead-reckoned along its current turn to *now* (``encounter``); bad input gives no command
   and says why.
2. Freshness (``freshness``): a state older than ``max_state_age_s`` or stamped in the future
   gives no command to its vehicle; never released on stale data, at least ``traffic`` when
   the dead-reckoned pair could be in conflict, else held, and said (``stale``, an event).
3. Detection (``detection``): not vertically separated, and either already closer than
   ``required_miss_m`` (at any speed), or the straight-line closest approach ahead comes within
   ``look_ahead_s`` (or the alert range) closer than ``required_miss_m`` (the *unresolved*
   miss). Below ``vehicle_state.MIN_SPEED_MPS`` the conflict stands but no turn is advised.
   ``traffic`` starts at once but ends (``clearing``) only after ``clear_persistence_s``
   without a conflict and with the pair clearly apart (miss ≥ required + ``clear_hysteresis_m``).
4. Outcomes (``outcomes``) at the effective time *now + latency*: each strategy's *ideal* miss
   (both at their maximum turn rate at once — the paper's synthesis, with the speed ratio) and
   *predicted* miss (with each airframe's roll-in, ``roll_in``), in metres, with the maneuver
   times.
5. The last moment (``last_moment``): the longest wait before commanding after which the best
   predicted miss is still ≥ required + ``engage_margin_m``. ``traffic`` while that is more
   than ``engage_lead_s`` away; then ``resolution``.
6. Choice (``choice``): at engagement the paper's rule on the ideal misses (largest; within
   ``tie_tol_m`` the shortest maneuver), unless roll-in makes another strategy's predicted miss
   better by more than ``switch_margin_m``. Committed: a switch only when the strategy stops
   being admissible or another's predicted miss beats it by more than ``switch_margin_m``,
   at any speed ratio (``committed``: the range limits choosing, not flying, a strategy).
   The maneuver ends at its first closest approach (the range opening: the paper's terminal
   condition; ``maneuver_complete``, an event): until released each holds its turn where the
   turns held on keep the pair ``required_miss_m`` apart, else both fly straight (which
   never closes the range again).
   Compliance (``compliance``): a commanded vehicle that refuses GUIDED, is not seen in it,
   loses its link, does not fly its turn or turns the other way is named within about a
   second, and the other re-plans alone at once (``alone``, ``one_sided_steps``); a vehicle
   that may not be commanded (``controlled = false``, or resolving another conflict) makes the
   engagement one-sided from the start; with third vehicles about, a strategy whose paths
   would conflict with one is set aside (``third_party``).
7. Release (``release``): the range is opening, straight flight from here has no closest
   approach ahead, the range is at least ``required_miss_m`` and the way back to the courses
   flown before does not close again: ``clear_of_conflict`` (the recovery action), and
   ``clear`` after ``release_hold_s``.

Every answer is built in one place (``Advisor._answer``). The advisory never depends on which
vehicle is the reference (tests swap them).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from ..errors import AdvisorError
from ..synthesis.strategies import Strategy
from .airframes import Config
from .answer import Advisory, AlertState
from .clearing import traffic_hold
from .commands import Command
from .committed import fly_committed
from .compliance import ComplianceMonitor, Conduct
from .detection import Detection, detect
from .encounter import Nondimensional, Track, VehicleState, range_rate_mps
from .freshness import stale_sysids
from .geodesy import TangentPlane
from .last_moment import LastMoment, engagement_moment, hint_from
from .maneuver_end import ManeuverEnd
from .one_sided_steps import OneSidedSteps
from .outcomes import Outcome, outcomes, speed_ratio_note, warm_up
from .release import release_check
from .stale_steps import StaleSteps
from .straight import plan_commands, plan_due
from .third_party import screened_choice, thirds_at
from .tracks import ANCHOR_RANGE_M, Pair, pair_tracks

#: ``Advisory``, ``AlertState`` (``answer``), ``Command``, ``Outcome`` and ``outcomes`` are
#: re-exported: other packages import them from here.
__all__ = ["ANCHOR_RANGE_M", "Advisor", "Advisory", "AlertState", "Command", "Outcome", "outcomes"]


class Advisor(StaleSteps, OneSidedSteps, ManeuverEnd):
    """Holds the alerting state between updates. Pure: no I/O, no clock of its own.

    ``config``: the airframes, the vehicles and the alerting settings; ``reference_sysid``:
    the paper's vehicle 1 (default: the smaller system id); ``judge_compliance``: False where
    the advice is not flown (``replay``: the vehicles never received it), so that no vehicle
    is judged for not flying it."""

    def __init__(
        self, config: Config, *, reference_sysid: int | None = None, judge_compliance: bool = True
    ):
        self.config = config
        self.settings = config.alerting
        self.reference_sysid = reference_sysid
        self.state = AlertState.CLEAR
        self.strategy: Strategy | None = None  # set exactly while in resolution
        self.tie_break = False
        self.switches = 0
        self.released_at: float | None = None
        self.plane: TangentPlane | None = None
        self.engaged_courses: dict[int, float] = {}
        self._straight_since: float | None = None  # when the maneuver passed its CPA
        self.straight_sysid: int | None = None  # the vehicle the plan has sent straight
        self.stale_onset = False  # the last update was on stale data
        self.conflict_at: float | None = None  # the last time a conflict was seen (or possible)
        self.monitor = ComplianceMonitor(self.settings.latency_s, enabled=judge_compliance)
        self.alone = None  # the one-sided plan in force (``alone.Alone``), while in resolution
        self.commanded: tuple[int, ...] = ()  # the vehicles this resolution commands
        self.uncontrolled: frozenset[int] = config.uncontrolled
        self.returned = False  # this resolution went back to a cooperative plan once
        self.last_wait: tuple[float, float] | None = None  # (now, wait) of the last moment, s
        self.others: Sequence[VehicleState] = ()
        warm_up()  # the compiled kernels loaded now, not inside the first conflict's cycle

    def update(
        self,
        states: Sequence[VehicleState],
        now_s: float,
        *,
        conduct: Mapping[int, Conduct] | None = None,
        uncontrolled: frozenset[int] = frozenset(),
        others: Sequence[VehicleState] = (),
    ) -> Advisory:
        """The advisory for the two vehicles' ``states`` at ``now_s`` (s, the advisor's
        clock), the steps of the module docstring in order. ``conduct``: what the link knows
        of each vehicle's mode (``compliance.Conduct``, by system id); ``uncontrolled``: the
        vehicles that may not be commanded now, beyond the airframe file's ``controlled =
        false`` ones (e.g. resolving another conflict); ``others``: the third vehicles' fresh
        states, which a new resolution's paths must keep clear of (``third_party``), and a
        committed one's too (``committed.fly_committed``)."""
        self.uncontrolled = self.config.uncontrolled | uncontrolled
        self.conduct = conduct or {}
        self.others = others
        self.measured_at = {st.sysid: st.time_s for st in states}  # for the monitor
        try:
            tracks = self._tracks(states, now_s)
        except AdvisorError as e:
            return self._answer(now_s, reason=str(e), error=str(e))
        stale = stale_sysids(states, now_s, self.settings.max_state_age_s)
        if stale:
            return self._on_stale(states, stale, tracks, now_s)
        self.stale_onset = False
        seen = detect(*tracks, self.settings)
        if seen.conflict:
            self.conflict_at = now_s
        if self.state is AlertState.RESOLUTION:
            return self._in_resolution(tracks, seen, now_s)
        if not seen.conflict:
            return self._without_conflict(tracks, seen, now_s)
        return self._on_conflict(tracks, seen, now_s)

    # -- the steps --

    def _tracks(self, states: Sequence[VehicleState], now_s: float) -> Pair:
        """Step 1: both vehicles in the plane at ``now_s``, the reference first
        (``tracks.pair_tracks``; the plane is anchored, or moved, there)."""
        self.plane, pair = pair_tracks(states, now_s, self.plane, self.config, self.reference_sysid)
        return pair

    def _without_conflict(self, tracks: Pair, seen: Detection, now_s: float) -> Advisory:
        """No conflict (step 3): hold ``traffic`` while ``clearing`` says so, hold
        ``clear_of_conflict`` for ``release_hold_s``, else ``clear``."""
        settings = self.settings
        if self.state is AlertState.TRAFFIC:
            since = math.inf if self.conflict_at is None else max(now_s - self.conflict_at, 0.0)
            hold = traffic_hold(seen, since, settings)
            if hold:
                return self._answer(now_s, tracks=tracks, seen=seen, reason=hold)
        if self.state is AlertState.CLEAR_OF_CONFLICT and (
            now_s - (self.released_at or now_s) < settings.release_hold_s
        ):
            return self._answer(
                now_s, tracks=tracks, seen=seen, recovery=settings.recovery, reason="released"
            )
        events = () if self.state is AlertState.CLEAR else ("clear",)
        self.state = AlertState.CLEAR
        return self._answer(now_s, tracks=tracks, seen=seen, reason=seen.why_not, events=events)

    def _on_conflict(self, tracks: Pair, seen: Detection, now_s: float) -> Advisory:
        """A conflict, not yet resolving: the outcomes (step 4) and the last moment (step 5);
        ``traffic`` while it is more than ``engage_lead_s`` away, else engage."""
        settings = self.settings
        ref, other = tracks
        free = [t.sysid for t in tracks if t.sysid not in self.uncontrolled]
        if not free:
            events = () if self.state is AlertState.TRAFFIC else ("traffic",)
            self.state = AlertState.TRAFFIC
            who = " and ".join(f"V{t.sysid}" for t in tracks)
            return self._answer(
                now_s,
                tracks=tracks,
                seen=seen,
                reason=f"conflict: neither {who} may be commanded, no advisory",
                events=events,
            )
        alone = free[0] if len(free) == 1 else None
        hint = hint_from(self.last_wait, now_s)
        try:
            moment = engagement_moment(ref, other, now_s, settings, free, hint)
            self.last_wait = (now_s, moment.wait_s)
        except AdvisorError as e:
            self.state = AlertState.TRAFFIC
            return self._answer(
                now_s,
                tracks=tracks,
                seen=seen,
                reason=f"conflict, cannot advise: {e}",
                error=str(e),
            )
        pair, by_strategy = moment.pair, moment.outcomes
        if moment.wait_s <= settings.engage_lead_s:
            if alone is not None:
                return self._engage_alone(tracks, seen, now_s, alone)
            return self._engage(tracks, seen, now_s, moment)
        events = () if self.state is AlertState.TRAFFIC else ("traffic",)
        self.state = AlertState.TRAFFIC
        return self._answer(
            now_s,
            tracks=tracks,
            seen=seen,
            last_moment_s=moment.wait_s,
            nondimensional=pair,
            outcomes=by_strategy,
            reason=f"conflict predicted; {moment.wait_s:.1f} s until the last moment to act",
            events=events,
            note=speed_ratio_note(pair),
        )

    def _engage(self, tracks: Pair, seen: Detection, now_s: float, moment: LastMoment) -> Advisory:
        """Step 6 at engagement: choose, commit and command (``resolution``)."""
        settings = self.settings
        _, third_note, strategy, tie = screened_choice(
            tracks,
            now_s + settings.latency_s,
            moment.outcomes,
            self.others,
            self.plane,
            self.config,
        )
        if strategy is None:
            self.state = AlertState.TRAFFIC
            return self._answer(now_s, tracks=tracks, seen=seen, reason="no admissible strategy")
        self._start_resolution(tracks)
        self.strategy, self.tie_break = strategy, tie
        self.commanded = tuple(t.sysid for t in tracks)
        for t, sense in zip(tracks, (strategy.sigma1, strategy.sigma2), strict=True):
            self.monitor.command(t, sense, now_s)
        late = ""
        if moment.best_now_m < settings.required_miss_m + settings.engage_margin_m:
            late = f"; late: best achievable {moment.best_now_m:.1f} m is below required + margin"
        events = ("engage", "tie-break") if tie else ("engage",)
        if third_note:
            events, late = (*events, "third_party"), f"{late}; {third_note}"
        reason = f"engage {strategy.value}" + late
        return self._resolution(
            tracks, seen, now_s, moment.pair, moment.outcomes, events, reason, moment.wait_s
        )

    def _start_resolution(self, tracks: Pair) -> None:
        """Into ``resolution``: the courses flown before noted, the plan and monitor fresh."""
        self.state = AlertState.RESOLUTION
        self.engaged_courses = {t.sysid: t.course for t in tracks}
        self._straight_since = None
        self.straight_sysid = None
        self.alone = None
        self.returned = False
        self.monitor = ComplianceMonitor(self.settings.latency_s, enabled=self.monitor.enabled)

    def _in_resolution(self, tracks: Pair, seen: Detection, now_s: float) -> Advisory:
        """In resolution: release (step 7), or hold the committed strategy or switch (step 6)."""
        settings = self.settings
        ref, other = tracks
        straight_s = 0.0 if self._straight_since is None else now_s - self._straight_since
        release = release_check(ref, other, seen, settings, self.engaged_courses, straight_s)
        if release.release:
            self.state = AlertState.CLEAR_OF_CONFLICT
            self.released_at = now_s
            released, self.strategy = self.strategy, None
            self.straight_sysid = None
            self.alone = None
            return self._answer(
                now_s,
                tracks=tracks,
                seen=seen,
                strategy=released,
                recovery=settings.recovery,
                reason=f"closest approach passed, {seen.range_m:.0f} m apart: release",
                events=("release",),
            )
        if range_rate_mps(ref, other) > 0.0 and seen.time_to_cpa_s <= 0.0:
            return self._maneuver_done(tracks, seen, now_s, release.hold_note)
        by_id = {t.sysid: t for t in tracks}
        verdict = self.monitor.check(by_id, self.conduct, (), now_s, self.measured_at)
        if verdict is not None and self.alone is None:
            return self._go_alone(tracks, seen, now_s, verdict)
        if self.alone is not None and (back := self._cooperate_again(tracks, seen, now_s)):
            return back
        if self.alone is not None or self.strategy is None:
            why = "; ".join(v.reason for v in self.monitor.verdicts.values()) or "one-sided"
            return self._fly_alone(tracks, seen, now_s, (), f"holding: {why}")
        t_eff = now_s + settings.latency_s
        thirds = thirds_at(self.others, self.plane, self.config, t_eff) if self.others else ()
        try:
            step = fly_committed(
                self.strategy, ref, other, t_eff, settings, self.straight_sysid, thirds
            )
        except AdvisorError as e:
            return self._answer(
                now_s, tracks=tracks, seen=seen, reason=f"holding, no command: {e}", error=str(e)
            )
        events: tuple[str, ...] = ()
        reason = f"holding {self.strategy.value}{release.hold_note}"
        if step.switch is not None:
            self.strategy, reason, events = step.switch.strategy, step.switch.reason, ("switch",)
            if step.third_party:
                events = ("switch", "third_party")
            self.switches += 1
            for t, sense in zip(tracks, (self.strategy.sigma1, self.strategy.sigma2), strict=True):
                flown = 0 if t.sysid == self.straight_sysid else sense  # straight stays straight
                self.monitor.command(t, flown, now_s, mode_change=False)
        if step.outside:
            reason += f"; speed ratio {step.pair.speed_ratio:.4g} outside [0.25, 4]"
        return self._resolution(
            tracks, seen, now_s, step.pair, step.outcomes, events, reason, 0.0, step.note
        )

    # -- the answer --

    def _resolution(
        self,
        tracks: Pair,
        seen: Detection,
        now_s: float,
        pair: Nondimensional,
        by_strategy: Mapping[Strategy, Outcome],
        events: tuple[str, ...],
        reason: str,
        last_moment_s: float,
        note: str | None = None,
    ) -> Advisory:
        """The ``resolution`` answer: the committed strategy, its outcome and its commands;
        ``last_moment_s`` the engagement's wait (s; 0 once committed); ``note`` (default: the
        unequal-speed note)."""
        o = by_strategy[self.strategy]
        lat = self.settings.latency_s
        plan = plan_due(o) if self.straight_sysid is None else None
        if plan is not None:
            self.straight_sysid = plan.sysid
            for t in tracks:
                if t.sysid == plan.sysid:  # no turn to check from here
                    self.monitor.command(t, 0, now_s, mode_change=False)
            events = (*events, "straight_flight")
            reason += f"; vehicle {plan.sysid} (the slower) now flies straight"
        return self._answer(
            now_s,
            tracks=tracks,
            seen=seen,
            tie_break=self.tie_break,
            predicted_miss_m=o.predicted_miss_m,
            ideal_miss_m=o.ideal_miss_m,
            maneuver_time_s=None if o.predicted_time_s is None else o.predicted_time_s + lat,
            last_moment_s=last_moment_s,
            commands=plan_commands(self.strategy, *tracks, self.straight_sysid),
            nondimensional=pair,
            outcomes=by_strategy,
            reason=reason,
            events=events,
            note=speed_ratio_note(pair) if note is None else note,
        )

    def _answer(
        self,
        now_s: float,
        *,
        tracks: tuple[Track, ...] = (),
        seen: Detection | None = None,
        **fields: Any,
    ) -> Advisory:
        """The one place an ``Advisory`` is built: the time, the alerting state, the committed
        strategy (unless given), the switch count, the tracks and the conflict test's numbers
        (range, time to and miss at the straight-line closest approach) are filled in here."""
        if seen is not None:
            fields.update(
                unresolved_miss_m=seen.unresolved_miss_m,
                time_to_cpa_s=seen.time_to_cpa_s,
                range_m=seen.range_m,
            )
        fields.setdefault("strategy", self.strategy)
        fields.setdefault("straight_sysid", self.straight_sysid)
        fields.setdefault("alone", self.alone if self.state is AlertState.RESOLUTION else None)
        fields.setdefault("noncompliant", tuple(self.monitor.verdicts.values()))
        fields.setdefault("pair", tuple(t.sysid for t in tracks))
        return Advisory(now_s, self.state, switches=self.switches, tracks=tracks, **fields)
