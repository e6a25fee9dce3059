"""The live console of ``run`` and ``demo``: one line on stderr per event, never per cycle,
what a MAVProxy user expects to see while the vehicles fly.

    t =   0.0 s  vehicle 1: fixed-wing, AUTO
    t =   0.0 s  vehicle 2: fixed-wing, AUTO
    t =  21.3 s  1-2: traffic (closest approach 12 m in 31 s)
    t =  28.4 s  ENGAGE RL: vehicle 1 turns RIGHT, vehicle 2 turns LEFT · predicted 97 m
    t =  28.5 s  vehicle 1: mode AUTO -> GUIDED
    t =  40.2 s  RELEASE 1-2: clear of conflict
    t =  47.0 s  link: 3 spoofed frames ignored (3 in all)

Every line is timed from the run's start, the clock of the summary (``t0``): a demo's
simulator epoch, a run's first cycle. Fed by the loop's hooks (``AdvisoryLoop.on_event`` per
alerting change, ``on_cycle`` once a cycle, which only looks at what changed since the last
one); link problems (stale data, a silent vehicle, rejected or spoofed frames) at most once
per ``REPEAT_S`` each; nothing received for ``NOTHING_S`` wall seconds said once.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import TextIO

from link.modes import kind_of, mode_name

from .announcements import noncompliance_text, straight_text, turns

#: A link problem of one kind is said at most once per this many seconds (the advisor's clock).
REPEAT_S = 5.0
#: Nothing received for this long (wall s) is said once.
NOTHING_S = 5.0
#: A vehicle not heard from at all for this long (s) is silent, not only stale.
SILENT_S = 3.0

_KIND_WORDS = {"fixed_wing": "fixed-wing", "multirotor": "multirotor"}
#: The link's counters that are problems, and their words.
_COUNTERS = {
    "spoofed": "spoofed frames ignored",
    "malformed": "malformed datagrams dropped",
    "foreign": "messages from other systems ignored",
    "heartbeat_changed": "changed identities ignored",
    "disconnects": "disconnections",
}


class Console:
    """The console lines of one run, written on ``out``.

    :param out: where the lines go (stderr: stdout holds the summary), or None (``--quiet``:
        the lines counted, not written; the clock kept for the summary).
    :param t0: the run's start on the advisor's clock (s), or None: the first cycle's time,
        or with ``from_first_receipt`` the first message's.
    :param from_first_receipt: start the clock at the first message received (a real-time
        demo: the simulator's epoch is when it starts sending, not when the advisor starts).
    :param wall: a monotonic wall clock, s (for "nothing received").
    """

    def __init__(
        self,
        out: TextIO | None,
        *,
        t0: float | None = None,
        from_first_receipt: bool = False,
        wall: Callable[[], float] = time.monotonic,
    ):
        self.out = out
        self.t0 = t0
        self.from_first_receipt = from_first_receipt
        self.wall = wall
        self.loop = None
        self.lines = 0
        self._started_wall: float | None = None
        self._nothing_said = False
        self._modes: dict[int, int | None] = {}  # the mode last said, by vehicle
        self._events_seen = 0  # the link's events already said
        self._counts: dict[str, int] = {}  # each problem counter when last said
        self._said_at: dict[str, float] = {}  # when each problem kind was last said (s)
        self._stale: dict[int, bool] = {}  # vehicles said stale
        self._silent: set[int] = set()  # vehicles said silent (nothing heard for SILENT_S)
        self._states: dict[tuple, str] = {}  # each pair's alerting state last said

    def attach(self, loop) -> None:
        """Feed this console from the advisory ``loop``'s hooks (``on_event``, ``on_cycle``)."""
        self.loop = loop
        loop.on_event = self.event
        loop.on_cycle = self.cycle

    def say(self, now: float, text: str) -> None:
        """One line ``text`` at ``now`` (s, the advisor's clock), timed from the run's start."""
        if self.t0 is None:
            self.t0 = now
        self.lines += 1
        if self.out is not None:
            self.out.write(f"t = {now - self.t0:6.1f} s  {text}\n")
            self.out.flush()

    # --- the loop's hooks --------------------------------------------------------------

    def cycle(self, now: float) -> None:
        """Once a cycle at ``now`` (s): what changed on the link since the last cycle."""
        link = self.loop.link
        if self._started_wall is None:
            self._started_wall = self.wall()
        if self.t0 is None and not self.from_first_receipt:
            self.t0 = now
        if link.counts.get("received", 0) == 0:
            self._nothing(now)  # (frames rejected before they count are still said below)
        else:
            if self.t0 is None:  # from the first receipt: the earliest one the link kept
                first = [v.first_receipt_s for v in link.vehicles.values()]
                self.t0 = min((f for f in first if math.isfinite(f)), default=now)
            for sysid, v in sorted(link.vehicles.items()):
                self._vehicle(now, sysid, v)
        for text in link.events[self._events_seen :]:
            self.say(now, text)
        self._events_seen = len(link.events)
        self._problems(now, link.counts)

    def event(self, now: float, adv) -> None:
        """The loop's ``on_event`` at ``now`` (s): an alerting state change or an advisory
        event (engage, switch, the slower vehicle's straight flight, a partner not complying,
        release) of the pair of ``adv``."""
        pair = "-".join(str(s) for s in adv.pair) or "pair"
        if "engage" in adv.events:
            self.say(now, f"ENGAGE {_strategy_words(adv)}")
        elif "switch" in adv.events:
            self.say(now, f"SWITCH {_strategy_words(adv)}")
        if "straight_flight" in adv.events:
            self.say(now, straight_text(adv).removeprefix("PA "))
        if "non_compliant" in adv.events:
            self.say(now, noncompliance_text(adv).removeprefix("PA "))
        if "release" in adv.events:
            self.say(now, f"RELEASE {pair}: {adv.state.value}, {adv.reason}")
        elif self._states.get(adv.pair) != adv.state.value and not (
            {"engage", "switch"} & set(adv.events)
        ):
            self.say(now, f"{pair}: {adv.state.value} ({adv.reason})")
        self._states[adv.pair] = adv.state.value

    # --- what the link shows -----------------------------------------------------------

    def _nothing(self, now: float) -> None:
        """Nothing received yet: said once after ``NOTHING_S`` wall seconds (nothing at all,
        or frames that were all dropped: rejected, spoofed, malformed, foreign)."""
        waited = self.wall() - self._started_wall
        if self._nothing_said or waited < NOTHING_S:
            return
        self._nothing_said = True
        where = ", ".join(self._listening()) or "the endpoints given"
        counts = self.loop.link.counts
        dropped = sum(counts.get(k, 0) for k in _COUNTERS) + sum(
            (counts.get("rejected") or {}).values()
        )
        if dropped:  # frames came, none was taken: the link lines said why
            self.say(
                now,
                f"nothing accepted on {where} for {NOTHING_S:.0f} s: "
                f"{dropped} frames arrived, every one dropped (see the link lines)",
            )
            return
        self.say(
            now,
            f"nothing received on {where} for {NOTHING_S:.0f} s "
            "— is the vehicle's output pointed here?",
        )

    def _listening(self) -> list[str]:
        link = self.loop.link
        tcp = [c.listening_on for c in link.conns if hasattr(c, "listening_on")]
        return [*link.listening(), *tcp, *link.waiting()]

    def _vehicle(self, now: float, sysid: int, v) -> None:
        """Vehicle ``sysid`` (the link's ``v``): detected (its first HEARTBEAT), its mode
        changes, and its data gone stale or silent, and fresh again."""
        if math.isfinite(v.last_heartbeat) and v.custom_mode is not None:
            kind = v.kind or kind_of(bool(v.fixed_wing))
            mode = mode_name(kind, v.custom_mode)
            if sysid not in self._modes:
                self.say(now, f"vehicle {sysid}: {_KIND_WORDS.get(kind, kind)}, {mode}")
            elif self._modes[sysid] != v.custom_mode:
                was = mode_name(kind, self._modes[sysid])
                self.say(now, f"vehicle {sysid}: mode {was} -> {mode}")
            self._modes[sysid] = v.custom_mode
        limit = self.loop.config.alerting.max_state_age_s
        st = self.loop._state(sysid)  # the age the advisor judges
        if st is None or sysid not in self._modes:
            return
        age = st.age_s(now)
        stale = age > limit
        heard = now - v.last_receipt_s
        if stale and not self._stale.get(sysid):
            old = f"{age:.1f} s old" if math.isfinite(age) else "of unknown age"
            self.say(now, f"vehicle {sysid}: data {old} (stale): no command from it")
        if stale and heard > SILENT_S and sysid not in self._silent:
            self._silent.add(sysid)
            self.say(now, f"vehicle {sysid}: silent for {heard:.1f} s")
        elif not stale and self._stale.get(sysid):
            self._silent.discard(sysid)
            self.say(now, f"vehicle {sysid}: fresh data again")
        self._stale[sysid] = stale

    def _problems(self, now: float, counts: dict) -> None:
        """The link's problem counters that grew, each said at most once per ``REPEAT_S``."""
        found = {k: counts.get(k, 0) for k in _COUNTERS}
        for why, n in (counts.get("rejected") or {}).items():
            found[f"rejected:{why}"] = n
        for key, n in found.items():
            if n <= self._counts.get(key, 0):
                continue
            if now - self._said_at.get(key, -math.inf) < REPEAT_S:
                continue
            new = n - self._counts.get(key, 0)
            words = (
                f"frames rejected ({key.split(':', 1)[1]})"
                if key.startswith("rejected:")
                else _COUNTERS[key]
            )
            self.say(now, f"link: {new} {words} ({n} in all)")
            self._counts[key] = n
            self._said_at[key] = now


def _strategy_words(adv) -> str:
    """The strategy in words: "RL: vehicle 1 turns RIGHT, vehicle 2 turns LEFT · predicted
    97 m" (a one-sided plan: "V2 R alone: vehicle 2 turns RIGHT …")."""
    words = ", ".join(f"vehicle {s} turns {w}" for s, w in turns(adv)) or "no turn"
    miss = "" if adv.predicted_miss_m is None else f" · predicted {adv.predicted_miss_m:.0f} m"
    tb = " (tie-break: the shorter maneuver)" if adv.tie_break else ""
    return f"{adv.label or '-'}: {words}{miss}{tb}"
