"""rerun recordings: fed with what the loop saw and the advisor decided; it decides nothing.

Timelines: ``telemetry`` (the advisor's clock, unix time), ``flight_time`` (seconds since the
first cycle, or since ``Recorder.start_s`` when the run knows its start: the console's "t ="),
``cycle`` (advisory cycle number) and ``engagement`` (seconds since the first engagement, from
there on: the layout opens on it, so the viewer opens at the engagement; rerun 0.41's
blueprint cannot place the time cursor). rerun's 2D y points down: every 2D entity is logged
as (x, -y), north (the map) and "ahead of vehicle 1" (the plane) up; readers undo the sign.

Compact: ~8-10 log calls a cycle (several series per entity, named once, static), chunks batched
by rerun over ``BATCH_TICK_S`` (a file flush every ``FLUSH_WALL_S`` of wall time), the diagram
computed off the cycle (``diagram_worker``).

- ``summary``: the headline (markdown, one line per encounter: ``headline``);
- ``world/`` (the map, ``world``): ``vehicle{id}`` (its Transform3D and heading arrow; static
  ``dot`` and ``required_miss`` circle under it), ``tracks/vehicle{id}/{k}`` (segments of
  ``TRACK_EVERY`` cycles), ``predicted/{S}`` (both vehicles' paths under each strategy S, the
  chosen one wide), ``predicted/{S}/straight_from``, ``predicted/names`` (the legend);
- ``geo/``: ``vehicles`` (GeoPoints, WGS-84) and ``tracks/vehicle{id}/{k}`` (GeoLineStrings);
- ``relative/`` (the paper's plane, ``plane``): ``regions``, ``legend``, ``title``,
  ``zero_range_rate``, ``curves/…``, ``triple``, ``pair``;
- ``advisory/``: ``miss/strategies`` (series RR, LL, RL, LR and their ideal, instant-turn
  values), ``miss/advised`` (chosen, partner straight, one-sided), ``range``, ``time`` (to CPA,
  to the last moment, s), ``state`` (0 clear, 1 traffic, 2 resolution, 3 clear of conflict),
  ``state_name`` (a StateChange on each change), ``words`` (the advisory in words, on change);
- ``commands`` (series V{id} commanded, V{id} flown: bank deg or yaw rate deg/s);
- ``link/vehicles`` (V{id} rate (Hz), V{id} state age (s)), ``link/counts`` (malformed,
  foreign; on change);
- ``events``: engage, switch, tie-break, release, stale data, with the reason.
"""

from __future__ import annotations

import math
import os
import threading
import time
from dataclasses import dataclass, field
from datetime import timedelta
from pathlib import Path

# rerun's own lines on a failed file write are left out: the loop says it once
os.environ.setdefault("RUST_LOG", "warn,re_log_encoding::rrd=off,re_sdk::recording_stream=off")

import rerun as rr
import rerun.blueprint as rrb

from advisor.physical.advisory import Advisory, AlertState
from advisor.physical.fleet import FleetAdvisory

from . import layout, series
from .diagram_worker import DiagramWorker
from .failure import FREE_MIN_BYTES, RecordingError, cannot_write, free_bytes
from .headline import STATE_WORDS, Headline
from .layout import Story, blueprint
from .plane import (
    DIAGRAM_GRID,
    DIAGRAM_GRID_UNEQUAL,
    STRATEGY_COLORS,
    annotation_context,
    diagram_blueprint,
    diagram_title,
    log_diagram,
    region_class_ids,
)
from .series import STATE_CODE, value
from .world import TRACK_EVERY, World

CLOSE_TIMEOUT_S = 30.0  # the final flush waits at most this long (a viewer may be slow)
ABANDON_TIMEOUT_S = 2.0  # a failed recording's disconnect is waited for this long
FREE_EVERY_S = 1.0  # the free space is checked this often (advisor clock)...
FLUSH_WALL_S = 5.0  # ...and the file flushed this often (wall clock): a failed write shows
FLUSH_ADVISOR_S = 10.0  # ...or this often of the advisor's clock (a lockstep run is fast)
BATCH_TICK_S = 10.0  # rerun's batcher gathers rows this long into one chunk (file only)...
BATCH_TICK_LIVE_S = 1.0  # ...and this long when a viewer watches live
BATCH_BYTES = 4 << 20  # or this many bytes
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
    to a viewer (rerun's usual choices). ``layout`` replaces the flight's default blueprint
    (which then stays as given); ``recording_name`` names the recording; ``application_id``
    is rerun's."""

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
        live = spawn or connect_url is not None
        tick = BATCH_TICK_LIVE_S if live else BATCH_TICK_S
        batcher = rr.ChunkBatcherConfig(
            flush_tick=timedelta(seconds=tick), flush_num_bytes=BATCH_BYTES
        )
        self.rec = rr.RecordingStream(application_id, batcher_config=batcher)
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
        self._fixed_layout = layout is not None
        if sinks:
            self.rec.set_sinks(*sinks, default_blueprint=layout or blueprint())
        if recording_name:
            self.rec.send_recording_name(recording_name)
        self.rec.log("relative", annotation_context(), static=True)
        series.styles(self.rec)
        self.world = World(self.rec)
        self.headline = Headline(self.rec)
        self.diagrams = DiagramWorker(self.rec)
        self.story = Story(live=live)
        self.start_s: float | None = None  # the run's start (advisor clock, s): flight_time 0
        self._stale = False
        self._state: AlertState | None = None
        self._counts: tuple[int, int] | None = None
        self._sysids: tuple[int, ...] = ()
        self._diagram_key: tuple[float, float, float] | None = None
        self._diagram_time = -math.inf
        self._free_at: float | None = None  # the advisor's clock at the last free-space check
        self._flushed_wall = time.monotonic()
        self._flushed_adv = -math.inf  # the advisor's clock at the last flush, s
        self.failed = False  # a write failed: rerun's writer is gone

    def _vehicle_styles(self, sysids: tuple[int, ...]) -> None:
        """The per-vehicle series' names for the vehicles ``sysids`` (static, once per pair)."""
        if sysids == self._sysids:
            return
        self._sysids = sysids
        cmd = [f"V{s} {k}" for s in sysids for k in ("commanded", "flown")]
        self.rec.log("commands", rr.SeriesLines(names=cmd), static=True)
        link = [f"V{s} rate (Hz)" for s in sysids] + [f"V{s} state age (s)" for s in sysids]
        self.rec.log("link/vehicles", rr.SeriesLines(names=link), static=True)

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
        if self.start_s is None:
            self.start_s = now
        flight = now - self.start_s
        rec.set_time("telemetry", timestamp=now)
        rec.set_time("cycle", sequence=cycle)
        rec.set_time("flight_time", duration=flight)
        self._times = {
            "telemetry": ("timestamp", now),
            "cycle": ("sequence", cycle),
            "flight_time": ("duration", flight),
        }
        self._story(adv, flight)
        if self.story.engaged_s is not None:
            since = flight - self.story.engaged_s
            rec.set_time("engagement", duration=since)
            self._times["engagement"] = ("duration", since)
        self.world.vehicles(adv, cycle, required_miss_m)
        self.world.geo(states)
        self.world.predicted(adv, latency_s)
        self._relative(adv, now)
        series.advisory(self.rec, adv)
        self._commands(adv, states)
        if link is not None:
            self._link(now, states, link)
        self._events(adv)
        self.headline.cycle(adv, flight)
        self._flush_due(now)

    def _story(self, adv: Advisory, flight: float) -> None:
        """Where the story is: at an engagement the map's extent starts from the pair, the
        layout is sent again (zoomed, the engagement selected) and at the release once more."""
        if "engage" in adv.events and self.story.engaged_s is None:
            self.story.engaged_s = flight
            pts = [[t.east_m, -t.north_m] for t in adv.tracks]
            if pts:
                xs, ys = [p[0] for p in pts], [p[1] for p in pts]
                self.world.extent = [min(xs), max(xs), min(ys), max(ys)]
                self.world.growing = True
            if adv.nondimensional is not None:
                nd = adv.nondimensional
                self.story.title = diagram_title(nd.theta, nd.omega, nd.speed_ratio)
            self._diagram_key, self._diagram_time = None, -math.inf  # a diagram at the engagement
            self.rec.set_time("engagement", duration=0.0)
            self.world.approach()
        elif "release" in adv.events and self.story.released_s is None:
            self.story.released_s = flight
            self.world.growing = False
            self._send_layout()

    def _send_layout(self) -> None:
        """The default layout, told the story so far (unless a layout was given)."""
        if self._fixed_layout:
            return
        self.story.extent = self.world.extent
        layout.send(self.rec, self.story)

    def _events(self, adv: Advisory) -> None:
        """The advisory's events (and stale data, errors) as text, with the reason; the
        alerting state named when it changes."""
        rec = self.rec
        if adv.state is not self._state:
            self._state = adv.state
            rec.log("advisory/state_name", rr.StateChange(state=STATE_WORDS[adv.state]))
            if "engage" in adv.events:
                self._send_layout()
        for e in adv.events:
            warn = ("engage", "switch", "tie-break", "stale", "non_compliant", "third_party")
            level = "WARN" if e in warn else "INFO"
            rec.log("events", rr.TextLog(f"{e}: {adv.reason}", level=level))
        if adv.stale and not self._stale and "stale" not in adv.events:
            rec.log("events", rr.TextLog(f"stale data: {adv.reason}", level="WARN"))
        if adv.error:
            rec.log("events", rr.TextLog(f"error: {adv.error}", level="ERROR"))
        self._stale = bool(adv.stale)

    def _link(self, now: float, states, link: LinkStats) -> None:
        """The ``link`` statistics at ``now``: rates and state ages of the ``states``' vehicles
        (one call), the counters when they change."""
        ids = tuple(st.sysid for st in states)
        self._vehicle_styles(ids)
        vals = [link.rate_hz.get(s, 0.0) for s in ids] + [now - st.time_s for st in states]
        self.rec.log("link/vehicles", rr.Scalars(vals))
        counts = (link.malformed, link.foreign)
        if counts != self._counts:
            self._counts = counts
            self.rec.log("link/counts", rr.Scalars(list(counts)))

    def _flush_due(self, now: float) -> None:
        """Check the free space every ``FREE_EVERY_S`` of the advisor's clock ``now`` (s) and
        flush the file every ``FLUSH_WALL_S`` of wall time or ``FLUSH_ADVISOR_S`` of the
        advisor's clock (a lockstep run covers minutes in seconds), so that a write that fails
        is known. Raises ``RecordingError`` when it has failed."""
        if self.path is None:
            return
        if self._free_at is not None and now - self._free_at < FREE_EVERY_S:
            return
        self._free_at = now
        wall_due = time.monotonic() - self._flushed_wall >= FLUSH_WALL_S
        self._check_space()
        if not wall_due and now - self._flushed_adv < FLUSH_ADVISOR_S:
            return
        self._flushed_wall, self._flushed_adv = time.monotonic(), now
        self.sync()

    def _check_space(self) -> None:
        """``RecordingError`` below ``FREE_MIN_BYTES`` free: before rerun's writer fails."""
        free = free_bytes(self.path)
        if free is not None and free < FREE_MIN_BYTES:
            raise RecordingError(
                f"cannot write {self.path} (no space left on device: {free / 1e6:.2f} MB free)"
            )

    def sync(self) -> None:
        """Everything logged so far to the file now, the space checked first (the loop asks
        at its end). Raises ``RecordingError`` when it cannot be written."""
        if self.path is None:
            return
        self._check_space()
        try:
            self.rec.flush(timeout_sec=5.0)
        except RuntimeError as e:
            self.failed = True
            raise RecordingError(cannot_write(self.path, e)) from None

    def _relative(self, adv: Advisory, now: float) -> None:
        """The pair on the paper's plane; a new diagram asked of the worker (never waited for)
        when θ, ω or ν moved enough and a second has passed (``now``, s)."""
        pair = adv.nondimensional
        if pair is None:
            return
        self.rec.log(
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
        times = getattr(self, "_times", {"telemetry": ("timestamp", now)})
        self.diagrams.request(dict(times), pair.theta, pair.omega, nu, (pair.x, pair.y))

    def _commands(self, adv: Advisory, states) -> None:
        """Each vehicle's command and what it flies (bank in deg, or yaw rate in deg/s), one
        call: V{id} commanded (NaN when none), V{id} flown."""
        ids = tuple(st.sysid for st in states)
        self._vehicle_styles(ids)
        vals = []
        for st in states:
            c = adv.commands.get(st.sysid)
            flown = st.roll_rad if st.roll_rad is not None else st.yaw_rate_rps
            vals += [value(None if c is None else math.degrees(c.value))]
            vals += [value(None if flown is None else math.degrees(flown))]
        if vals:
            self.rec.log("commands", rr.Scalars(vals))

    def fleet(self, fleet: FleetAdvisory) -> None:
        """From the ``fleet`` advisory: every pair's alerting state and range
        (``pairs/A-B/…``), its events, and the vehicles outside the most urgent pair on the map
        (more than two vehicles)."""
        rec, primary = self.rec, fleet.primary
        seen = {t.sysid for t in (primary.tracks if primary is not None else ())}
        for p in fleet.order:
            adv = fleet.pairs[p]
            base = f"pairs/{p[0]}-{p[1]}"
            rng = value(adv.range_m)
            rec.log(base, rr.Scalars([STATE_CODE[adv.state], rng]))
            if adv is not primary:
                for e in adv.events:
                    rec.log("events", rr.TextLog(f"{p[0]}-{p[1]} {e}: {adv.reason}", level="WARN"))
        self.world.others(fleet, seen)

    def close(self) -> None:
        """Draw the pending diagram, write the final headline and layout, flush everything to
        the file (and viewer) and end the recording. Raises ``RecordingError`` when the file
        could not be written to the end (it is ended all the same)."""
        try:
            self.diagrams.close(CLOSE_TIMEOUT_S)
            if not self.failed and self.start_s is not None:  # a flight was recorded
                self.headline.log_final()
                if self.story.engaged_s is not None:
                    self._send_layout()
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
    "TRACK_EVERY",
    "LinkStats",
    "Recorder",
    "RecordingError",
    "blueprint",
    "diagram_blueprint",
    "diagram_title",
    "log_diagram",
    "region_class_ids",
]
