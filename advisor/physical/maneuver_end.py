"""The end of a maneuver (step 6 of ``advisory``): a mixin of ``advisory.Advisor``.

Past the first closest approach (the paper's terminal condition) until release, each vehicle
holds its turn while the held turns keep the pair ``required_miss_m`` apart, otherwise both fly
straight (which never closes the range again); a one-sided resolution flies straight.
"""

from __future__ import annotations

from .answer import Advisory
from .commands import straight_commands, strategy_commands
from .detection import Detection
from .release import circling_miss_m
from .tracks import Pair


class ManeuverEnd:
    """The end-of-maneuver step of ``advisory.Advisor`` (module docstring)."""

    def _maneuver_done(self, tracks: Pair, seen: Detection, now_s: float, hold: str) -> Advisory:
        """Past the maneuver's first closest approach (the range opening: the paper's terminal
        condition ṙ = 0 crossed) but not yet released: each holds its turn while the turns,
        held on, keep the pair ``required_miss_m`` apart (turning on brings the way back
        nearer); otherwise both fly straight, which never closes the range again (on
        ArduPlane SITL a crossing pair held in GUIDED without commands loitered into each
        other: 0.8 m)."""
        events = () if self._straight_since is not None else ("maneuver_complete",)
        if self._straight_since is None:
            self._straight_since = now_s
        circling = circling_miss_m(*tracks)
        if self.strategy is None:  # one-sided: straight flight, for the vehicles commanded
            cmds = {k: c for k, c in straight_commands(*tracks).items() if k in self._steerable()}
            how = "straight flight"
        elif circling >= self.settings.required_miss_m and self.straight_sysid is None:
            cmds = strategy_commands(self.strategy, *tracks)
            how = f"holding {self.strategy.value} (held on, the turns stay {circling:.0f} m apart)"
        else:
            cmds = straight_commands(*tracks)
            how = f"both fly straight (held turns would come {circling:.0f} m close)"
        return self._answer(
            now_s,
            tracks=tracks,
            seen=seen,
            tie_break=self.tie_break,
            commands=cmds,
            reason=f"closest approach passed, {seen.range_m:.0f} m apart and opening: {how}{hold}",
            events=events,
        )
