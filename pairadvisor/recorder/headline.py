"""The recording's headline: a markdown ``TextDocument`` at ``summary``, one line per encounter
("LL: both turn LEFT · predicted 118 m · achieved 127 m · engaged t = 34.4 s · released t =
40.4 s"), and the advisory in words (``advisory/words``, a TextLog only when the words change).

Achieved is the advisor's own measured closest approach (the least range it saw from the
engagement to the release); the times are seconds of flight (the ``flight_time`` timeline).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import rerun as rr

from advisor.physical.advisory import AlertState

from ..announcements import turns

STATE_WORDS = {
    AlertState.CLEAR: "clear",
    AlertState.TRAFFIC: "traffic",
    AlertState.RESOLUTION: "resolution",
    AlertState.CLEAR_OF_CONFLICT: "clear of conflict",
}


def turn_words(adv) -> str:
    """Who turns which way in ``adv``'s strategy, e.g. "both turn LEFT", "V1 RIGHT, V2 LEFT"
    ("" without a strategy)."""
    t = turns(adv)
    if not t:
        return ""
    if len(t) == 2 and t[0][1] == t[1][1]:
        return f"both turn {t[0][1]}"
    words = ", ".join(f"V{s} {w}" for s, w in t)
    return words + (" alone" if adv.alone is not None and adv.strategy is None else "")


def advisory_words(adv) -> str:
    """The advisory ``adv`` in words, without numbers (so that it changes only when what the
    advisor says changes): its state, who turns which way, and stale data."""
    words = STATE_WORDS[adv.state]
    if adv.state is AlertState.RESOLUTION:
        words += f": {adv.label} ({turn_words(adv)})" if turn_words(adv) else f": {adv.label}"
    if adv.stale:
        words += " · stale data from " + ", ".join(f"V{s}" for s in adv.stale)
    return words


@dataclass
class Encounter:
    """One engagement as the headline tells it (times in seconds of flight, misses in m)."""

    label: str
    turns: str
    predicted_m: float | None
    engaged_s: float
    least_range_m: float = math.inf
    released_s: float | None = None

    def line(self) -> str:
        """The encounter's headline line (markdown)."""

        def m(v):
            return "–" if v is None or not math.isfinite(v) else f"{v:.0f} m"

        who = f"**{self.label}: {self.turns}**" if self.turns else f"**{self.label}**"
        rel = "" if self.released_s is None else f" · released t = {self.released_s:.1f} s"
        return (
            f"{who} · predicted {m(self.predicted_m)} · achieved {m(self.least_range_m)}"
            f" · engaged t = {self.engaged_s:.1f} s{rel}"
        )


class Headline:
    """The encounters of a run and the advisory's last words, logged on ``rec``.

    :param rec: the recording stream.
    """

    def __init__(self, rec: rr.RecordingStream):
        self.rec = rec
        self.encounters: list[Encounter] = []
        self._words: str | None = None

    def cycle(self, adv, flight_s: float) -> None:
        """One cycle's advisory ``adv`` at ``flight_s`` seconds of flight: an engagement opens
        an encounter, a switch renames it, a release closes it (each rewrites the headline);
        the words are logged when they change."""
        words = advisory_words(adv)
        if words != self._words:
            self._words = words
            self.rec.log("advisory/words", rr.TextLog(words, level="INFO"))
        cur = self.encounters[-1] if self.encounters else None
        if "engage" in adv.events:
            cur = Encounter(adv.label, turn_words(adv), adv.predicted_miss_m, flight_s)
            self.encounters.append(cur)
        if cur is None or cur.released_s is not None:
            return
        if adv.range_m is not None and math.isfinite(adv.range_m):
            cur.least_range_m = min(cur.least_range_m, adv.range_m)
        if "switch" in adv.events:
            cur.label, cur.turns = adv.label, turn_words(adv)
        if "release" in adv.events:
            cur.released_s = flight_s
        if adv.events and {"engage", "switch", "release"} & set(adv.events):
            self.log()

    def text(self) -> str:
        """The headline document (markdown)."""
        if not self.encounters:
            return "**No engagement**: no resolution advisory was needed."
        return "\n\n".join(e.line() for e in self.encounters)

    def log(self) -> None:
        """The headline onto ``summary`` (at the current time)."""
        self.rec.log("summary", rr.TextDocument(self.text(), media_type=rr.MediaType.MARKDOWN))

    def log_final(self) -> None:
        """The headline as it stands at the close, static: the viewer shows it at any time."""
        self.rec.log(
            "summary", rr.TextDocument(self.text(), media_type=rr.MediaType.MARKDOWN), static=True
        )
