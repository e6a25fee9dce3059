"""The last moment to act: the longest wait before commanding after which the best predicted
miss is still at least the required miss plus the engagement margin.

A coarse scan of ``SCAN_STEPS`` waits up to the straight-line closest approach finds the first
wait that is too late; bisection then narrows it to ``TOLERANCE_S``. A ``hint`` (where the last
moment should be now: the previous cycle's, one cycle on) makes the bisection's first split a
bracket of 2 ``TOLERANCE_S`` around it: when it holds, four evaluations instead of ~8, and the
answer meets the same tolerance (the scan, which guarantees the first failure on its grid, is
never skipped). ``engagement_moment`` is the advisor's: the cooperative last moment, or,
with ``robust_engagement``, no later than the last moment of either vehicle alone.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import AdvisorError
from ..synthesis import closest_approach
from ..synthesis.optimal import T_MAX
from ..synthesis.strategies import STRATEGIES, Strategy
from ..synthesis.switching import MAX_SWITCH_CANDIDATES, best_switch
from .airframes import AlertSettings
from .alone import Alone, robust_alone
from .encounter import Nondimensional, PairClock, Track, pair_at, straight_line_cpa
from .outcomes import SWITCH_GAIN_M, SWITCH_GAIN_R1, Outcome, outcomes
from .roll_in import merge, profile, straightening_delay_s, switched_from

SCAN_STEPS = 12  # waits of the coarse scan, evenly up to the closest approach
BISECTIONS = 30  # at most, after the scan
TOLERANCE_S = 0.01  # the bisection stops when the bracket is narrower (s)


@dataclass(frozen=True)
class LastMoment:
    """``wait_s``: seconds from now until the last moment (0 when already late);
    ``best_now_m``: the best predicted miss (m) if commanded now; ``pair`` and ``outcomes``:
    the pair and every strategy's outcome if commanded now (``outcomes.outcomes`` at now +
    latency)."""

    wait_s: float
    best_now_m: float
    pair: Nondimensional
    outcomes: Mapping[Strategy, Outcome]


def commanded_at(
    ref: Track, other: Track, t_eff: float, *, family: bool = True, alone_misses: bool = True
) -> tuple[Nondimensional, dict[Strategy, Outcome], float]:
    """The pair, every strategy's outcome and the largest predicted (roll-in) miss (m; 0 when
    no strategy is admissible) when the command takes effect at ``t_eff`` (s, the advisor's
    clock).

    ``ref`` (the paper's vehicle 1) and ``other``: the two vehicles' ``Track`` (m, rad, s),
    dead-reckoned along their current turns to ``t_eff`` (``pair_at``) before
    ``outcomes.outcomes`` is evaluated (``family``: with the unequal-speed switches;
    ``alone_misses``: with the partner-does-nothing misses, as there).
    Raises ``InvalidInputError`` where ``outcomes`` does."""
    pair, by_strategy = outcomes(
        *pair_at(ref, other, t_eff), family=family, alone_misses=alone_misses
    )
    best = max((o.predicted_miss_m for o in by_strategy.values() if o.admissible), default=0.0)
    return pair, by_strategy, best


def alone_at(
    ref: Track,
    other: Track,
    t_eff: float,
    sysid: int,
    tie_tol_m: float,
    thirds: Sequence[Track] = (),
    settings: AlertSettings | None = None,
) -> Alone:
    """``alone.robust_alone`` for vehicle ``sysid`` (one of the two tracks ``ref`` and
    ``other``) maneuvering alone when its command takes effect at ``t_eff`` (s), misses within
    ``tie_tol_m`` (m) tied: the tracks dead-reckoned there first; with
    ``thirds`` (at ``t_eff``) and ``settings`` its paths kept clear of them too."""
    a, b = pair_at(ref, other, t_eff)
    own, partner = (a, b) if a.sysid == sysid else (b, a)
    return robust_alone(own, partner, tie_tol_m, thirds, settings)


def last_moment(
    ref: Track,
    other: Track,
    now_s: float,
    settings: AlertSettings,
    alone_sysid: int | None = None,
    hint_s: float | None = None,
) -> LastMoment:
    """The last moment to act for two tracks at ``now_s`` (s), commands taking effect
    ``settings.latency_s`` after they are sent; the miss needed is ``required_miss_m +
    engage_margin_m``. Raises ``InvalidInputError`` where ``outcomes`` does.

    ``ref`` (the paper's vehicle 1) and ``other``: the two vehicles' ``Track`` (m, rad, s).
    The waits scanned run up to the straight-line closest approach of the tracks as given
    (``straight_line_cpa``, from ``ref.time_s``). Returns the ``LastMoment``: the wait (s,
    within ``TOLERANCE_S``; 0 when commanding now already falls short) and the pair and
    outcomes if commanded now. ``alone_sysid``: only that vehicle can maneuver (its partner
    does not comply or may not be commanded): the miss is its worse case alone
    (``alone.robust_alone``), not the cooperative strategies'. ``hint_s``: where the wait is
    expected (s from now; module docstring), or None."""
    need = settings.required_miss_m + settings.engage_margin_m

    def enough(wait: float) -> bool:
        t_eff = now_s + wait + settings.latency_s
        if alone_sysid is not None:
            return (
                alone_at(ref, other, t_eff, alone_sysid, settings.tie_tol_m).miss_m or 0.0
            ) >= need
        return scan.enough(t_eff)

    pair, by_strategy, m0 = commanded_at(ref, other, now_s + settings.latency_s)
    if alone_sysid is not None:
        t_eff = now_s + settings.latency_s
        m0 = alone_at(ref, other, t_eff, alone_sysid, settings.tie_tol_m).miss_m or 0.0
    if m0 < need:
        return LastMoment(0.0, m0, pair, by_strategy)
    scan = _Scan(ref, other, pair, need) if alone_sysid is None else None
    t_cpa, _ = straight_line_cpa(ref, other)
    hi = max(t_cpa, 0.0)
    lo = 0.0
    for k in range(1, SCAN_STEPS + 1):
        w = hi * k / SCAN_STEPS
        if not enough(w):
            hi = w
            break
        lo = w
    else:
        return LastMoment(hi, m0, pair, by_strategy)
    lo, hi = _hinted(enough, lo, hi, hint_s)
    for _ in range(BISECTIONS):
        if hi - lo < TOLERANCE_S:
            break
        mid = 0.5 * (lo + hi)
        if enough(mid):
            lo = mid
        else:
            hi = mid
        if hi - lo < TOLERANCE_S:
            break
    return LastMoment(lo, m0, pair, by_strategy)


def engagement_moment(
    ref: Track,
    other: Track,
    now_s: float,
    settings: AlertSettings,
    free: Sequence[int],
    hint_s: float | None = None,
) -> LastMoment:
    """The last moment the advisor engages by: ``last_moment`` for the pair (alone for the
    one vehicle in ``free`` when only one may be commanded). With both free and
    ``settings.robust_engagement``, the wait is the least of the cooperative one and each
    vehicle's alone (``last_moment(..., alone_sysid=...)``): engaged by then, a partner that
    defects leaves the other the required miss (plus margin) alone, at the cost of an
    earlier, larger maneuver. The pair and outcomes are the cooperative ones either way.

    :param ref: the paper's vehicle 1 (m, rad, s).
    :param other: the other vehicle.
    :param now_s: the advisor's clock, s.
    :param settings: the alerting settings.
    :param free: the system ids that may be commanded (one or both).
    :param hint_s: where the wait is expected (s from now), or None.
    :raises InvalidInputError: where the cooperative (or the one free vehicle's) search does;
        a vehicle's alone search that cannot be made leaves the cooperative wait.
    """
    alone = free[0] if len(free) == 1 else None
    moment = last_moment(ref, other, now_s, settings, alone_sysid=alone, hint_s=hint_s)
    if alone is not None or not settings.robust_engagement or moment.wait_s == 0.0:
        return moment
    wait = moment.wait_s
    for sysid in free:
        try:
            wait = min(wait, last_moment(ref, other, now_s, settings, alone_sysid=sysid).wait_s)
        except AdvisorError:  # no turn model alone (e.g. too slow): the cooperative one stands
            continue
    return LastMoment(wait, moment.best_now_m, moment.pair, moment.outcomes)


class _Scan:
    """``enough`` of the cooperative search: whether the best predicted miss when the
    command takes effect at ``t_eff`` reaches ``need`` — the verdict of ``commanded_at(ref,
    other, t_eff, family=False, alone_misses=False)[2] >= need`` and, where that falls
    short, of the same with ``family=True``, computed from the same floats with less work:

    * only what the best predicted miss depends on: no ideal outcome of the constant pairs,
      no fragility flag, no ``Outcome``; the first strategy whose miss reaches ``need`` ends
      it (``max`` would give the same verdict; not after a NaN, where ``max`` depends on the
      order);
    * what does not change with the wait computed once: the pair's scales, speed ratio and
      turn-rate ratio (the tracks keep their speeds and turns while dead-reckoned), every
      strategy's roll-in profiles and their merge, the propagator's constants
      (``PairClock``);
    * at ν = 1 (or not ``family``) the second evaluation is the first again: skipped.

    ``ref``, ``other``: the two tracks (as given to ``last_moment``); ``pair``: their
    ``Nondimensional`` at any instant (the scales are read from it); ``need``: the miss
    needed (m)."""

    def __init__(self, ref: Track, other: Track, pair: Nondimensional, need: float):
        self.ref, self.other, self.need = ref, other, need
        self.clock = PairClock(ref, other)
        self.length, self.time = pair.length_scale_m, pair.time_scale_s
        self.rate_unit = pair.rate_scale_rps
        self.nu = pair.speed_ratio
        self.omega = pair.omega
        self.look = self.nu != 1.0
        self.buf = np.empty(MAX_SWITCH_CANDIDATES if self.look else 0)
        self.R1 = ref.speed_mps / ref.max_turn_rate
        self.delays: dict[tuple[int, int], float] = {}  # (vehicle, sense): straightening, s
        self.strategies = []
        for s in STRATEGIES:
            p1 = profile(ref.airframe, ref.speed_mps, ref.turn_rate, s.sigma1, 0.0)
            p2 = profile(other.airframe, other.speed_mps, other.turn_rate, s.sigma2, 0.0)
            merged = merge(p1, p2, self.time, self.rate_unit)
            self.strategies.append((s.sigma1, s.sigma2, p1, p2, merged))

    def _state(self, t_eff: float) -> tuple[float, float, float]:
        """The pair's (x, y, θ) at ``t_eff`` as ``nondimensional(*pair_at(...))`` has them."""
        na, ea, ca, nb, eb, cb = self.clock.planar(t_eff)
        R1 = self.R1
        dn = nb - na
        de = eb - ea
        c, s = math.cos(ca), math.sin(ca)
        y = (dn * c + de * s) / R1
        x = (-dn * s + de * c) / R1
        theta = (cb - ca) % (2.0 * math.pi)
        return x, y, theta

    def enough(self, t_eff: float) -> bool:
        """The verdict at ``t_eff`` (s, the advisor's clock; class docstring)."""
        x, y, th = self._state(t_eff)
        need, length, nu = self.need, self.length, self.nu
        ok = closest_approach.OK
        kernel = closest_approach.first_cpa_piecewise
        constant: list[float | None] = []
        best: float | None = None
        for _, _, _, _, (durs, r1, r2) in self.strategies:
            _, rp, status = kernel(x, y, th, nu, durs, r1, r2)
            if status != ok:
                constant.append(None)
                continue
            m = rp * length
            constant.append(m)
            best, stop = _better(best, m, need)
            if stop:
                return True
        if (0.0 if best is None else best) >= need:
            return True
        if not self.look:
            return False  # the family's evaluation would be this one again
        best = None
        for (sigma1, sigma2, p1, p2, _), m in zip(self.strategies, constant, strict=True):
            switched = self._switched(x, y, th, sigma1, sigma2, p1, p2, m)
            m = switched if switched is not None else m
            if m is None:
                continue
            best, stop = _better(best, m, need)
            if stop:
                return True
        return (0.0 if best is None else best) >= need

    def _switched(self, x, y, th, sigma1, sigma2, p1, p2, constant_m) -> float | None:
        """The predicted miss (m) with the slower vehicle's switch to straight flight where
        ``outcomes._with_switch`` would keep it, else None (the constant pair's
        ``constant_m`` stands). ``x``, ``y``, ``th``: the state; ``sigma1``, ``sigma2``: the
        strategy's senses; ``p1``, ``p2``: its roll-in profiles."""
        length, time, nu = self.length, self.time, self.nu
        s1, s2 = float(sigma1), self.omega * sigma2
        Ti, ri, status_i = closest_approach.first_cpa(x, y, th, s1, s2, nu, T_MAX)
        if status_i != closest_approach.OK:
            return None
        floor = ri * length / length + SWITCH_GAIN_R1
        vehicle, ts, _, _ = best_switch(x, y, th, s1, s2, nu, Ti, floor, T_MAX, self.buf)
        if vehicle == 0:
            return None
        track = self.ref if vehicle == 1 else self.other
        sense = sigma1 if vehicle == 1 else sigma2
        delay = self.delays.get((vehicle, sense))
        if delay is None:
            full_rate = sense * track.max_turn_rate
            delay = straightening_delay_s(track.airframe, track.speed_mps, full_rate)
            self.delays[vehicle, sense] = delay
        command_in = max(ts * time - delay, 0.0)
        airframe, speed = track.airframe, track.speed_mps
        sw = switched_from(
            p1 if vehicle == 1 else p2,
            command_in,
            lambda r: profile(airframe, speed, r, 0, 0.0),
        )
        q1, q2 = (sw, p2) if vehicle == 1 else (p1, sw)
        # a new profile every time (the switch moves with the state): not worth remembering
        durs, r1, r2 = merge.__wrapped__(q1, q2, time, self.rate_unit)
        _, rq, status = closest_approach.first_cpa_piecewise(x, y, th, nu, durs, r1, r2)
        if status != closest_approach.OK:
            return None
        if constant_m is not None and rq * length <= constant_m + SWITCH_GAIN_M:
            return None
        return rq * length


def _better(best: float | None, m: float, need: float) -> tuple[float | None, bool]:
    """``max`` of the misses so far (``best``, None before the first) and ``m``, folded as
    Python's ``max`` folds them (a later value replaces only a smaller one: a NaN first
    stays), and whether the verdict is already ``>= need`` whatever follows (later values
    can only raise a best that is not NaN, and a NaN is never ``>= need``)."""
    if best is None or m > best:
        best = m
    return best, best >= need


def _hinted(enough, lo: float, hi: float, hint_s: float | None) -> tuple[float, float]:
    """The bracket [``lo``, ``hi``] (s; ``enough(lo)``, not ``enough(hi)``) narrowed around
    ``hint_s`` as far as ``enough`` confirms it: to 2 ``TOLERANCE_S`` when the hint is right
    (a previous answer lies up to ``TOLERANCE_S`` below the last moment, and the encounter
    drifts a few ms a cycle), else by what the two evaluations showed."""
    if hint_s is None:
        return lo, hi
    centre = hint_s + 0.5 * TOLERANCE_S
    if not lo + TOLERANCE_S < centre < hi - TOLERANCE_S:
        return lo, hi
    a, b = centre - TOLERANCE_S, centre + TOLERANCE_S
    if not enough(a):
        return lo, a
    if enough(b):
        return b, hi
    return a, b


#: A previous last moment older than this (s) gives no hint.
HINT_MAX_AGE_S = 0.5


def hint_from(previous: tuple[float, float] | None, now_s: float) -> float | None:
    """Where the last moment should be at ``now_s`` (s from then): the ``previous`` one
    (advisor time s, wait s), that much later; None without one within ``HINT_MAX_AGE_S``."""
    if previous is None or not 0.0 < now_s - previous[0] <= HINT_MAX_AGE_S:
        return None
    return previous[1] - (now_s - previous[0])
