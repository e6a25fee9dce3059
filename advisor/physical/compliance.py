"""Is each commanded vehicle flying what it was told? Telemetry alone says, within about a second.

A partner that does not comply turns a cooperative advisory into a worse one than either
vehicle acting alone (against NASA DAIDALUS: a partner turning the wrong way left 2.5-49 m of a
50 m requirement). ``ComplianceMonitor`` is fed, every cycle of a resolution, the tracks (their
measured turn rates, from roll or yaw rate), what the link knows of each vehicle's mode
(``Conduct``: a COMMAND_ACK refusal, whether its HEARTBEAT shows GUIDED) and which states are
stale, and names the first vehicle that does not comply and why:

- ``refused``: its autopilot refused the mode change (COMMAND_ACK denied/failed);
- ``not_guided``: ``MODE_GRACE_S`` after engagement its HEARTBEAT still shows another mode;
- ``link_lost``: its telemetry is stale (older than ``max_state_age_s``), until it is fresh
  again;
- ``wrong_way``: it turns against the commanded sense, by more than ``RATE_MARGIN`` of the
  predicted rate, for ``PERSIST_S``;
- ``not_flown``: its turn rate stays more than ``RATE_MARGIN`` of the predicted rate away from
  the roll-in prediction (``roll_in.profile`` from its rate at the command), for ``PERSIST_S``.

A ``link_lost`` verdict is lifted once the vehicle's telemetry is fresh again, a ``refused`` or
``not_guided`` one once its HEARTBEAT shows GUIDED after all (the pilot or a ground station
put it there, or its autopilot was only slow): the mode it reports is what it flies. Verdicts
on the turn itself (``wrong_way``, ``not_flown``) are never lifted within a resolution: a
vehicle that flew against its command has shown what it does. A vehicle whose verdict is lifted
is told to fly straight (one of the motions the one-sided plan allows for); ``complied_since``
says from when, for the advisor's decision to return to a cooperative plan.

A measured rate is compared with the prediction at the time it was measured (its state's
time), not at now: late telemetry shows the turn as it was. The rate is checked only
once the predicted rate has reached ``CHECK_FRACTION`` of the commanded turn *in the commanded
sense* (the roll-in is then under way and the telemetry's roll says which way; out of a turn
the other way the prediction still turns that way for a while, and a vehicle that reverses
sooner than modelled is complying, not failing to), and
never where the command is straight flight (a turn of zero cannot be told from a refusal of
it). Pure: no I/O, no clock of its own (times in s of the advisor's clock).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

from .encounter import Track
from .roll_in import RateProfile, profile

#: The HEARTBEAT must show GUIDED this long (s) after the mode change was sent.
MODE_GRACE_S = 1.0
#: Turn-rate checks start once the predicted rate reaches this fraction of the commanded turn.
CHECK_FRACTION = 0.5
#: A measured rate further than this fraction of the predicted rate from it is not the command.
RATE_MARGIN = 0.5
#: ...for at least this long (s): telemetry noise and one late roll message are not a verdict.
PERSIST_S = 0.3


@dataclass(frozen=True)
class Conduct:
    """What the link knows of one vehicle's answer to the advisor (data, fed each cycle).

    ``guided``: its latest HEARTBEAT shows its kind's GUIDED mode (None: no HEARTBEAT yet).
    ``refused``: its autopilot's refusal of the mode change, in words (None: none seen)."""

    guided: bool | None = None
    refused: str | None = None


@dataclass(frozen=True)
class Noncompliance:
    """Vehicle ``sysid`` does not fly its command: ``kind`` (module docstring), ``reason`` in
    words, detected at ``time_s`` (s), ``after_s`` seconds after its command was sent."""

    sysid: int
    kind: str
    reason: str
    time_s: float
    after_s: float

    def to_dict(self) -> dict:
        """As JSON: ``sysid``, ``kind``, ``reason``, ``time_s``, ``after_s``."""
        return {
            "sysid": self.sysid,
            "kind": self.kind,
            "reason": self.reason,
            "time_s": self.time_s,
            "after_s": self.after_s,
        }


@dataclass
class _Watch:
    """One commanded vehicle: its command's sense, when sent (s) and its predicted profile."""

    sense: int
    sent_s: float
    predicted: RateProfile
    limit: float  # its commanded turn rate's magnitude at the command (rad/s)
    off_since: float | None = None  # when its rate left the margin (s), while it stays out
    mode_checked: bool = True


@dataclass
class ComplianceMonitor:
    """Watches the vehicles of one resolution (module docstring). ``latency_s``: from a
    command sent to its effect (s), as the advisory assumes; ``enabled``: False, no verdict."""

    latency_s: float
    enabled: bool = True  # False: never a verdict (the advice is not flown, e.g. a replay)
    watches: dict[int, _Watch] = field(default_factory=dict)
    verdicts: dict[int, Noncompliance] = field(default_factory=dict)
    lifted: dict[int, tuple[float, Noncompliance]] = field(default_factory=dict)

    def command(self, track: Track, sense: int, now_s: float, *, mode_change: bool = True) -> None:
        """Vehicle ``track.sysid`` is told at ``now_s`` (s) to turn at its maximum in ``sense``
        (+1 right, -1 left, 0 straight) from its current rate; ``mode_change``: it was also
        sent to GUIDED now (its HEARTBEAT is then checked). A vehicle already judged stays so."""
        if track.sysid in self.verdicts:
            return
        old = self.watches.get(track.sysid)
        if old is not None and old.sense == sense:
            return  # the same command, resent
        pred = profile(track.airframe, track.speed_mps, track.turn_rate, sense, self.latency_s)
        checked = mode_change or (old is not None and old.mode_checked)
        self.watches[track.sysid] = _Watch(
            sense, now_s, pred, track.max_turn_rate, mode_checked=checked
        )

    def forget(self, sysid: int) -> None:
        """No longer watch vehicle ``sysid`` (it is not commanded any more)."""
        self.watches.pop(sysid, None)

    def check(
        self,
        tracks: Mapping[int, Track],
        conduct: Mapping[int, Conduct],
        stale: tuple[int, ...],
        now_s: float,
        measured_s: Mapping[int, float] | None = None,
    ) -> Noncompliance | None:
        """The first watched vehicle newly found not complying at ``now_s`` (s), or None.

        ``tracks``: the vehicles now, by system id (their ``turn_rate`` measured, rad/s);
        ``conduct``: what the link knows of each; ``stale``: the system ids whose states are
        stale now; ``measured_s``: when each vehicle's turn rate was measured (s, its state's
        time; default now), which the prediction it is compared with is taken at. Verdicts
        are lifted as the module docstring says (its partner keeps the one-sided plan; the
        vehicle back is told to fly straight, one of the motions that plan allows for)."""
        if not self.enabled:
            return None
        for sysid, v in list(self.verdicts.items()):
            if sysid in stale or sysid not in tracks:
                continue
            c = conduct.get(sysid)
            guided = c is not None and c.guided is True
            if v.kind == "link_lost" or (v.kind in ("refused", "not_guided") and guided):
                del self.verdicts[sysid]
                self.lifted[sysid] = (now_s, v)
                w = self.watches.get(sysid)
                if w is not None:
                    w.sense, w.off_since = 0, None  # it is told to fly straight from here
        for sysid, w in sorted(self.watches.items()):
            if sysid in self.verdicts:
                continue
            at = (measured_s or {}).get(sysid, now_s)
            kind, why = self._judge(
                sysid, w, tracks.get(sysid), conduct.get(sysid), stale, now_s, at
            )
            if kind is not None:
                v = Noncompliance(sysid, kind, f"vehicle {sysid} {why}", now_s, now_s - w.sent_s)
                self.verdicts[sysid] = v
                return v
        return None

    def complied_since(self, sysid: int) -> tuple[float, Noncompliance] | None:
        """When (s) vehicle ``sysid``'s latest verdict was lifted, and that verdict; None
        while it is judged, or when it never was."""
        if sysid in self.verdicts:
            return None
        return self.lifted.get(sysid)

    def _judge(
        self, sysid, w: _Watch, track, conduct, stale, now_s, measured_s
    ) -> tuple[str | None, str]:
        since = now_s - w.sent_s
        refused = conduct is not None and conduct.refused is not None
        if refused and conduct.guided is not True:  # its HEARTBEAT showing GUIDED outranks it
            return "refused", f"refused GUIDED ({conduct.refused})"
        if sysid in stale or track is None:
            return "link_lost", "telemetry lost"
        late = w.mode_checked and since >= MODE_GRACE_S
        if late and conduct is not None and conduct.guided is False:
            return "not_guided", f"not in GUIDED {since:.1f} s after the mode change"
        if w.sense == 0:
            return None, ""
        # the measurement against the prediction for when it was measured: telemetry that
        # arrives late shows the turn as it was then (0.8 s of downlink latency read a turn
        # under way as "not flown")
        expected = w.predicted.rate_at(min(since, measured_s - w.sent_s))
        if expected * w.sense < CHECK_FRACTION * w.limit:  # not yet turning as commanded
            w.off_since = None
            return None, ""
        measured = track.turn_rate
        if abs(measured - expected) <= RATE_MARGIN * abs(expected):
            w.off_since = None
            return None, ""
        if w.off_since is None:
            w.off_since = now_s
        if now_s - w.off_since + 1e-9 < PERSIST_S:
            return None, ""
        deg = math.degrees
        if measured * w.sense < -RATE_MARGIN * abs(expected):
            return "wrong_way", (
                f"turns the wrong way ({deg(measured):+.1f} deg/s for {deg(expected):+.1f})"
            )
        return "not_flown", (
            f"does not fly its turn ({deg(measured):+.1f} deg/s for {deg(expected):+.1f})"
        )
