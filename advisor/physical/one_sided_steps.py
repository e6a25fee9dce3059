"""The advisor's one-sided steps: one vehicle resolves the conflict alone.

Part of ``advisory.Advisor`` (a mixin, kept apart so each module holds one concern): engaging
when the partner may not be commanded (``controlled = false``, or resolving another conflict),
re-planning at once when a commanded vehicle does not comply (``compliance``), and flying the
one-sided plan (``alone``) each cycle, with hysteresis, and returning to a cooperative plan
when the partner complies again (``_cooperate_again``: once per resolution, its verdict lifted
for ``RETURN_HOLD_S``, the cooperative miss beating the one-sided one by the switch margin).
The advisor's state (``monitor``, ``alone``, ``commanded``, ``uncontrolled``, ``conduct``,
``returned``) is set by ``Advisor``.
"""

from __future__ import annotations

from ..errors import AdvisorError
from .alone import alone_commands, hold_alone
from .answer import Advisory
from .compliance import Noncompliance
from .detection import Detection
from .last_moment import alone_at, commanded_at
from .third_party import screened_choice, thirds_at
from .tracks import Pair

#: A partner's verdict must stay lifted this long (s) before the cooperative plan may return.
RETURN_HOLD_S = 0.5


class OneSidedSteps:
    """The one-sided steps of ``advisory.Advisor`` (module docstring)."""

    def _steerable(self) -> tuple[int, ...]:
        """The vehicles this resolution commands now (a partner judged not to comply is
        still sent straight flight: it is at least not left loitering in GUIDED)."""
        return self.commanded

    def _engage_alone(self, tracks: Pair, seen: Detection, now_s: float, sysid: int) -> Advisory:
        """Engagement when only vehicle ``sysid`` may be commanded (its partner is not
        controlled): it maneuvers alone (``alone.robust_alone``)."""
        self._start_resolution(tracks)
        self.strategy, self.tie_break = None, False
        self.commanded = (sysid,)
        partner = next(t.sysid for t in tracks if t.sysid != sysid)
        why = f"V{partner} may not be commanded"
        return self._fly_alone(tracks, seen, now_s, ("engage", "one_sided"), f"engage: {why}")

    def _go_alone(
        self, tracks: Pair, seen: Detection, now_s: float, verdict: Noncompliance
    ) -> Advisory:
        """A commanded vehicle does not comply: the other re-plans alone at once (or, when it
        too is judged or may not be commanded, no command is left to give)."""
        self.strategy = None
        self.straight_sysid = None
        why = f"{verdict.reason}, detected {verdict.after_s:.1f} s after its command"
        return self._fly_alone(tracks, seen, now_s, ("non_compliant", "one_sided"), why)

    def _fly_alone(
        self, tracks: Pair, seen: Detection, now_s: float, events: tuple[str, ...], why: str
    ) -> Advisory:
        """The one-sided plan, re-planned this cycle against the partner's observed motion;
        the sense flown is held unless another's worse-case miss beats it by the switch
        margin (``alone.hold_alone``)."""
        settings = self.settings
        free = [s for s in self.commanded if s not in self.monitor.verdicts]
        if self.alone is not None and self.alone.sysid in free:
            own_id = self.alone.sysid  # the one flying alone goes on (a partner back stays)
        elif free:
            own_id = free[0]
        else:  # none complies: the command stands (never silence), for the one flying alone
            own_id = self.alone.sysid if self.alone is not None else self.commanded[0]
            why += f"; V{own_id} does not comply either, its command stands"
        own = next(t for t in tracks if t.sysid == own_id)
        partner = next(t for t in tracks if t.sysid != own_id)
        t_eff = now_s + settings.latency_s
        thirds = thirds_at(self.others, self.plane, self.config, t_eff) if self.others else ()
        steer = partner if partner.sysid in self.commanded else None
        try:
            plan = alone_at(*tracks, t_eff, own_id, settings.tie_tol_m, thirds, settings)
        except AdvisorError as e:  # e.g. one of them below the speed of the turn model
            held = None if self.alone is None else self.alone.sense
            return self._answer(
                now_s,
                tracks=tracks,
                seen=seen,
                commands=alone_commands(own, held, steer),  # the last sense stands
                reason=f"{why}; holding the one-sided turn, no re-plan: {e}",
                error=str(e),
                events=events,
            )
        current = None if self.alone is None else self.alone.sense
        plan = hold_alone(current, plan, settings.switch_margin_m)
        if current is not None and plan.sense != current:
            events = (*events, "switch")
            self.switches += 1
        self.alone = plan
        self.monitor.command(own, plan.sense or 0, now_s, mode_change=False)
        cmds = alone_commands(own, plan.sense, steer)
        miss = "none" if plan.miss_m is None else f"{plan.miss_m:.0f} m"
        return self._answer(
            now_s,
            tracks=tracks,
            seen=seen,
            predicted_miss_m=plan.miss_m,
            maneuver_time_s=None if plan.time_s is None else plan.time_s + settings.latency_s,
            commands=cmds,
            reason=f"{why}; {plan.label}: worse-case miss {miss}",
            events=events,
        )

    def _cooperate_again(self, tracks: Pair, seen: Detection, now_s: float) -> Advisory | None:
        """The cooperative plan back, or None to go on alone: both vehicles of a cooperative
        resolution that went one-sided are free of verdicts, the partner's lifted for
        ``RETURN_HOLD_S`` (``compliance.ComplianceMonitor.complied_since``), and the best
        cooperative strategy now (chosen as at engagement, third vehicles screened) beats the
        one-sided plan's worse-case miss by more than the switch margin. Once per resolution:
        a vehicle judged again after the return keeps the one-sided plan to the end (no
        flip-flop)."""
        settings = self.settings
        if self.returned or self.alone is None or self.alone.miss_m is None:
            return None
        if len(self.commanded) != 2 or self.monitor.verdicts:
            return None
        if any(t.sysid in self.uncontrolled for t in tracks):
            return None
        partner = next(t.sysid for t in tracks if t.sysid != self.alone.sysid)
        back = self.monitor.complied_since(partner)
        if back is None or now_s - back[0] < RETURN_HOLD_S:
            return None
        t_eff = now_s + settings.latency_s
        try:
            pair, by_strategy, _ = commanded_at(*tracks, t_eff)
        except AdvisorError:
            return None  # the one-sided plan goes on
        choose_from, third_note, strategy, tie = screened_choice(
            tracks, t_eff, by_strategy, self.others, self.plane, self.config
        )
        if strategy is None:
            return None
        together = choose_from[strategy].predicted_miss_m
        alone, own = self.alone.miss_m, self.alone.sysid
        if together is None or together <= alone + settings.switch_margin_m:
            return None
        self.returned = True
        self.strategy, self.tie_break, self.alone = strategy, tie, None
        self.straight_sysid = None
        for t, sense in zip(tracks, (strategy.sigma1, strategy.sigma2), strict=True):
            self.monitor.command(t, sense, now_s, mode_change=False)
        self.switches += 1
        verdict = back[1]
        reason = (
            f"V{partner} complies again ({verdict.kind} lifted {now_s - back[0]:.1f} s ago): "
            f"cooperative {strategy.value} {together:.0f} m beats V{own} alone "
            f"{alone:.0f} m by more than the switch margin"
        )
        if third_note:
            reason += f"; {third_note}"
        return self._resolution(
            tracks, seen, now_s, pair, by_strategy, ("cooperative", "switch"), reason, 0.0
        )
