"""One vehicle resolving the conflict alone: its partner does not comply or may not be commanded.

The partner's future is not known, only its observed motion. ``robust_alone`` takes for the
maneuvering vehicle the sense (right, left or straight) whose *worse* predicted miss over two
hypotheses of the partner is largest: the partner holds its current turn, or it flies straight
on. Each miss is the certified first closest approach of the maneuvering vehicle's roll-in
against the partner at a constant rate (``one_sided.one_sided``). Misses within ``tie_tol_m``
tie, and the shorter maneuver wins (the paper's rule, Section VI). ``hold_alone`` keeps a sense
once flown unless another beats it by more than the switch margin (no flip-flop).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from .airframes import AlertSettings
from .commands import Command
from .encounter import Track
from .one_sided import one_sided
from .roll_in import profile
from .third_party import track_miss_m

SENSE_WORDS = {1: "RIGHT", -1: "LEFT", 0: "STRAIGHT"}
SENSE_LETTERS = {1: "R", -1: "L", 0: "S"}


@dataclass(frozen=True)
class Alone:
    """Vehicle ``sysid`` maneuvers alone against ``partner_sysid``: ``sense`` (+1 right,
    -1 left, 0 straight; None when no sense has a closest approach), its worse-case predicted
    miss (m) and time to that closest approach (s, from the tracks' instant), and every sense's
    (miss m, time s) under the worse hypothesis (``by_sense``)."""

    sysid: int
    partner_sysid: int
    sense: int | None
    miss_m: float | None
    time_s: float | None
    by_sense: Mapping[int, tuple[float | None, float | None]]

    @property
    def label(self) -> str:
        """E.g. ``"V2 R alone"``."""
        letter = "-" if self.sense is None else SENSE_LETTERS[self.sense]
        return f"V{self.sysid} {letter} alone"

    def to_dict(self) -> dict:
        """The one-sided plan in the advisory JSON."""
        return {
            "sysid": self.sysid,
            "partner_sysid": self.partner_sysid,
            "sense": self.sense,
            "miss_m": self.miss_m,
            "time_s": self.time_s,
            "by_sense": {
                SENSE_LETTERS[k]: {"miss_m": m, "time_s": t} for k, (m, t) in self.by_sense.items()
            },
        }


def _worse(a: tuple, b: tuple) -> tuple[float | None, float | None]:
    """The worse of two (miss, time) outcomes; a missing closest approach (None) is unknown,
    so the other one stands."""
    if a[0] is None:
        return b
    if b[0] is None:
        return a
    return a if a[0] <= b[0] else b


def robust_alone(
    own: Track,
    partner: Track,
    tie_tol_m: float,
    thirds: Sequence[Track] = (),
    settings: AlertSettings | None = None,
) -> Alone:
    """The best sense for ``own`` alone against ``partner`` (module docstring); both tracks at
    the same instant (m, rad, s); ``tie_tol_m``: misses within this (m) tie, the shorter
    maneuver wins. With ``thirds`` (other vehicles at that instant, dead-reckoned
    along their turns or planned ones) and the ``settings``, each sense's miss is the smaller
    of its miss against the partner and its path's against every third vehicle
    (``third_party.track_miss_m``)."""
    held = one_sided(own, partner, partner.turn_rate, tie_tol_m=tie_tol_m)
    straight = (
        held if partner.turn_rate == 0.0 else one_sided(own, partner, 0.0, tie_tol_m=tie_tol_m)
    )
    by_sense = {
        s: _worse(held.by_sense.get(s, (None, None)), straight.by_sense.get(s, (None, None)))
        for s in (1, -1, 0)
    }
    if thirds and settings is not None:
        for s, (m, t) in by_sense.items():
            if m is None:
                continue
            prof = profile(own.airframe, own.speed_mps, own.turn_rate, s, 0.0)
            by_sense[s] = (min(m, track_miss_m(own, prof, t, thirds, settings)), t)
    best, miss, time = _paper_rule(by_sense, tie_tol_m)
    return Alone(own.sysid, partner.sysid, best, miss, time, by_sense)


def _paper_rule(by_sense, tie_tol_m: float) -> tuple[int | None, float | None, float | None]:
    """Largest miss; within ``tie_tol_m`` (m) of it the shortest time wins."""
    known = {s: v for s, v in by_sense.items() if v[0] is not None}
    if not known:
        return None, None, None
    top = max(v[0] for v in known.values())
    tied = [s for s, v in known.items() if v[0] >= top - tie_tol_m]
    best = min(tied, key=lambda s: (known[s][1] if known[s][1] is not None else 0.0, -known[s][0]))
    return best, known[best][0], known[best][1]


def hold_alone(current: int | None, plan: Alone, switch_margin_m: float) -> Alone:
    """``plan``, but holding the ``current`` sense (if flown) unless the plan's beats it by more
    than ``switch_margin_m`` (m) or it has no closest approach any more."""
    if current is None or plan.sense is None or plan.sense == current:
        return plan
    cur_miss, cur_time = plan.by_sense.get(current, (None, None))
    if cur_miss is None or plan.miss_m - cur_miss > switch_margin_m:
        return plan
    return Alone(plan.sysid, plan.partner_sysid, current, cur_miss, cur_time, plan.by_sense)


def alone_commands(
    own: Track, sense: int | None, partner: Track | None = None
) -> dict[int, Command]:
    """The maneuvering vehicle ``own``'s (its track) command for ``sense`` (its airframe's
    limit, + right; straight
    when None), and, when given, wings level / yaw rate 0 for the ``partner`` (a vehicle in
    GUIDED that does not fly its turn is at least not left loitering)."""
    af = own.airframe
    limit = af.max_control if af.is_fixed_wing else own.max_turn_rate
    cmds = {own.sysid: Command(own.sysid, af.command, (sense or 0) * limit)}
    if partner is not None:
        cmds[partner.sysid] = Command(partner.sysid, partner.airframe.command, 0.0)
    return cmds
