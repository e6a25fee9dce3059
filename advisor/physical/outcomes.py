"""What each of the four strategies would give if commanded at one instant, in metres and seconds.

The *ideal* outcome is the paper's: both vehicles at their maximum turn rate at once (constant
rates, with the speed ratio ν). The *predicted* outcome flies each airframe's roll-in
(``roll_in``) as piecewise-constant rates. Both come from the closest-approach kernel
(``advisor.synthesis.closest_approach``) in the paper's units and are scaled back here.

At ν ≠ 1 a strategy may include the slower vehicle's switch to straight flight
(``synthesis.switching.best_switch``): its ``StraightPlan`` says which vehicle and when its
wings-level (yaw rate 0) command is due, early by the roll-out's equivalent delay
(``roll_in.straightening_delay_s``) so that the heading it keeps is the ideal one. The predicted
miss then flies that command through the roll-out; the plan is kept only where that predicted
miss beats the strategy flown without it.

Each outcome also says what is left if the partner does nothing (``miss_alone_m``,
``miss_partner_straight_m``): one vehicle flies its half of the strategy (its roll-in to the
strategy's sense for it, without the switch to straight flight) while the other, commanded
nothing, flies on straight — through its roll-out to turn rate 0 (``roll_in.profile`` with
sense 0, from its current turn; an instant of nothing for a vehicle already straight). That is
what "does nothing" looks like for a vehicle that was turning because it was told to; a
vehicle that keeps its own turn is ``one_sided``'s partner instead.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from ..errors import InvalidInputError
from ..synthesis import closest_approach
from ..synthesis.optimal import SPEED_RATIO_MAX, SPEED_RATIO_MESSAGE, SPEED_RATIO_MIN, T_MAX
from ..synthesis.strategies import STRATEGIES, Strategy
from ..synthesis.switching import MAX_SWITCH_CANDIDATES, best_switch
from .encounter import Nondimensional, Track, nondimensional
from .one_sided import pair_cpa
from .roll_in import RateProfile, merge, profile, straightening_delay_s, switched_profile

EQUAL_SPEED_NOTE = (
    "speed ratio {nu:.3g}: the strategies are the unequal-speed family (max-rate turns, the "
    "slower vehicle possibly switching to straight flight), evaluated directly; the paper's "
    "dispersal curves assume equal speeds"
)

#: An outcome whose range opens by less than this (m/s) after its closest approach before
#: closing again is fragile: about the velocity noise of GPS telemetry.
FRAGILE_RDOT_MPS = 0.5

#: A switch to straight flight must gain more than this (in R1, ideal; in m, predicted).
SWITCH_GAIN_R1 = 1e-9
SWITCH_GAIN_M = 1e-3


@dataclass(frozen=True)
class StraightPlan:
    """The slower vehicle's switch to straight flight within a strategy: vehicle ``sysid``
    gets wings level (bank 0) or yaw rate 0 ``command_in_s`` seconds after the moment the
    strategy's command takes effect; ``ideal_s``: when the paper's model (instant rates) goes
    straight, from the same moment."""

    sysid: int
    command_in_s: float
    ideal_s: float

    def to_dict(self) -> dict[str, float | int]:
        """``{"sysid", "command_in_s", "ideal_s"}`` for ``advise --json``."""
        return {"sysid": self.sysid, "command_in_s": self.command_in_s, "ideal_s": self.ideal_s}


@dataclass(frozen=True)
class Outcome:
    """What one strategy would give if commanded now: misses in metres, times in seconds
    from the moment the command takes effect (now + latency). ``None`` where the kernel found
    no closest approach (the strategy is not admissible). ``straight``: the slower vehicle's
    switch to straight flight when the strategy includes one (ν ≠ 1), else ``None``.
    ``fragile``: at its (ideal) closest approach the range opens by less than
    ``FRAGILE_RDOT_MPS`` before closing again (``closest_approach.peak_opening_rate``): noise
    that small in the telemetry can remove that closest approach, and the pair then comes
    closer, later.

    ``miss_alone_m``: by system id of the vehicle that maneuvers alone, the predicted miss (m)
    when it flies its half of the strategy (its roll-in to the strategy's sense) and the other
    flies straight on (its roll-out to turn rate 0; module docstring), ``None`` where the
    kernel finds no closest approach. ``miss_partner_straight_m``: the worse (smaller) of the
    two, ``None`` when either is ``None`` or when not computed (an ``Outcome`` built by hand)."""

    strategy: Strategy
    predicted_miss_m: float | None
    predicted_time_s: float | None
    ideal_miss_m: float | None
    ideal_time_s: float | None
    straight: StraightPlan | None = None
    fragile: bool = False
    miss_partner_straight_m: float | None = None
    miss_alone_m: Mapping[int, float | None] = field(default_factory=dict, hash=False)

    @property
    def admissible(self) -> bool:
        """True when the predicted (roll-in) closest approach exists."""
        return self.predicted_miss_m is not None


_warm = False


def warm_up() -> None:
    """Load (or compile, the first time on a machine) the compiled kernels ``outcomes`` uses at
    ν ≠ 1, once per process: the first unequal-speed conflict must not wait seconds on the
    compiler inside an advisory cycle (a lockstep simulator then resends its instant's
    telemetry and the run no longer repeats). Non-dimensional, on a fixed state."""
    global _warm
    if _warm:
        return
    x, y, th, s1, s2, nu = -0.1228, 1.8196, 1.7149, 1.0, 3.7309, 0.8
    T, r, _ = closest_approach.first_cpa(x, y, th, s1, s2, nu, T_MAX)
    best_switch(x, y, th, s1, s2, nu, T, r, T_MAX, np.empty(MAX_SWITCH_CANDIDATES))
    closest_approach.peak_opening_rate(x, y, th, s1, s2, nu, T)
    closest_approach.propagate(x, y, th, s1, s2, nu, T)
    one = np.ones(2)
    closest_approach.first_cpa_piecewise(x, y, th, nu, one, one, one)
    _warm = True


def outcomes(
    ref: Track,
    other: Track,
    *,
    check_speed_ratio: bool = True,
    family: bool = True,
    straight_sysid: int | None = None,
    alone_misses: bool = True,
) -> tuple[Nondimensional, dict[Strategy, Outcome]]:
    """Ideal and predicted (roll-in) outcome of every strategy, from the tracks' common time.

    ``ref`` is the paper's vehicle 1 and ``other`` vehicle 2, both ``Track`` (m, rad, s) at
    the same instant; the ideal outcome is ``first_cpa`` at the constant rates (σ1, ω σ2) of
    the equations of motion (1) with the terminal conditions (2)-(3), the predicted one
    ``first_cpa_piecewise`` on both roll-in profiles (from the current turn rates, no delay).
    ``family``: at ν ≠ 1 also the slower vehicle's switch to straight flight (module
    docstring). ``straight_sysid``: a vehicle already sent straight by the plan; it stays
    straight (sense 0) in every strategy and no further switch is looked for. ``alone_misses``:
    False leaves ``miss_alone_m`` empty and ``miss_partner_straight_m`` ``None`` (a scan that
    only needs the best predicted miss, ``last_moment``: they cost two more kernel calls per
    sense). Returns the pair
    in the paper's units and, by strategy, its ``Outcome`` (misses in m, times in s from that
    instant). Raises ``InvalidInputError`` outside the supported speed ratios
    (``SPEED_RATIO_MIN`` .. ``SPEED_RATIO_MAX``) or when the tracks are not at the same
    instant. ``check_speed_ratio``: False skips the speed-ratio refusal — the kernel is exact
    at any ν, only the optimality of the family is not established outside the range; for
    flying a strategy already committed (``committed``), never for choosing one."""
    pair = nondimensional(ref, other)
    if check_speed_ratio and not speed_ratio_supported(pair.speed_ratio):
        raise InvalidInputError(SPEED_RATIO_MESSAGE.format(nu=pair.speed_ratio))
    length, time = pair.length_scale_m, pair.time_scale_s
    look = family and straight_sysid is None and pair.speed_ratio != 1.0
    buf = np.empty(MAX_SWITCH_CANDIDATES if look else 0)
    # each vehicle's roll-in by sense, looked up once (not once per strategy)
    roll1: dict[int, RateProfile] = {}
    roll2: dict[int, RateProfile] = {}
    rest = (_roll(roll1, ref, 0), _roll(roll2, other, 0)) if alone_misses else ()
    alone: dict[tuple[int, int], float | None] = {}  # (vehicle 1 or 2, its sense): miss, m
    by_strategy: dict[Strategy, Outcome] = {}
    for s in STRATEGIES:
        sense1 = 0 if straight_sysid == ref.sysid else s.sigma1
        sense2 = 0 if straight_sysid == other.sysid else s.sigma2
        s1, s2 = float(sense1), pair.omega * sense2
        Ti, ri, status_i = closest_approach.first_cpa(
            pair.x, pair.y, pair.theta, s1, s2, pair.speed_ratio, T_MAX
        )
        p1, p2 = _roll(roll1, ref, sense1), _roll(roll2, other, sense2)
        Tp, rp, status_p = _predicted(pair, p1, p2)
        ok_p, ok_i = status_p == closest_approach.OK, status_i == closest_approach.OK
        if alone_misses and (1, sense1) not in alone:
            alone[1, sense1] = _alone(pair, p1, rest[1])
        if alone_misses and (2, sense2) not in alone:
            alone[2, sense2] = _alone(pair, rest[0], p2)
        m1, m2 = alone.get((1, sense1)), alone.get((2, sense2))
        outcome = Outcome(
            s,
            rp * length if ok_p else None,
            Tp * time if ok_p else None,
            ri * length if ok_i else None,
            Ti * time if ok_i else None,
            miss_partner_straight_m=None if m1 is None or m2 is None else min(m1, m2),
            miss_alone_m={ref.sysid: m1, other.sysid: m2} if alone_misses else {},
        )
        if look and ok_i:
            outcome = _with_switch(outcome, pair, ref, other, (s1, s2), (p1, p2), Ti, buf)
        if ok_i:
            outcome = _flag_fragile(outcome, pair, ref, other, (s1, s2))
        by_strategy[s] = outcome
    return pair, by_strategy


def _roll(known: dict[int, RateProfile], track: Track, sense: int) -> RateProfile:
    """``roll_in.profile`` of ``track`` to ``sense`` with no delay, kept in ``known`` (by
    sense) for the call's other strategies."""
    p = known.get(sense)
    if p is None:
        p = known[sense] = profile(track.airframe, track.speed_mps, track.turn_rate, sense, 0.0)
    return p


def _predicted(pair: Nondimensional, p1, p2) -> tuple[float, float, int]:
    """``first_cpa_piecewise`` on the two rate profiles (non-dimensional T, r_T, status)."""
    durs, r1, r2 = merge(p1, p2, pair.time_scale_s, pair.rate_scale_rps)
    return closest_approach.first_cpa_piecewise(
        pair.x, pair.y, pair.theta, pair.speed_ratio, durs, r1, r2
    )


def _alone(pair: Nondimensional, p1, p2) -> float | None:
    """The predicted miss (m) on the rate profiles ``p1`` (vehicle 1) and ``p2``, ``None``
    unless the kernel finds a closest approach (status ``OK``)."""
    _, r, status = pair_cpa(pair, p1, p2)
    return r * pair.length_scale_m if status == closest_approach.OK else None


def _flag_fragile(outcome: Outcome, pair, ref, other, rates) -> Outcome:
    """``outcome`` with ``fragile`` set from the peak opening rate after its ideal closest
    approach (the switching vehicle's rate 0 after its switch), in m/s via vehicle 1's speed."""
    x, y, th, (s1, s2) = pair.x, pair.y, pair.theta, rates
    T = outcome.ideal_time_s / pair.time_scale_s
    plan = outcome.straight
    if plan is not None:
        ts = plan.ideal_s / pair.time_scale_s
        x, y, th = closest_approach.propagate(x, y, th, s1, s2, pair.speed_ratio, ts)
        s1, s2 = (0.0, s2) if plan.sysid == ref.sysid else (s1, 0.0)
        T -= ts
    peak = closest_approach.peak_opening_rate(x, y, th, s1, s2, pair.speed_ratio, T)
    if peak * ref.speed_mps >= FRAGILE_RDOT_MPS:
        return outcome
    return dataclasses.replace(outcome, fragile=True)


def _with_switch(outcome, pair, ref, other, rates, profiles, T0, buf) -> Outcome:
    """``outcome`` with the slower vehicle's best switch to straight flight, when the switch
    improves both the ideal (by ``SWITCH_GAIN_R1``) and the predicted miss (by
    ``SWITCH_GAIN_M``); otherwise ``outcome`` unchanged."""
    length, time = pair.length_scale_m, pair.time_scale_s
    floor = outcome.ideal_miss_m / length + SWITCH_GAIN_R1
    vehicle, ts, Ts, rs = best_switch(
        pair.x, pair.y, pair.theta, rates[0], rates[1], pair.speed_ratio, T0, floor, T_MAX, buf
    )
    if vehicle == 0:
        return outcome
    track = ref if vehicle == 1 else other
    sense = outcome.strategy.sigma1 if vehicle == 1 else outcome.strategy.sigma2
    full_rate = sense * track.max_turn_rate
    command_in = max(
        ts * time - straightening_delay_s(track.airframe, track.speed_mps, full_rate), 0.0
    )
    sw = switched_profile(track.airframe, track.speed_mps, track.turn_rate, sense, command_in)
    p1, p2 = (sw, profiles[1]) if vehicle == 1 else (profiles[0], sw)
    Tq, rq, status = _predicted(pair, p1, p2)
    if status != closest_approach.OK:
        return outcome
    if outcome.predicted_miss_m is not None and rq * length <= (
        outcome.predicted_miss_m + SWITCH_GAIN_M
    ):
        return outcome
    return Outcome(
        outcome.strategy,
        rq * length,
        Tq * time,
        rs * length,
        Ts * time,
        StraightPlan(track.sysid, command_in, ts * time),
        miss_partner_straight_m=outcome.miss_partner_straight_m,
        miss_alone_m=outcome.miss_alone_m,
    )


def speed_ratio_supported(nu: float) -> bool:
    """Whether the speed ratio ``nu`` = V2/V1 (dimensionless) is one for which a strategy may
    be chosen: within [``SPEED_RATIO_MIN``, ``SPEED_RATIO_MAX``]."""
    return SPEED_RATIO_MIN <= nu <= SPEED_RATIO_MAX


def speed_ratio_note(pair: Nondimensional) -> str:
    """The advisory's note for unequal speeds (``EQUAL_SPEED_NOTE``), empty at ν = 1.

    ``pair``: the encounter in the paper's units (``Nondimensional``), of which only the speed
    ratio ν = V2/V1 (dimensionless) is read; within 1e-9 of 1 counts as equal."""
    if abs(pair.speed_ratio - 1.0) < 1e-9:
        return ""
    return EQUAL_SPEED_NOTE.format(nu=pair.speed_ratio)
