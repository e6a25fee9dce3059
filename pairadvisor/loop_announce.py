"""The advisory loop's announcements: a mixin of ``loop.AdvisoryLoop``.

The advisor's own HEARTBEAT (``HEARTBEAT_S``), COLLISION to the ground station on each change
into or within a pair's conflict (traffic LOW, resolution HIGH) and once with threat NONE when
it ends, and the WARNING STATUSTEXT of a conflict the advisor cannot advise on, once per onset of
its reason (again when the reason changes or was absent ``NO_ADVICE_REPEAT_S``).
"""

from __future__ import annotations

from advisor.physical.advisory import Advisory, AlertState
from link.announce import Severity, ThreatLevel, heartbeat

from .announcements import no_advisory_text
from .refusals import CONFLICT

#: The advisor's HEARTBEAT period, s of its clock.
HEARTBEAT_S = 1.0
#: A refusal's reason absent this long (s) is announced again when it comes back.
NO_ADVICE_REPEAT_S = 5.0


class Announcing:
    """The announcements of ``loop.AdvisoryLoop`` (module docstring)."""

    def _heartbeat(self, now: float, *, active: bool) -> None:
        """The advisor's HEARTBEAT when one is due at ``now`` (s, its clock): ``active`` once
        both vehicles are known, standby before."""
        if now < self._next_heartbeat - 1e-6:
            return
        self.link.send_own(heartbeat(active))
        late = now - self._next_heartbeat > HEARTBEAT_S  # the first, or after a pause
        self._next_heartbeat = now + HEARTBEAT_S if late else self._next_heartbeat + HEARTBEAT_S

    def _no_advisory(self, pair, adv: Advisory, now: float, refused: str | None, by_id) -> None:
        """A conflict of ``pair`` without advice (reason ``refused``): said once per onset of
        the reason, with a COLLISION of the threat."""
        if refused is None or adv.state not in CONFLICT or adv.commands:
            return
        said = self._no_advice.get(pair)
        self._no_advice[pair] = (refused, now)
        if said is not None and said[0] == refused and now - said[1] < NO_ADVICE_REPEAT_S:
            return
        self.link.announce(no_advisory_text(adv, pair), Severity.WARNING)
        if adv.state is self._last_states.get(pair) and not adv.events:  # else ``_act`` sent it
            self._collision(adv, by_id)

    def _collision(self, adv: Advisory, by_id) -> None:
        """COLLISION to the ground station about each vehicle's threat (NONE out of conflict:
        the threat cleared)."""
        threat = {
            AlertState.TRAFFIC: ThreatLevel.LOW,
            AlertState.RESOLUTION: ThreatLevel.HIGH,
        }.get(adv.state, ThreatLevel.NONE)
        t_min = (
            adv.maneuver_time_s if adv.maneuver_time_s is not None else (adv.time_to_cpa_s or 0.0)
        )
        miss = (
            adv.predicted_miss_m
            if adv.predicted_miss_m is not None
            else (adv.unresolved_miss_m or 0.0)
        )
        for sysid in by_id:
            other = next(o for o in by_id if o != sysid)
            dalt = abs(by_id[other].alt_m - by_id[sysid].alt_m)
            self.link.collision(other, threat, t_min, dalt, miss)
