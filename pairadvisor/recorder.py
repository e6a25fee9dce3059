"""rerun recordings of runs: fed with the loop's data, it never decides anything.

Entities (telemetry time and cycle number as timelines):

- ``world/vehicle{id}``: position (east, north, altitude) and label; ``world/vehicle{id}/track``
  the path so far;
- ``advisory/miss/{RR,LL,RL,LR}`` predicted miss each strategy would give (m),
  ``advisory/chosen`` the committed strategy's predicted miss, ``advisory/range``,
  ``advisory/time_to_cpa``, ``advisory/last_moment``, ``advisory/state`` (0 clear, 1 traffic,
  2 resolution, 3 clear of conflict);
- ``events``: engage, switch, tie-break, release, stale data, as a text log with the reason.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import rerun as rr

from advisor.advisory import Advisory, AlertState
from advisor.encounter import to_track

STATE_CODE = {
    AlertState.CLEAR: 0,
    AlertState.TRAFFIC: 1,
    AlertState.RESOLUTION: 2,
    AlertState.CLEAR_OF_CONFLICT: 3,
}
COLORS = {0: (66, 135, 245), 1: (245, 130, 48)}
TRACK_EVERY = 10  # cycles between re-logging the whole track line (it grows each cycle)


class Recorder:
    def __init__(
        self,
        path: str | Path | None = None,
        *,
        application_id: str = "pairadvisor",
        stream: rr.RecordingStream | None = None,
    ):
        self.rec = stream or rr.RecordingStream(application_id)
        if path is not None:
            Path(path).parent.mkdir(parents=True, exist_ok=True)
            self.rec.save(str(path))
        self.path = None if path is None else Path(path)
        self.tracks: dict[int, list[list[float]]] = {}
        self._stale_logged = False

    def _time(self, t: float, cycle: int) -> None:
        self.rec.set_time("telemetry", timestamp=t)
        self.rec.set_time("cycle", sequence=cycle)

    def cycle(self, now: float, cycle: int, states, adv: Advisory, link, advisor) -> None:
        self._time(now, cycle)
        plane = advisor.plane
        if plane is not None:
            for i, st in enumerate(sorted(states, key=lambda s: s.sysid)):
                try:
                    tr = to_track(st, plane, advisor.config.airframe_of(st.sysid))
                except Exception:
                    continue
                p = [tr.east_m, tr.north_m, tr.alt_m]
                path = self.tracks.setdefault(st.sysid, [])
                path.append(p)
                color = COLORS.get(i, (200, 200, 200))
                self.rec.log(
                    f"world/vehicle{st.sysid}",
                    rr.Points3D([p], labels=[f"{st.sysid}"], colors=[color], radii=[3.0]),
                )
                if len(path) > 1 and cycle % TRACK_EVERY == 0:
                    self.rec.log(
                        f"world/vehicle{st.sysid}/track",
                        rr.LineStrips3D([np.array(path)], colors=[color]),
                    )
        for s, o in adv.outcomes.items():
            if o.predicted_miss_m is not None:
                self.rec.log(f"advisory/miss/{s.value}", rr.Scalars(o.predicted_miss_m))
        if adv.predicted_miss_m is not None:
            self.rec.log("advisory/chosen", rr.Scalars(adv.predicted_miss_m))
        for name, v in (
            ("range", adv.range_m),
            ("time_to_cpa", adv.time_to_cpa_s),
            ("last_moment", adv.last_moment_s),
        ):
            if v is not None and math.isfinite(v):
                self.rec.log(f"advisory/{name}", rr.Scalars(v))
        self.rec.log("advisory/state", rr.Scalars(STATE_CODE[adv.state]))
        for e in adv.events:
            level = "WARN" if e in ("engage", "switch") else "INFO"
            self.rec.log("events", rr.TextLog(f"{e}: {adv.reason}", level=level))
        if adv.stale and not self._stale_logged:
            self.rec.log("events", rr.TextLog(f"stale: {adv.reason}", level="WARN"))
        self._stale_logged = bool(adv.stale)

    def close(self) -> None:
        self.rec.flush()
        self.rec.disconnect()
