"""The map on a recording: ``world/`` (the run's tangent plane, east right, north up, metres)
and ``geo/`` (the same vehicles on rerun's map view, WGS-84 from the states' own lat/lon).

Few log calls per cycle: each vehicle is one call (``world/vehicle{id}``: its Transform3D,
i.e. where it is, and its heading arrow), under which its dot, label and required-miss circle
are static (logged once, moved by the transform); both vehicles on the geographic view are one
call (``geo/vehicles``). Tracks are segments of ``TRACK_EVERY`` cycles, each logged once (a
recording grows linearly). Predicted paths are logged when the advisory changes or each second.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np
import rerun as rr

from advisor.physical.paths import strategy_paths, switch_position

from .plane import STRATEGY_COLORS

VEHICLE_COLORS = [(66, 135, 245), (245, 130, 48)]
OTHER_COLOR = (180, 180, 180)  # a vehicle outside the most urgent pair
TRACK_EVERY = 30  # cycles between track segments (each logs only its own points, once)
GEO_EVERY = 4  # track segments per geographic segment (each entity costs the file an index)
PATH_WIDE = rr.Radius.ui_points(3.5)  # the chosen strategy's predicted paths (screen points)
PATH_THIN = rr.Radius.ui_points(1.5)  # the other strategies'
CIRCLE_POINTS = 49
APPROACH_POINTS = 300  # the last cycles' points kept, drawn again at the engagement (30 s)


class World:
    """The map's state between cycles (what is static already, the track points not logged).

    :param rec: the recording stream it logs on.
    """

    def __init__(self, rec: rr.RecordingStream):
        self.rec = rec
        self.tracks: dict[int, list[list[float]]] = {}  # by id: local points since the last log
        self.geo_tracks: dict[int, list[list[float]]] = {}  # by id: (lat, lon) deg, the same
        self._segments: dict[int, int] = {}  # by id: the last track segment logged
        self._recent: dict[int, deque] = {}  # by id: the last APPROACH_POINTS points
        self._static: dict[int, float] = {}  # by id: the required miss its circle was drawn for
        self._paths_key = None
        self._geo_colors: list | None = None
        self.extent: list[float] | None = None  # [xmin, xmax, ymin, ymax] seen since engage
        self.growing = False  # the extent grows (from the engagement to the release)

    def vehicles(self, adv, cycle: int, required: float) -> None:
        """Each vehicle of ``adv.tracks`` at this ``cycle``: one call (where it is, its heading
        for 3 s of flight), its static dot and ``required`` miss circle (m) drawn once."""
        rec = self.rec
        for i, tr in enumerate(sorted(adv.tracks, key=lambda t: t.sysid)):
            color = VEHICLE_COLORS[i % 2]
            base = f"world/vehicle{tr.sysid}"
            if self._static.get(tr.sysid) != required:
                self._static[tr.sysid] = required
                self._draw_static(base, tr.sysid, color, required)
            p = [tr.east_m, -tr.north_m]  # rerun's 2D y points down: north up
            vec = [
                3.0 * tr.speed_mps * math.sin(tr.course),
                -3.0 * tr.speed_mps * math.cos(tr.course),
            ]
            rec.log(  # the arrow's colour is static (below): only what moves, each cycle
                base,
                rr.Transform3D(translation=[p[0], p[1], 0.0]),
                rr.Arrows2D.from_fields(vectors=[vec]),
            )
            self._track(tr.sysid, p, cycle, color)
            if self.growing and self.extent is not None:
                e = self.extent
                self.extent = [min(e[0], p[0]), max(e[1], p[0]), min(e[2], p[1]), max(e[3], p[1])]

    def _draw_static(self, base: str, sysid: int, color, required: float) -> None:
        """Vehicle ``sysid``'s dot and label (``color``) and its ``required`` miss circle (m),
        static under ``base``: its transform moves them."""
        ring = np.linspace(0.0, 2.0 * math.pi, CIRCLE_POINTS)
        self.rec.log(base, rr.Arrows2D.from_fields(colors=[color]), static=True)
        self.rec.log(
            f"{base}/dot",
            rr.Points2D([[0.0, 0.0]], labels=[f"V{sysid}"], colors=[color], radii=[2.5]),
            static=True,
        )
        circle = np.c_[required * np.sin(ring), -required * np.cos(ring)]
        self.rec.log(
            f"{base}/required_miss",
            rr.LineStrips2D([circle], colors=[(120, 120, 120)]),
            static=True,
        )

    def _track(self, sysid: int, p: list[float], cycle: int, color) -> None:
        """Point ``p`` onto vehicle ``sysid``'s track; every ``TRACK_EVERY`` cycles the points
        since the last segment are logged once, as ``world/tracks/vehicle{id}/{k}``."""
        path = self.tracks.setdefault(sysid, [])
        path.append(p)
        self._recent.setdefault(sysid, deque(maxlen=APPROACH_POINTS)).append(p)
        if len(path) > 1 and cycle % TRACK_EVERY == 0:
            k = self._segments[sysid] = self._segments.get(sysid, -1) + 1
            strip = rr.LineStrips2D([np.array(path)], colors=[color])
            self.rec.log(f"world/tracks/vehicle{sysid}/{k}", strip)
            del path[:-1]  # the last point starts the next segment: one line on the map
            geo = self.geo_tracks.get(sysid, [])
            if len(geo) > 1 and k % GEO_EVERY == GEO_EVERY - 1:  # fewer, longer segments
                self.rec.log(
                    f"geo/tracks/vehicle{sysid}/{k}",
                    rr.GeoLineStrings(lat_lon=[geo], colors=[color], radii=rr.Radius.ui_points(2)),
                )
                del geo[:-1]

    def approach(self) -> None:
        """At the engagement: each vehicle's last ``APPROACH_POINTS`` points as one strip
        (``world/tracks/vehicle{id}/approach``), so that the ``engagement`` timeline, which
        starts there, shows how the pair came together."""
        for i, (sysid, pts) in enumerate(sorted(self._recent.items())):
            if len(pts) > 1:
                self.rec.log(
                    f"world/tracks/vehicle{sysid}/approach",
                    rr.LineStrips2D([np.array(pts)], colors=[VEHICLE_COLORS[i % 2]]),
                )

    def geo(self, states) -> None:
        """Both vehicles' WGS-84 positions (from their ``states``: lat, lon in rad) on the
        geographic view, one call; their points are kept for the geographic track."""
        pts, colors = [], []
        for i, st in enumerate(sorted(states, key=lambda s: s.sysid)):
            lat, lon = getattr(st, "lat_rad", None), getattr(st, "lon_rad", None)
            if lat is None or lon is None or not (math.isfinite(lat) and math.isfinite(lon)):
                continue
            ll = [math.degrees(lat), math.degrees(lon)]
            pts.append(ll)
            colors.append(VEHICLE_COLORS[i % 2])
            self.geo_tracks.setdefault(st.sysid, []).append(ll)
        if not pts:
            return
        if colors != self._geo_colors:  # static: each cycle logs only the positions
            self._geo_colors = colors
            self.rec.log(
                "geo/vehicles",
                rr.GeoPoints.from_fields(colors=colors, radii=rr.Radius.ui_points(6)),
                static=True,
            )
        self.rec.log("geo/vehicles", rr.GeoPoints.from_fields(positions=pts))

    def predicted(self, adv, latency: float) -> None:
        """Both vehicles' predicted paths under each strategy of ``adv`` (the chosen one wide),
        from the effect time ``latency`` (s) on: logged when the advisory changes, or each
        second."""
        key = (adv.state, adv.strategy, int(adv.time_s))
        if not adv.outcomes or not adv.tracks or key == self._paths_key:
            return
        self._paths_key = key
        ref, other = adv.tracks
        t_eff = adv.time_s + latency
        a, b = ref.at(t_eff), other.at(t_eff)
        ends, end_colors, end_labels = [], [], []
        for s, o in adv.outcomes.items():
            if o.predicted_time_s is None:
                self.rec.log(f"world/predicted/{s.value}", rr.Clear(recursive=False))
                continue
            paths = strategy_paths(
                a, b, s, o.predicted_time_s + 2.0, plan=o.straight,
                straight_sysid=adv.straight_sysid,
            )  # fmt: skip
            strips = [np.c_[e, -n] for n, e in paths.values()]
            chosen = s is adv.strategy
            self._switch_point(s, o.straight, a, b, chosen)
            self.rec.log(
                f"world/predicted/{s.value}",
                rr.LineStrips2D(
                    strips,
                    colors=[STRATEGY_COLORS[s]] * 2,
                    radii=[PATH_WIDE if chosen else PATH_THIN] * 2,
                ),
            )
            ends.append(strips[0][-1])
            end_colors.append(STRATEGY_COLORS[s])
            miss = "" if o.predicted_miss_m is None else f" {o.predicted_miss_m:.0f} m"
            end_labels.append(f"{s.value}{miss}" + (" (chosen)" if chosen else ""))
        if ends:  # the legend: each strategy named at the end of vehicle 1's path
            self.rec.log(
                "world/predicted/names",
                rr.Points2D(
                    ends, colors=end_colors, labels=end_labels, radii=rr.Radius.ui_points(4)
                ),
            )
        self._grow(np.concatenate([np.asarray(s) for s in strips]) if ends else None)

    def _grow(self, pts) -> None:
        """The encounter's extent (map coordinates) grown by the points ``pts`` (or nothing)."""
        if pts is None or not self.growing or self.extent is None or not len(pts):
            return
        e = self.extent
        x0, y0 = np.min(pts, axis=0)
        x1, y1 = np.max(pts, axis=0)
        self.extent = [min(e[0], x0), max(e[1], x1), min(e[2], y0), max(e[3], y1)]

    def _switch_point(self, s, plan, a, b, chosen: bool) -> None:
        """The point on strategy ``s``'s predicted path where its ``plan`` sends the slower
        vehicle straight (cleared when there is none); tracks ``a``, ``b`` at the effect time;
        labelled when ``chosen``."""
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

    def others(self, fleet, seen: set[int]) -> None:
        """The ``fleet``'s vehicles outside the most urgent pair (not in ``seen``), grey dots."""
        for p in fleet.order:
            for tr in fleet.pairs[p].tracks:
                if tr.sysid in seen:
                    continue
                seen.add(tr.sysid)
                pt = [tr.east_m, -tr.north_m]
                self.rec.log(
                    f"world/vehicle{tr.sysid}",
                    rr.Points2D([pt], labels=[f"V{tr.sysid}"], colors=[OTHER_COLOR], radii=[2.5]),
                )
