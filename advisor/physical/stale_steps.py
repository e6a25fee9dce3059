"""The advisor's steps on stale data (step 2 of ``advisory``): a mixin of ``advisory.Advisor``.

A state older than ``max_state_age_s`` (or stamped ahead) is stale (``freshness``): never
released on it, at least ``traffic`` where the dead-reckoned pair could conflict, no command to
the stale vehicle. In a resolution its partner does not stop: the stale vehicle is judged not
to comply (its link lost, ``compliance``) and the fresh one re-plans alone (``alone``) against
it dead-reckoned; before engagement a conflict of the dead-reckoned pair engages the fresh
vehicle alone at its last moment.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

from .answer import Advisory, AlertState
from .detection import Detection
from .encounter import VehicleState
from .freshness import stale_conflict, stale_reason
from .straight import plan_commands
from .tracks import Pair


class StaleSteps:
    """The stale-data steps of ``advisory.Advisor`` (module docstring)."""

    def _on_stale(
        self, states: Sequence[VehicleState], stale: tuple[int, ...], tracks: Pair, now_s: float
    ) -> Advisory:
        """Step 2: never released; at least ``traffic`` if a conflict is possible; the stale
        vehicle gets no command, the one with fresh data re-plans alone against it
        dead-reckoned (module docstring). ``stale`` once per onset."""
        settings, cmds, lead, extra = self.settings, {}, "", ()
        if self.state is AlertState.RESOLUTION:
            by_id = {t.sysid: t for t in tracks}
            verdict = self.monitor.check(by_id, self.conduct, stale, now_s, self.measured_at)
            if verdict is not None and self.alone is None:
                planned = self._go_alone(tracks, None, now_s, verdict)
            elif self.alone is not None or self.strategy is None:
                planned = self._fly_alone(tracks, None, now_s, (), "holding")
            else:
                planned = None
                plan = plan_commands(self.strategy, *tracks, self.straight_sysid)
                cmds = {k: c for k, c in plan.items() if k not in stale}
            if planned is not None:
                cmds = {k: c for k, c in planned.commands.items() if k not in stale}
                lead, extra = planned.reason + "; ", planned.events
        possible, seen = stale_conflict(tracks, states, stale, now_s, settings)
        if possible:
            self.conflict_at = now_s
        if self.state is not AlertState.RESOLUTION and seen.conflict:
            alone, extra = self._stale_engage(states, stale, tracks, seen, now_s)
            if alone is not None:
                return alone
        events = (*extra, *(() if self.stale_onset else ("stale",)))
        self.stale_onset = True
        if possible and self.state in (AlertState.CLEAR, AlertState.CLEAR_OF_CONFLICT):
            self.state, events = AlertState.TRAFFIC, (*events, "traffic")
        why = "; a conflict is possible" if possible else f"; holding {self.state.value}"
        reason = lead + stale_reason(states, stale, now_s, settings.max_state_age_s) + why
        return self._answer(
            now_s,
            tracks=tracks,
            seen=seen,
            stale=stale,
            commands=cmds,
            reason=reason,
            events=events,
        )

    def _stale_engage(self, states, stale, tracks: Pair, seen: Detection, now_s: float):
        """Before engagement, a conflict on the dead-reckoned pair with one vehicle's data
        stale: the fresh vehicle acts alone, against the one reckoned, when its last moment
        comes (the stale one gets no command). Returns (the engaging advisory, or None while
        that is not due, and the events of the conflict step, e.g. ``traffic``)."""
        settings = self.settings
        fresh = [t.sysid for t in tracks if t.sysid not in stale + tuple(self.uncontrolled)]
        if len(fresh) == 1:  # the fresh vehicle acts alone against the one reckoned
            keep, self.uncontrolled = self.uncontrolled, self.uncontrolled | set(stale)
            planned = self._on_conflict(tracks, seen, now_s)
            self.uncontrolled = keep
            cmds = {k: c for k, c in planned.commands.items() if k not in stale}
            lead, extra = planned.reason + "; ", planned.events
            if planned.state is not AlertState.RESOLUTION:
                return None, extra
            onset, self.stale_onset = self.stale_onset, True
            return dataclasses.replace(
                planned,
                stale=stale,
                commands=cmds,
                events=(*extra, *(() if onset else ("stale",))),
                reason=lead + stale_reason(states, stale, now_s, settings.max_state_age_s),
            ), ()
        return None, ()
