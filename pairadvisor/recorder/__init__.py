"""rerun recordings: fed with what the loop saw and the advisor decided; it decides nothing.

Timelines: ``telemetry`` (the advisor's clock, unix time) and ``cycle`` (advisory cycle number).
rerun's 2D views point y down, so every 2D entity is logged as (x, -y): north (the map) and
"ahead of vehicle 1" (the paper's plane) are up on the screen. Readers undo the sign.

- ``world/`` (a 2D map, east right, north up, metres in the run's tangent plane):
  ``vehicle{id}`` position and label, ``vehicle{id}/heading`` (3 s of flight), ``vehicle{id}/
  track/{k}`` (the track, one segment of ``TRACK_EVERY`` cycles each: a recording grows
  linearly), ``vehicle{id}/required_miss`` (the required-miss circle), ``predicted/{S}`` both
  vehicles' predicted paths under each strategy S with roll-in (the chosen one drawn wide);
- ``relative/`` (the paper's plane for the current θ, ω and speed ratio ν, units of R1):
  ``regions`` (each start coloured by its optimal strategy, a paler shade where the slower
  vehicle switches to straight flight), ``legend``, ``title`` (θ0, ω, ν), ``zero_range_rate``,
  ``curves/{rr-ll,rl-ll,rl-rr}`` and ``triple`` (ν = 1 only: equal-speed theory), ``pair``
  (the pair's relative position);
- ``advisory/``: ``miss/{S}`` predicted miss each strategy would give and ``miss/chosen``,
  ``ideal/{S}`` (instant turns), ``range``, ``time/to_cpa``, ``time/last_moment`` (s),
  ``state`` (0 clear, 1 traffic, 2 resolution, 3 clear of conflict);
- ``commands/vehicle{id}/{commanded,flown}``: bank (deg) or yaw rate (deg/s);
- ``link/vehicle{id}/{rate_hz,state_age_s}``, ``link/{malformed,foreign}``;
- ``events``: engage, switch, tie-break, release, stale data, with the reason.
"""

from __future__ import annotations

import math
import os
import threading
from dataclasses import dataclass, field
from pathlib import Path

# rerun's own lines on a failed file write are left out: the loop says it once
os.environ.setdefault("RUST_LOG", "warn,re_log_encoding::rrd=off,re_sdk::recording_stream=off")

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from advisor.physical.advisory import Advisory, AlertState
from advisor.physical.fleet import FleetAdvisory
from advisor.physical.paths import strategy_paths, switch_position

from .failure import FREE_MIN_BYTES, RecordingError, cannot_write, free_bytes
from .plane import (
    DIAGRAM_GRID,
    DIAGRAM_GRID_UNEQUAL,
    STRATEGY_COLORS,
    annotation_context,
    blueprint,
    diagram_blueprint,
    diagram_title,
    log_diagram,
    region_class_ids,
)

STATE_CODE = {
    AlertState.CLEAR: 0,
    AlertState.TRAFFIC: 1,
    AlertState.RESOLUTION: 2,
    AlertState.CLEAR_OF_CONFLICT: 3,
}
VEHICLE_COLORS = [(66, 135, 245), (245, 130, 48)]
OTHER_COLOR = (180, 180, 180)  # a vehicle outside the most urgent pair
TRACK_EVERY = 10  # cycles between track segments (each logs only its own points, once)
CLOSE_TIMEOUT_S = 30.0  # the final flush waits at most this long (a viewer may be slow)
ABANDON_TIMEOUT_S = 2.0  # a failed recording's disconnect is waited for this long
FLUSH_EVERY_S = 1.0  # the file is flushed this often (advisor clock): a failed write shows
DIAGRAM_EVERY_S = 1.0  # the relative plane is recomputed at most this often...
DIAGRAM_DTHETA = math.radians(2.0)  # ...and only when θ or ω moved this much
DIAGRAM_DNU = 0.02  # ...or the speed ratio by this fraction


@dataclass
class LinkStats:
    """What the loop knows of the link at a cycle (plain data for the recorder)."""

    rate_hz: dict[int, float] = field(default_factory=dict)
    malformed: int = 0
    foreign: int = 0


class Recorder:
    """One rerun recording. ``path`` is always written; ``spawn`` / ``connect_url`` also stream
    to a viewer (rerun's usual choices)."""

    def __init__(
        self,
        path: str | Path | None = None,
        *,
        application_id: str = "pairadvisor",
        spawn: bool = False,
        connect_url: str | None = None,
        recording_name: str = "",
        layout: rrb.Blueprint | None = None,
    ):
        self.rec = rr.RecordingStream(application_id)
        self.rec.set_log_time_enabled(False)  # deterministic, and smaller
        sinks: list = []
        self.path = None if path is None else Path(path)
        if self.path is not None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            sinks.append(rr.FileSink(str(self.path)))
        if spawn:
            self.rec.spawn(connect=False)
            sinks.append(rr.GrpcSink())
        if connect_url is not None:
            sinks.append(rr.GrpcSink(connect_url or None))
        if sinks:
            self.rec.set_sinks(*sinks, default_blueprint=layout or blueprint())
        if recording_name:
            self.rec.send_recording_name(recording_name)
        self.rec.log("relative", annotation_context(), static=True)
        self.tracks: dict[int, list[list[float]]] = {}  # by id: the points since the last log
        self._segments: dict[int, int] = {}  # by id: the last track segment logged
        self._stale = False
        self._diagram_key: tuple[float, float, float] | None = None
        self._diagram_time = -math.inf
        self._paths_key = None
        self._flushed_at: float | None = None  # the advisor's clock at the last flush, s
        self.failed = False  # a write failed: rerun's writer is gone

    # --- per cycle ---------------------------------------------------------------------

    def cycle(
        self,
        now: float,
        cycle: int,
        adv: Advisory,
        states,
        required_miss_m: float,
        latency_s: float,
        link: LinkStats | None = None,
    ) -> None:
        """Log one advisory cycle at ``now`` (the advisor's clock, unix s) as cycle number
        ``cycle``: the advisory ``adv``, the vehicles' ``states`` as the advisor saw them, the
        ``required_miss_m`` circle, the paths predicted from ``latency_s`` on, and the ``link``
        statistics."""
        rec = self.rec
        rec.set_time("telemetry", timestamp=now)
        rec.set_time("cycle", sequence=cycle)
        self._world(adv, cycle, required_miss_m, latency_s)
        self._relative(adv, now)
        self._advisory(adv)
        self._commands(adv, states)
        if link is not None:
            for st in states:
                rec.log(
                    f"link/vehicle{st.sysid}/rate_hz", rr.Scalars(link.rate_hz.get(st.sysid, 0.0))
                )
                rec.log(f"link/vehicle{st.sysid}/state_age_s", rr.Scalars(now - st.time_s))
            rec.log("link/malformed", rr.Scalars(link.malformed))
            rec.log("link/foreign", rr.Scalars(link.foreign))
        for e in adv.events:
            warn = ("engage", "switch", "tie-break", "stale", "non_compliant", "third_party")
            level = "WARN" if e in warn else "INFO"
            rec.log("events", rr.TextLog(f"{e}: {adv.reason}", level=level))
        if adv.stale and not self._stale and "stale" not in adv.events:
            rec.log("events", rr.TextLog(f"stale data: {adv.reason}", level="WARN"))
        if adv.error:
            rec.log("events", rr.TextLog(f"error: {adv.error}", level="ERROR"))
        self._stale = bool(adv.stale)
        self._flush_due(now)

    def _flush_due(self, now: float) -> None:
        """Flush the file every ``FLUSH_EVERY_S`` of the advisor's clock ``now`` (s), so that a
        write that fails is known. Raises ``RecordingError`` when it has failed."""
        if self.path is None:
            return
        if self._flushed_at is not None and now - self._flushed_at < FLUSH_EVERY_S:
            return
        self._flushed_at = now
        free = free_bytes(self.path)
        if free is not None and free < FREE_MIN_BYTES:  # stop before rerun's writer fails
            raise RecordingError(
                f"cannot write {self.path} (no space left on device: {free / 1e6:.2f} MB free)"
            )
        try:
            self.rec.flush(timeout_sec=5.0)
        except RuntimeError as e:
            self.failed = True
            raise RecordingError(cannot_write(self.path, e)) from None

    def _world(self, adv: Advisory, cycle: int, required: float, latency: float) -> None:
        rec = self.rec
        ring = np.linspace(0.0, 2.0 * math.pi, 49)
        for i, tr in enumerate(sorted(adv.tracks, key=lambda t: t.sysid)):
            color = VEHICLE_COLORS[i % 2]
            p = [tr.east_m, -tr.north_m]  # rerun's 2D y points down: north up
            path = self.tracks.setdefault(tr.sysid, [])  # the points not logged yet
            path.append(p)
            base = f"world/vehicle{tr.sysid}"
            rec.log(base, rr.Points2D([p], labels=[str(tr.sysid)], colors=[color], radii=[2.5]))
            vec = [
                3.0 * tr.speed_mps * math.sin(tr.course),
                -3.0 * tr.speed_mps * math.cos(tr.course),
            ]
            rec.log(f"{base}/heading", rr.Arrows2D(origins=[p], vectors=[vec], colors=[color]))
            circle = np.c_[p[0] + required * np.sin(ring), p[1] - required * np.cos(ring)]
            rec.log(f"{base}/required_miss", rr.LineStrips2D([circle], colors=[(120, 120, 120)]))
            if len(path) > 1 and cycle % TRACK_EVERY == 0:  # only the new points, each once
                k = self._segments[tr.sysid] = self._segments.get(tr.sysid, -1) + 1
                strip = rr.LineStrips2D([np.array(path)], colors=[color])
                rec.log(f"{base}/track/{k}", strip)
                del path[:-1]  # the last point starts the next segment: one line on the map
        # predicted paths: recomputed when the advisory changes (strategy, state) or each second
        key = (adv.state, adv.strategy, int(adv.time_s))
        if adv.outcomes and adv.tracks and key != self._paths_key:
            self._paths_key = key
            ref, other = adv.tracks
            t_eff = adv.time_s + latency
            a, b = ref.at(t_eff), other.at(t_eff)
            for s, o in adv.outcomes.items():
                if o.predicted_time_s is None:
                    rec.log(f"world/predicted/{s.value}", rr.Clear(recursive=False))
                    continue
                paths = strategy_paths(
                    a, b, s, o.predicted_time_s + 2.0, plan=o.straight,
                    straight_sysid=adv.straight_sysid,
                )  # fmt: skip
                strips = [np.c_[e, -n] for n, e in paths.values()]
                chosen = s is adv.strategy
                self._switch_point(s, o.straight, a, b, chosen)
                rec.log(
                    f"world/predicted/{s.value}",
                    rr.LineStrips2D(
                        strips,
                        colors=[STRATEGY_COLORS[s]] * 2,
                        radii=[1.2 if chosen else 0.4] * 2,
                        labels=[s.value, ""] if chosen else None,
                    ),
                )

    def _switch_point(self, s, plan, a, b, chosen: bool) -> None:
        """The point on strategy ``s``'s predicted path where its ``plan`` sends the slower
        vehicle straight (cleared when there is none); tracks ``a``, ``b`` at the effect time."""
        path = f"world/predicted/{s.value}/straight_from"
        if plan is None:
            self.rec.log(path, rr.Clear(recursive=False))
            return
        n, e = switch_position(a, b, s, plan)
        label = f"V{plan.sysid} straight" if chosen else None
        self.rec.log(
            path,
            rr.Points2D([[e, -n]], colors=[STRATEGY_COLORS[s]], radii=[3.0], labels=label),
        )

    def _relative(self, adv: Advisory, now: float) -> None:
        pair = adv.nondimensional
        if pair is None:
            return
        rec = self.rec
        rec.log(
            "relative/pair",
            rr.Points2D(
                [[pair.x, -pair.y]], labels=["vehicle 2"], radii=[0.06], colors=[(255, 255, 255)]
            ),
        )
        nu = pair.speed_ratio
        key = (pair.theta, pair.omega, nu)
        old = self._diagram_key
        moved = (
            old is None
            or abs(key[0] - old[0]) > DIAGRAM_DTHETA
            or abs(key[1] / old[1] - 1) > 0.02
            or abs(key[2] - old[2]) > DIAGRAM_DNU * abs(old[2])
            or (key[2] == 1.0) != (old[2] == 1.0)
        )
        if not moved or now - self._diagram_time < DIAGRAM_EVERY_S:
            return
        self._diagram_key, self._diagram_time = key, now
        log_diagram(
            rec,
            pair.theta,
            pair.omega,
            speed_ratio=nu,
            around=(pair.x, pair.y),
            n=DIAGRAM_GRID if nu == 1.0 else DIAGRAM_GRID_UNEQUAL,
        )

    def _advisory(self, adv: Advisory) -> None:
        rec = self.rec
        for s, o in adv.outcomes.items():
            if o.predicted_miss_m is not None:
                rec.log(f"advisory/miss/{s.value}", rr.Scalars(o.predicted_miss_m))
            if o.ideal_miss_m is not None:
                rec.log(f"advisory/ideal/{s.value}", rr.Scalars(o.ideal_miss_m))
        if adv.predicted_miss_m is not None:
            rec.log("advisory/miss/chosen", rr.Scalars(adv.predicted_miss_m))
        chosen = adv.outcomes.get(adv.strategy) if adv.strategy is not None else None
        if chosen is not None and chosen.miss_partner_straight_m is not None:
            # issue 11: what the chosen strategy leaves if the partner does nothing
            rec.log("advisory/miss/partner_straight", rr.Scalars(chosen.miss_partner_straight_m))
        if adv.alone is not None and adv.alone.miss_m is not None:
            rec.log("advisory/miss/one_sided", rr.Scalars(adv.alone.miss_m))
        for name, v in (
            ("range", adv.range_m),
            ("time/to_cpa", adv.time_to_cpa_s),
            ("time/last_moment", adv.last_moment_s),
        ):
            if v is not None and math.isfinite(v):
                rec.log(f"advisory/{name}", rr.Scalars(v))
        rec.log("advisory/state", rr.Scalars(STATE_CODE[adv.state]))

    def _commands(self, adv: Advisory, states) -> None:
        rec = self.rec
        for st in states:
            base = f"commands/vehicle{st.sysid}"
            c = adv.commands.get(st.sysid)
            if c is not None:
                rec.log(f"{base}/commanded", rr.Scalars(math.degrees(c.value)))
            flown = st.roll_rad if st.roll_rad is not None else st.yaw_rate_rps
            if flown is not None:
                rec.log(f"{base}/flown", rr.Scalars(math.degrees(flown)))

    def fleet(self, fleet: FleetAdvisory) -> None:
        """From the ``fleet`` advisory: every pair's alerting state and range
        (``pairs/A-B/…``), its events, and the vehicles outside the most urgent pair on the map
        (more than two vehicles)."""
        rec, primary = self.rec, fleet.primary
        seen = {t.sysid for t in (primary.tracks if primary is not None else ())}
        for p in fleet.order:
            adv = fleet.pairs[p]
            base = f"pairs/{p[0]}-{p[1]}"
            rec.log(f"{base}/state", rr.Scalars(STATE_CODE[adv.state]))
            if adv.range_m is not None and math.isfinite(adv.range_m):
                rec.log(f"{base}/range", rr.Scalars(adv.range_m))
            if adv is not primary:
                for e in adv.events:
                    rec.log("events", rr.TextLog(f"{p[0]}-{p[1]} {e}: {adv.reason}", level="WARN"))
            for tr in adv.tracks:
                if tr.sysid in seen:
                    continue
                seen.add(tr.sysid)
                pt = [tr.east_m, -tr.north_m]
                rec.log(
                    f"world/vehicle{tr.sysid}",
                    rr.Points2D([pt], labels=[str(tr.sysid)], colors=[OTHER_COLOR], radii=[2.5]),
                )

    def close(self) -> None:
        """Flush everything to the file (and viewer) and end the recording. Raises
        ``RecordingError`` when the file could not be written to the end (it is ended all
        the same)."""
        try:
            self.rec.flush(timeout_sec=CLOSE_TIMEOUT_S)
        except RuntimeError as e:
            self.failed = True
            raise RecordingError(cannot_write(self.path, e)) from None
        finally:
            self.abandon()

    def abandon(self) -> None:
        """End the recording. After a failed write rerun's disconnect may wait for ever: it is
        given ``ABANDON_TIMEOUT_S`` in a thread, then rerun's exit handler is unregistered."""
        if not self.failed:
            self.rec.disconnect()
            return
        t = threading.Thread(target=self.rec.disconnect, daemon=True)
        t.start()
        t.join(ABANDON_TIMEOUT_S)
        if t.is_alive():
            rr.unregister_shutdown()


#: The recorder's names, the paper's plane (``plane``) included.
__all__ = [
    "DIAGRAM_GRID",
    "DIAGRAM_GRID_UNEQUAL",
    "STRATEGY_COLORS",
    "LinkStats",
    "Recorder",
    "RecordingError",
    "blueprint",
    "diagram_blueprint",
    "diagram_title",
    "log_diagram",
    "region_class_ids",
]
