"""The physical advisory: from two vehicles' states to an alerting state and a command for each.

Per update (``Advisor.update``):

1. Each state is checked (``VehicleState.validate``) and must be younger than
   ``max_state_age_s``; a stale or invalid state gives no command and says why, and the
   alerting state is held (never released on stale data).
2. Both are put in the tangent plane and dead-reckoned along their current turns to *now*
   (for the conflict test) and to *now + latency* (when a command sent now takes effect).
3. Conflict: not vertically separated, and the straight-line closest approach comes within
   ``look_ahead_s`` closer than ``required_miss_m`` (the *unresolved* miss).
4. Strategy outcomes at the effective time: the *ideal* miss (both at their maximum turn rate
   at once — the paper's synthesis, with the speed ratio) and the *predicted* miss (with each
   airframe's roll-in, ``roll_in``), in metres, with the maneuver times.
5. The last moment: the longest wait before commanding after which the best predicted miss is
   still ≥ required + ``engage_margin_m``. ``traffic`` while that is more than
   ``engage_lead_s`` away; then ``resolution``.
6. Choice at engagement: the paper's rule on the ideal misses (largest; within ``tie_tol_m``
   the shortest maneuver), unless roll-in makes another strategy's predicted miss better by more
   than ``switch_margin_m``. Committed: a switch only when the strategy stops being admissible
   or another's predicted miss beats it by more than ``switch_margin_m``.
7. Release: the range is opening, straight flight from here has no closest approach ahead, and
   the range is at least ``required_miss_m``: ``clear_of_conflict`` (the recovery action), and
   ``clear`` after ``release_hold_s``.

The advisory never depends on which vehicle is the reference (tests swap them).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np

from ..errors import AdvisorError, InvalidInputError
from ..synthesis import closest_approach as _ca
from ..synthesis.optimal import SPEED_RATIO_MAX, SPEED_RATIO_MESSAGE, SPEED_RATIO_MIN, T_MAX
from ..synthesis.strategies import STRATEGIES, Strategy
from .airframes import Config, Recovery
from .encounter import (
    Nondimensional,
    Track,
    VehicleState,
    nondimensional,
    straight_line_cpa,
    to_track,
    vertically_separated,
)
from .geodesy import TangentPlane
from .roll_in import merge, profile

#: A state stamped further than this ahead of the advisor's clock is treated as stale (a clock
#: mismatch), like one that is too old.
FUTURE_TOL_S = 0.25

EQUAL_SPEED_NOTE = (
    "the paper's dispersal curves assume equal speeds; with speed ratio {nu:.3g} the strategies "
    "are evaluated directly (their predicted miss is exact, but nearly parallel, slowly closing "
    "pairs can do better with gentler turns)"
)


class AlertState(StrEnum):
    CLEAR = "clear"
    TRAFFIC = "traffic"
    RESOLUTION = "resolution"
    CLEAR_OF_CONFLICT = "clear_of_conflict"


@dataclass(frozen=True)
class Command:
    """One vehicle's half of a strategy: signed bank (rad) or yaw rate (rad/s), + right."""

    sysid: int
    kind: str  # "bank" | "yaw_rate"
    value: float

    def to_dict(self) -> dict[str, Any]:
        if self.kind == "bank":
            return {"kind": "bank", "bank_deg": math.degrees(self.value)}
        return {"kind": "yaw_rate", "yaw_rate_dps": math.degrees(self.value)}


@dataclass(frozen=True)
class Outcome:
    """What one strategy would give if commanded now: misses in metres, times in seconds
    from the moment the command takes effect (now + latency)."""

    strategy: Strategy
    predicted_miss_m: float | None
    predicted_time_s: float | None
    ideal_miss_m: float | None
    ideal_time_s: float | None

    @property
    def admissible(self) -> bool:
        return self.predicted_miss_m is not None


@dataclass(frozen=True)
class Advisory:
    """The advisor's answer at one instant. ``commands`` is empty unless in ``resolution``
    with fresh data."""

    time_s: float
    state: AlertState
    strategy: Strategy | None = None
    tie_break: bool = False
    predicted_miss_m: float | None = None
    ideal_miss_m: float | None = None
    unresolved_miss_m: float | None = None
    time_to_cpa_s: float | None = None
    maneuver_time_s: float | None = None
    last_moment_s: float | None = None
    range_m: float | None = None
    commands: Mapping[int, Command] = field(default_factory=dict)
    nondimensional: Nondimensional | None = None
    outcomes: Mapping[Strategy, Outcome] = field(default_factory=dict)
    reason: str = ""
    events: tuple[str, ...] = ()
    switches: int = 0
    recovery: Recovery | None = None
    stale: tuple[int, ...] = ()
    note: str = ""
    error: str | None = None  # bad input or a refusal: no command, and why
    tracks: tuple[Track, ...] = ()  # the two vehicles at ``time_s``, as the advisor saw them

    def to_dict(self) -> dict[str, Any]:
        """The JSON contract of ``pairadvisor advise --json``."""
        nd = None
        if self.nondimensional is not None:
            nd = self.nondimensional.to_dict()
            nd["equal_speed_synthesis"] = abs(self.nondimensional.speed_ratio - 1.0) < 1e-9
        return {
            "time_s": self.time_s,
            "state": self.state.value,
            "strategy": None if self.strategy is None else self.strategy.value,
            "tie_break": self.tie_break,
            "predicted_miss_m": self.predicted_miss_m,
            "ideal_miss_m": self.ideal_miss_m,
            "unresolved_miss_m": self.unresolved_miss_m,
            "time_to_cpa_s": self.time_to_cpa_s,
            "maneuver_time_s": self.maneuver_time_s,
            "last_moment_s": self.last_moment_s,
            "range_m": self.range_m,
            "commands": {str(k): c.to_dict() for k, c in sorted(self.commands.items())},
            "nondimensional": nd,
            "candidates": {
                s.value: {
                    "predicted_miss_m": o.predicted_miss_m,
                    "predicted_time_s": o.predicted_time_s,
                    "ideal_miss_m": o.ideal_miss_m,
                    "ideal_time_s": o.ideal_time_s,
                }
                for s, o in self.outcomes.items()
            },
            "reason": self.reason,
            "events": list(self.events),
            "switches": self.switches,
            "recovery": None if self.recovery is None else self.recovery.value,
            "stale": list(self.stale),
            "note": self.note,
            "error": self.error,
        }


# --- stateless evaluation --------------------------------------------------------------------


def _pair_order(a: Track, b: Track, reference: int | None) -> tuple[Track, Track]:
    ref = min(a.sysid, b.sysid) if reference is None else reference
    return (a, b) if a.sysid == ref else (b, a)


def outcomes(ref: Track, other: Track) -> tuple[Nondimensional, dict[Strategy, Outcome]]:
    """Ideal and predicted (roll-in) outcome of every strategy, from the tracks' common time.

    Times are from that instant. Raises ``InvalidInputError`` outside the supported speed
    ratios (``SPEED_RATIO_MIN`` .. ``SPEED_RATIO_MAX``)."""
    nd = nondimensional(ref, other)
    if not SPEED_RATIO_MIN <= nd.speed_ratio <= SPEED_RATIO_MAX:
        raise InvalidInputError(SPEED_RATIO_MESSAGE.format(nu=nd.speed_ratio))
    out: dict[Strategy, Outcome] = {}
    for s in STRATEGIES:
        Ti, ri, sti = _ca.first_cpa(
            nd.x, nd.y, nd.theta, float(s.sigma1), nd.omega * s.sigma2, nd.speed_ratio, T_MAX
        )
        p1 = profile(ref.airframe, ref.speed_mps, ref.turn_rate, s.sigma1, 0.0)
        p2 = profile(other.airframe, other.speed_mps, other.turn_rate, s.sigma2, 0.0)
        durs, r1, r2 = merge(p1, p2, nd.time_s, nd.rate_rps)
        Tp, rp, stp = _ca.first_cpa_piecewise(nd.x, nd.y, nd.theta, nd.speed_ratio, durs, r1, r2)
        out[s] = Outcome(
            s,
            rp * nd.length_m if stp == _ca.OK else None,
            Tp * nd.time_s if stp == _ca.OK else None,
            ri * nd.length_m if sti == _ca.OK else None,
            Ti * nd.time_s if sti == _ca.OK else None,
        )
    return nd, out


def _decide(values: Mapping[Strategy, tuple[float | None, float | None]], tie_tol: float):
    miss = np.array([v[0] if v[0] is not None else -1.0 for v in values.values()])
    time = np.array([v[1] if v[1] is not None else 0.0 for v in values.values()])
    status = np.array([_ca.OK if v[0] is not None else _ca.NO_ROOT for v in values.values()])
    winner, tie, _, _ = _ca.paper_rule(miss, time, status, tie_tol)
    return (None if winner < 0 else STRATEGIES[winner]), bool(tie)


def choose(out: Mapping[Strategy, Outcome], tie_tol_m: float, switch_margin_m: float):
    """The strategy to engage with, and whether the tie-break decided (see module docstring)."""
    ideal, tie = _decide({s: (o.ideal_miss_m, o.ideal_time_s) for s, o in out.items()}, tie_tol_m)
    pred, ptie = _decide(
        {s: (o.predicted_miss_m, o.predicted_time_s) for s, o in out.items()}, tie_tol_m
    )
    if pred is None:
        return None, False
    if ideal is None or out[ideal].predicted_miss_m is None:
        return pred, ptie
    if out[pred].predicted_miss_m - out[ideal].predicted_miss_m > switch_margin_m:
        return pred, ptie
    return ideal, tie


# --- the state machine -----------------------------------------------------------------------


class Advisor:
    """Holds the alerting state between updates. Pure: no I/O, no clock of its own."""

    def __init__(self, config: Config, *, reference_sysid: int | None = None):
        self.config = config
        self.settings = config.alerting
        self.reference_sysid = reference_sysid
        self.state = AlertState.CLEAR
        self.strategy: Strategy | None = None
        self.tie_break = False
        self.switches = 0
        self.released_at: float | None = None
        self.plane: TangentPlane | None = None
        self.engaged_prediction_m: float | None = None
        self.engaged_courses: dict[int, float] = {}

    # -- helpers --

    def _tracks(self, states: Sequence[VehicleState], now: float) -> tuple[Track, Track]:
        if len(states) != 2:
            raise InvalidInputError(f"need exactly two vehicles, got {len(states)}")
        a, b = states
        if a.sysid == b.sysid:
            raise InvalidInputError(f"both vehicles have system id {a.sysid}")
        for s in states:
            s.validate()
        if self.plane is None:
            self.plane = TangentPlane(a.lat_rad, a.lon_rad, 0.0)
        ta = to_track(a, self.plane, self.config.airframe_of(a.sysid))
        tb = to_track(b, self.plane, self.config.airframe_of(b.sysid))
        return _pair_order(ta.at(now), tb.at(now), self.reference_sysid)

    def _last_moment(self, ref: Track, other: Track, now: float) -> tuple[float, float]:
        """(seconds from now until the last moment, best predicted miss if commanded now)."""
        st = self.settings
        need = st.required_miss_m + st.engage_margin_m

        def best(wait: float) -> float:
            t_eff = now + wait + st.latency_s
            _, out = outcomes(ref.at(t_eff), other.at(t_eff))
            return max((o.predicted_miss_m for o in out.values() if o.admissible), default=0.0)

        m0 = best(0.0)
        if m0 < need:
            return 0.0, m0
        t_cpa, _ = straight_line_cpa(ref, other)
        hi = max(t_cpa, 0.0)
        # coarse scan for the first wait that is too late, then bisection
        lo = 0.0
        n = 12
        for k in range(1, n + 1):
            w = hi * k / n
            if best(w) < need:
                hi = w
                break
            lo = w
        else:
            return hi, m0
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            if best(mid) >= need:
                lo = mid
            else:
                hi = mid
            if hi - lo < 0.01:
                break
        return lo, m0

    def _recovery_miss(self, ref: Track, other: Track) -> float:
        """Closest approach if both turned back now, at their maximum rate, to the courses they
        flew when the advisory engaged, then flew straight (``stay`` recovery: straight on).

        Sampled over the return and 60 s beyond at 0.05 s along exact arcs; the range only
        grows after the last turn ends and the pair is opening (straight flight)."""
        if self.settings.recovery is Recovery.STAY or not self.engaged_courses:
            return math.inf
        t = np.arange(0.0, 60.0, 0.05)
        paths = []
        for tr in (ref, other):
            target = self.engaged_courses.get(tr.sysid, tr.course)
            err = (target - tr.course + math.pi) % (2.0 * math.pi) - math.pi
            w = math.copysign(tr.max_turn_rate, err)
            t_turn = abs(err) / tr.max_turn_rate
            tt = np.minimum(t, t_turn)
            # heading course + w tt, position: arc for tt then straight for t - tt
            h = 0.5 * w * tt
            chord = tr.speed_mps * tt * np.sinc(h / np.pi)
            n = tr.north_m + chord * np.cos(tr.course + h)
            e = tr.east_m + chord * np.sin(tr.course + h)
            c_end = tr.course + w * tt
            n = n + tr.speed_mps * (t - tt) * np.cos(c_end)
            e = e + tr.speed_mps * (t - tt) * np.sin(c_end)
            paths.append((n, e))
        d = np.hypot(paths[0][0] - paths[1][0], paths[0][1] - paths[1][1])
        return float(d.min())

    def _commands(self, strategy: Strategy, ref: Track, other: Track) -> dict[int, Command]:
        cmds = {}
        for track, sigma in ((ref, strategy.sigma1), (other, strategy.sigma2)):
            af = track.airframe
            cmds[track.sysid] = Command(track.sysid, af.command, sigma * af.max_control)
        return cmds

    # -- the update --

    def update(self, states: Sequence[VehicleState], now_s: float) -> Advisory:
        st = self.settings
        try:
            ref, other = self._tracks(states, now_s)
        except AdvisorError as e:
            return Advisory(
                now_s,
                self.state,
                self.strategy,
                reason=str(e),
                error=str(e),
                switches=self.switches,
            )
        stale = tuple(
            s.sysid
            for s in states
            if now_s - s.time_s > st.max_state_age_s or s.time_s - now_s > FUTURE_TOL_S
        )
        if stale:
            ages = ", ".join(f"{s.sysid}: {now_s - s.time_s:.2f} s" for s in states)
            cmds: dict[int, Command] = {}
            if self.state is AlertState.RESOLUTION and self.strategy is not None:
                # the vehicle with fresh data keeps flying its half of the committed strategy
                # (its command depends on nothing stale); the stale one gets nothing
                cmds = {
                    k: c
                    for k, c in self._commands(self.strategy, ref, other).items()
                    if k not in stale
                }
            return Advisory(
                now_s,
                self.state,
                self.strategy,
                stale=stale,
                commands=cmds,
                switches=self.switches,
                tracks=(ref, other),
                reason=(
                    f"stale state of {', '.join(map(str, stale))}, no command to it "
                    f"(ages {ages}; limit {st.max_state_age_s:g} s)"
                ),
            )

        rng = math.hypot(other.north_m - ref.north_m, other.east_m - ref.east_m)
        t_cpa, unresolved = straight_line_cpa(ref, other)
        separated = vertically_separated(ref, other, max(t_cpa, 0.0), st.vertical_separation_m)
        # within the look-ahead, or (slow closure) already within the alert range
        near = t_cpa <= st.look_ahead_s or rng <= st.alert_range_m
        conflict = (not separated) and t_cpa > 0.0 and near and unresolved < st.required_miss_m
        common = {
            "unresolved_miss_m": unresolved,
            "time_to_cpa_s": t_cpa,
            "range_m": rng,
            "switches": self.switches,
            "tracks": (ref, other),
        }
        events: list[str] = []

        if self.state is not AlertState.RESOLUTION:
            if not conflict:
                if self.state is AlertState.CLEAR_OF_CONFLICT and (
                    now_s - (self.released_at or now_s) < st.release_hold_s
                ):
                    return Advisory(
                        now_s, self.state, recovery=st.recovery, reason="released", **common
                    )
                if self.state is not AlertState.CLEAR:
                    events.append("clear")
                self.state = AlertState.CLEAR
                why = "vertically separated" if separated else "no conflict within look-ahead"
                return Advisory(now_s, self.state, reason=why, events=tuple(events), **common)
            try:
                wait, best_now = self._last_moment(ref, other, now_s)
                t_eff = now_s + st.latency_s
                nd, out = outcomes(ref.at(t_eff), other.at(t_eff))
            except AdvisorError as e:
                self.state = AlertState.TRAFFIC
                return Advisory(
                    now_s,
                    self.state,
                    reason=f"conflict, cannot advise: {e}",
                    error=str(e),
                    **common,
                )
            if wait > st.engage_lead_s:
                if self.state is not AlertState.TRAFFIC:
                    events.append("traffic")
                self.state = AlertState.TRAFFIC
                return Advisory(
                    now_s,
                    self.state,
                    last_moment_s=wait,
                    nondimensional=nd,
                    outcomes=out,
                    reason=f"conflict predicted; {wait:.1f} s until the last moment to act",
                    events=tuple(events),
                    note=_note(nd),
                    **common,
                )
            strategy, tie = choose(out, st.tie_tol_m, st.switch_margin_m)
            if strategy is None:
                self.state = AlertState.TRAFFIC
                return Advisory(now_s, self.state, reason="no admissible strategy", **common)
            self.state = AlertState.RESOLUTION
            self.strategy, self.tie_break = strategy, tie
            self.engaged_prediction_m = out[strategy].predicted_miss_m
            self.engaged_courses = {ref.sysid: ref.course, other.sysid: other.course}
            late = (
                ""
                if best_now >= st.required_miss_m + st.engage_margin_m
                else (f"; late: best achievable {best_now:.1f} m is below required + margin")
            )
            events.append("engage")
            if tie:
                events.append("tie-break")
            return self._resolution(
                now_s,
                ref,
                other,
                nd,
                out,
                common,
                tuple(events),
                f"engage {strategy.value}" + late,
                wait,
            )

        # in resolution
        opening = _range_rate(ref, other) > 0.0
        if opening and t_cpa <= 0.0 and rng >= st.required_miss_m:
            back = self._recovery_miss(ref, other)
            if back < st.required_miss_m:
                opening = False  # returning to the courses flown before would close again
                hold = f"; holding: the way back to the previous courses comes {back:.0f} m close"
            else:
                hold = ""
        else:
            hold = ""
        if opening and t_cpa <= 0.0 and rng >= st.required_miss_m:
            self.state = AlertState.CLEAR_OF_CONFLICT
            self.released_at = now_s
            released = self.strategy
            self.strategy = None
            return Advisory(
                now_s,
                self.state,
                released,
                recovery=st.recovery,
                reason=f"closest approach passed, {rng:.0f} m apart: release",
                events=("release",),
                **common,
            )
        t_eff = now_s + st.latency_s
        try:
            nd, out = outcomes(ref.at(t_eff), other.at(t_eff))
        except AdvisorError as e:
            return Advisory(
                now_s,
                self.state,
                self.strategy,
                reason=f"holding, no command: {e}",
                error=str(e),
                **common,
            )
        cur = out[self.strategy]
        best, _ = _decide(
            {s: (o.predicted_miss_m, o.predicted_time_s) for s, o in out.items()}, st.tie_tol_m
        )
        reason = f"holding {self.strategy.value}{hold}"
        if best is not None and best is not self.strategy:
            if not cur.admissible:
                reason = f"{self.strategy.value} no longer admissible: switch to {best.value}"
            elif out[best].predicted_miss_m - cur.predicted_miss_m > st.switch_margin_m:
                reason = (
                    f"{best.value} beats {self.strategy.value} by "
                    f"{out[best].predicted_miss_m - cur.predicted_miss_m:.1f} m: switch"
                )
            else:
                best = None
            if best is not None:
                self.strategy = best
                self.switches += 1
                common["switches"] = self.switches
                events.append("switch")
        return self._resolution(now_s, ref, other, nd, out, common, tuple(events), reason, 0.0)

    def _resolution(self, now_s, ref, other, nd, out, common, events, reason, wait) -> Advisory:
        o = out[self.strategy]
        lat = self.settings.latency_s
        return Advisory(
            now_s,
            AlertState.RESOLUTION,
            self.strategy,
            self.tie_break,
            predicted_miss_m=o.predicted_miss_m,
            ideal_miss_m=o.ideal_miss_m,
            maneuver_time_s=None if o.predicted_time_s is None else o.predicted_time_s + lat,
            last_moment_s=wait,
            commands=self._commands(self.strategy, ref, other),
            nondimensional=nd,
            outcomes=out,
            reason=reason,
            events=events,
            note=_note(nd),
            **common,
        )


def _range_rate(a: Track, b: Track) -> float:
    dn, de = b.north_m - a.north_m, b.east_m - a.east_m
    vn = b.speed_mps * math.cos(b.course) - a.speed_mps * math.cos(a.course)
    ve = b.speed_mps * math.sin(b.course) - a.speed_mps * math.sin(a.course)
    r = math.hypot(dn, de)
    return (dn * vn + de * ve) / r if r > 0 else 0.0


def _note(nd: Nondimensional) -> str:
    if abs(nd.speed_ratio - 1.0) < 1e-9:
        return ""
    return EQUAL_SPEED_NOTE.format(nu=nd.speed_ratio)
