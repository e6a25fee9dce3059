"""The default layout of a flight's recording (rerun blueprint): the headline on top, the map
(local plane and geographic) beside the paper's plane, the advisory's series below, the events
given room. Sent at the start and again when the story happens (``send``): at the engagement
the map is zoomed to the encounter, the paper's plane titled with θ, ω, ν, and the time panel
opens on the ``engagement`` timeline (it starts at the engagement: the cursor opens there) with
the engagement selected, paused (following, when a viewer watches live); at the release and at
the close the selection spans the encounter.
"""

from __future__ import annotations

from dataclasses import dataclass

import rerun as rr
import rerun.blueprint as rrb
from rerun.blueprint.components import AbsoluteTimeRange
from rerun.encodings import TimeInt

MARGIN_M = 80.0  # around the encounter on the map
AFTER_S = 5.0  # the time selection closes this long after the release


@dataclass
class Story:
    """Where the story is: the encounter's ``extent`` on the map ([xmin, xmax, ymin, ymax],
    rerun's coordinates), the engagement and release in seconds of flight, the paper's plane
    ``title``, and whether a viewer watches ``live``."""

    extent: list[float] | None = None
    engaged_s: float | None = None
    released_s: float | None = None
    title: str = ""
    live: bool = False  # a viewer watches live: it keeps following the data, never paused


def _bounds(extent: list[float] | None) -> rrb.VisualBounds2D | None:
    """The map's visual bounds around ``extent`` (None: rerun's auto-fit)."""
    if extent is None:
        return None
    x0, x1, y0, y1 = extent
    half = max(x1 - x0, y1 - y0) / 2.0 + MARGIN_M
    cx, cy = (x0 + x1) / 2.0, (y0 + y1) / 2.0
    return rrb.VisualBounds2D(x_range=[cx - half, cx + half], y_range=[cy - half, cy + half])


def _time_panel(story: Story) -> rrb.TimePanel:
    """The time panel: before an engagement on ``flight_time``; after one on ``engagement``
    (which starts there, so the viewer's cursor opens at the engagement), paused, the
    engagement to the release selected."""
    if story.engaged_s is None:
        return rrb.TimePanel(timeline="flight_time", state="collapsed")
    end = (story.released_s if story.released_s is not None else story.engaged_s) + AFTER_S
    sel = AbsoluteTimeRange(TimeInt(seconds=0.0), TimeInt(seconds=end - story.engaged_s))
    play = "following" if story.live else "paused"
    return rrb.TimePanel(
        timeline="engagement", state="collapsed", play_state=play, time_selection=sel
    )


def blueprint(story: Story | None = None) -> rrb.Blueprint:
    """The default layout for ``story`` (None: before anything happened)."""
    story = story or Story()
    plane = "the paper's plane (R1)" + (f": {story.title}" if story.title else "")
    maps = rrb.Horizontal(
        rrb.Spatial2DView(
            origin="world", name="map (east, north, m)", visual_bounds=_bounds(story.extent)
        ),
        rrb.MapView(origin="geo", name="map (WGS-84)", zoom=15.0),
        rrb.Spatial2DView(origin="relative", name=plane),
        column_shares=[3, 2, 3],
    )
    series = rrb.Horizontal(
        rrb.TimeSeriesView(origin="advisory/miss", name="predicted miss per strategy (m)"),
        rrb.TimeSeriesView(origin="advisory/time", name="time to CPA, to the last moment (s)"),
        rrb.TimeSeriesView(
            origin="advisory/state", name="state (0 clear 1 traffic 2 resolution 3 CoC)"
        ),
    )
    more = rrb.Horizontal(
        rrb.TimeSeriesView(origin="advisory/range", name="range (m)"),
        rrb.TimeSeriesView(origin="commands", name="commanded vs flown (deg, deg/s)"),
        rrb.TimeSeriesView(origin="link", name="link"),
    )
    texts = rrb.Horizontal(
        rrb.TextLogView(origin="events", name="events"),
        rrb.TextLogView(origin="advisory/words", name="the advisory in words"),
        column_shares=[3, 2],
    )
    return rrb.Blueprint(
        rrb.Vertical(
            rrb.Horizontal(
                rrb.TextDocumentView(origin="summary", name="headline"),
                rrb.StateTimelineView(origin="advisory/state_name", name="alerting state"),
                column_shares=[3, 2],
            ),
            maps,
            series,
            more,
            texts,
            row_shares=[2, 8, 3, 3, 4],
        ),
        _time_panel(story),
        rrb.SelectionPanel(state="collapsed"),
        rrb.BlueprintPanel(state="collapsed"),
    )


def send(rec: rr.RecordingStream, story: Story) -> None:
    """Send ``story``'s layout on ``rec`` as the active and default blueprint."""
    rec.send_blueprint(blueprint(story), make_active=True, make_default=True)
