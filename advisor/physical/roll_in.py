"""How a turn command bites: turn-rate profiles with latency and roll-in, as constant pieces.

A vehicle flying at turn rate r0 is commanded, after a delay, to turn at its maximum rate in
one sense. Its turn rate follows its airframe's response:

* fixed wing, roll-rate limit p: the bank ramps linearly to ±max_bank, and the turn rate is
  g tan(bank)/V. Over a piece from bank b_a to b_b the *mean* turn rate is exact:
  (g/V) (ln cos b_a - ln cos b_b) / (b_b - b_a), so headings at the breakpoints are exact;
* fixed wing, time constant τ: bank = b_t + (b_0 - b_t) e^{-t/τ}; pieces over 7τ with the mean
  rate by Simpson's rule (the bank is then within 0.1 % of its target, and held there);
* multirotor, yaw-acceleration limit a: the rate ramps linearly (mean rate exact) to its
  largest path turn at its speed (the yaw-rate limit, or max_accel/V where smaller);
* multirotor, time constant τ: rate = r_t + (r_0 - r_t) e^{-t/τ} (mean rate exact), over 7τ.

Each ramp is cut into ``PIECES`` (``LAG_PIECES``) pieces; positions then differ from the
continuous response by centimetres (tests compare with scipy's integration of it). The
result feeds ``closest_approach.first_cpa_piecewise``.
"""

from __future__ import annotations

import bisect
import functools
import itertools
import math
from dataclasses import dataclass

import numpy as np

from .airframes import Airframe, G

PIECES = 6  # pieces of a linear ramp (mean rates exact)
LAG_PIECES = 14  # pieces of a first-order response
LAG_HORIZON = 7.0  # time constants after which it is taken as settled (e^-7 < 0.1 %)
#: Profiles and merges remembered (pure functions of hashable, frozen inputs): one last-moment
#: search asks for the same few roll-ins ~26 times (the tracks' turn rates do not change
#: while it scans its waits), and consecutive cycles ask again.
CACHE_SIZE = 4096


@dataclass(frozen=True)
class RateProfile:
    """Piecewise-constant turn rate: ``rates[k]`` (rad/s) for ``durations[k]`` (s); the last
    piece lasts for ever (``math.inf``)."""

    durations: tuple[float, ...]
    rates: tuple[float, ...]

    def rate_at(self, t: float) -> float:
        """The turn rate (rad/s) at ``t`` seconds from the profile's start."""
        acc = 0.0
        for d, r in zip(self.durations, self.rates, strict=True):
            acc += d
            if t < acc:
                return r
        return self.rates[-1]


def linspace(start: float, stop: float, num: int) -> list[float]:
    """``np.linspace(start, stop, num)`` (``num`` ≥ 2) as a list of floats, bit for bit, without
    its array overhead: numpy 2's algorithm, step = (stop - start)/(num - 1), the k-th point
    k·step + start (one rounded product, one rounded sum: no fused multiply-add in either),
    the last point ``stop`` itself; where the step rounds to 0, (k/(num - 1))·(stop - start) +
    start. ``start``, ``stop``: the ends (any unit); ``num``: the number of points."""
    div = num - 1
    delta = stop - start
    step = delta / div
    if step == 0:
        pts = [k / div * delta + start for k in range(div)]
    else:
        pts = [k * step + start for k in range(div)]
    pts.append(stop)
    return pts


def _mean_tan_rate(b_a: float, b_b: float, speed: float) -> float:
    if abs(b_b - b_a) < 1e-12:
        return G * math.tan(0.5 * (b_a + b_b)) / speed
    return G / speed * (math.log(math.cos(b_a)) - math.log(math.cos(b_b))) / (b_b - b_a)


@functools.lru_cache(maxsize=CACHE_SIZE)
def profile(
    airframe: Airframe, speed_mps: float, current_rate: float, sense: int, delay_s: float
) -> RateProfile:
    """Turn-rate profile when, after ``delay_s`` (s) at ``current_rate`` (rad/s), the vehicle
    flying at ``speed_mps`` (m/s) is commanded to its maximum turn in ``sense`` (+1 right,
    -1 left, 0 wings level / no yaw). Returns the pieces (module docstring), the last one
    lasting for ever at the final rate.

    ``airframe``: the vehicle's ``Airframe``, whose kind (fixed wing or multirotor), limit
    (``max_bank`` rad or ``max_yaw_rate`` rad/s) and response (rate limit or time constant)
    shape the ramp, which starts from the current turn clamped to that limit."""
    durs: list[float] = []
    rates: list[float] = []
    if delay_s > 0.0:
        durs.append(delay_s)
        rates.append(current_rate)
    if airframe.is_fixed_wing:
        final = _fixed_wing_roll_in(airframe, speed_mps, current_rate, sense, durs, rates)
    else:
        final = _multirotor_roll_in(airframe, speed_mps, current_rate, sense, durs, rates)
    durs.append(math.inf)
    rates.append(final)
    return RateProfile(tuple(durs), tuple(rates))


def _fixed_wing_roll_in(airframe, speed_mps, current_rate, sense, durs, rates) -> float:
    """Appends the roll-in pieces (s, rad/s) of a fixed wing to ``durs``, ``rates``; returns
    the final turn rate (rad/s)."""
    resp = airframe.response
    b_max = airframe.max_bank
    b0 = max(-b_max, min(b_max, airframe.control_of(current_rate, speed_mps)))
    bt = sense * b_max
    if resp.rate_limit is not None:
        t_r = abs(bt - b0) / resp.rate_limit
        if t_r > 0.0:
            bank = linspace(b0, bt, PIECES + 1)
            for a, b in itertools.pairwise(bank):
                durs.append(t_r / PIECES)
                rates.append(_mean_tan_rate(float(a), float(b), speed_mps))
    else:
        tau = resp.time_constant_s
        if b0 != bt:

            def rate(t: float) -> float:
                return G * math.tan(bt + (b0 - bt) * math.exp(-t / tau)) / speed_mps

            edges = linspace(0.0, LAG_HORIZON * tau, LAG_PIECES + 1)
            for ta, tb in itertools.pairwise(edges):
                durs.append(float(tb - ta))
                rates.append((rate(ta) + 4.0 * rate(0.5 * (ta + tb)) + rate(tb)) / 6.0)
    return airframe.turn_rate_of(bt, speed_mps)


def _multirotor_roll_in(airframe, speed_mps, current_rate, sense, durs, rates) -> float:
    """Appends the turn-rate pieces (s, rad/s) of a multirotor to ``durs``, ``rates``; returns
    the final turn rate (rad/s): its largest path turn at ``speed_mps`` (m/s), reached at its
    yaw response."""
    resp = airframe.response
    r_max = airframe.max_turn_rate(speed_mps)
    r0 = max(-r_max, min(r_max, current_rate))
    rt = sense * r_max
    if resp.rate_limit is not None:
        t_r = abs(rt - r0) / resp.rate_limit
        if t_r > 0.0:
            lvl = linspace(r0, rt, PIECES + 1)
            for a, b in itertools.pairwise(lvl):
                durs.append(t_r / PIECES)
                rates.append(float(0.5 * (a + b)))
    else:
        tau = resp.time_constant_s
        if r0 != rt:
            edges = linspace(0.0, LAG_HORIZON * tau, LAG_PIECES + 1)
            for ta, tb in itertools.pairwise(edges):
                mean = rt + (r0 - rt) * tau * (math.exp(-ta / tau) - math.exp(-tb / tau)) / (
                    tb - ta
                )
                durs.append(float(tb - ta))
                rates.append(float(mean))
    return rt


@functools.lru_cache(maxsize=CACHE_SIZE)
def merge(p1: RateProfile, p2: RateProfile, time_unit_s: float, rate_unit: float):
    """Both vehicles' profiles on common breakpoints, non-dimensional (durations in units of
    ``time_unit_s``, rates in units of ``rate_unit`` rad/s), as arrays for the kernel. The
    infinite last piece becomes a long finite one. Returns (durations, rates of vehicle 1,
    rates of vehicle 2).

    ``p1``, ``p2``: the ``RateProfile`` of vehicle 1 (the reference) and vehicle 2 (s,
    rad/s), from the same instant; ``time_unit_s`` is 1/ω1max (s) and ``rate_unit`` ω1max
    (rad/s) of the reference, so the result is in the paper's units for
    ``closest_approach.first_cpa_piecewise``. The last piece lasts 1e7 (in 1/ω1max). The
    arrays are shared between callers (remembered): read-only."""
    # the breakpoints are the same sequential sums as ``np.cumsum``'s (and as ``rate_at``'s
    # running total), so a bisection on them finds the piece ``rate_at`` finds by its scan
    c1 = list(itertools.accumulate(p1.durations[:-1]))
    c2 = list(itertools.accumulate(p2.durations[:-1]))
    edges = sorted({0.0, *c1, *c2})
    ends = edges[1:]
    mids = [a + 0.5 * (b - a) for a, b in zip(edges, ends, strict=False)]
    mids.append(edges[-1] + 1.0)
    durs = [(b - a) / time_unit_s for a, b in zip(edges, ends, strict=False)]
    durs.append(1e7)
    q1, q2 = p1.rates, p2.rates
    r1 = [q1[bisect.bisect_right(c1, m)] / rate_unit for m in mids]
    r2 = [q2[bisect.bisect_right(c2, m)] / rate_unit for m in mids]
    out = np.array(durs), np.array(r1), np.array(r2)
    for a in out:
        a.flags.writeable = False
    return out


def switched_profile(
    airframe: Airframe,
    speed_mps: float,
    current_rate: float,
    sense: int,
    switch_s: float,
) -> RateProfile:
    """``profile`` (no delay) flown until ``switch_s`` (s from its start), then commanded wings
    level / yaw rate 0: the roll-out from the turn rate reached then (the piece cut at
    ``switch_s`` keeps its mean rate). The unequal-speed family's switch to straight flight.

    ``airframe``, ``speed_mps`` (m/s), ``current_rate`` (rad/s) and ``sense`` (+1 right, -1
    left) as in ``profile``; ``switch_s`` ≥ 0."""
    turn = profile(airframe, speed_mps, current_rate, sense, 0.0)
    return switched_from(turn, switch_s, lambda r: profile(airframe, speed_mps, r, 0, 0.0))


def switched_from(turn: RateProfile, switch_s: float, roll_out) -> RateProfile:
    """``switched_profile`` from its parts: ``turn``, the profile flown (``profile`` with no
    delay), cut at ``switch_s`` (s from its start), then ``roll_out(rate)``, the roll-out
    profile from the turn rate reached then (rad/s; ``profile`` to sense 0 with no delay), so
    that a caller holding them need not look them up again."""
    durs: list[float] = []
    rates: list[float] = []
    acc, rate_then = 0.0, turn.rates[-1]
    for d, r in zip(turn.durations, turn.rates, strict=True):
        if acc + d >= switch_s:
            if switch_s > acc:
                durs.append(switch_s - acc)
                rates.append(r)
            rate_then = r
            break
        durs.append(d)
        rates.append(r)
        acc += d
    out = roll_out(rate_then)
    return RateProfile(tuple(durs) + out.durations, tuple(rates) + out.rates)


def straightening_delay_s(airframe: Airframe, speed_mps: float, rate: float) -> float:
    """How much later than the command an instantaneous switch to straight flight would leave
    the same heading: ∫ r(t)/r0 dt over the roll-out from turn rate ``rate`` (rad/s, r0) at
    ``speed_mps`` (m/s). 0 for ``rate`` 0. In seconds; ``airframe`` shapes the roll-out."""
    if rate == 0.0:
        return 0.0
    p = profile(airframe, speed_mps, rate, 0, 0.0)
    turned = sum(d * r for d, r in zip(p.durations[:-1], p.rates[:-1], strict=True))
    return max(turned / rate, 0.0)
