"""One vehicle maneuvering alone (``one_sided``) and the partner-does-nothing misses of every
strategy (``Outcome.miss_alone_m``, ``miss_partner_straight_m``), against the truth from
outside the code: scipy's integration of both vehicles' inertial kinematics (north, east,
course clockwise from north) under the same turn-rate profiles, the first range minimum found
by dense sampling and root refinement; and symmetry, relabeling and brute force."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from advisor.errors import InvalidInputError
from advisor.physical.encounter import Track, nondimensional
from advisor.physical.one_sided import SENSES, _by_sense, one_sided, pair_cpa
from advisor.physical.outcomes import outcomes
from advisor.physical.roll_in import RateProfile, profile, switched_profile
from advisor.synthesis.strategies import STRATEGIES

import scene

CFG = scene.config()
TRAINER, SURVEYOR, QUAD = (CFG.airframe_of(k) for k in (1, 2, 3))


def track(sysid, airframe, north, east, course_deg, speed, rate=0.0):
    return Track(
        sysid, 0.0, north, east, 100.0, 0.0, speed, math.radians(course_deg), rate, airframe
    )


def first_minimum(a: Track, pa: RateProfile, b: Track, pb: RateProfile, t_end=150.0):
    """(range m, time s) at the first minimum of the range of ``a`` flying ``pa`` and ``b``
    flying ``pb``, integrated piece by piece (DOP853, rtol 1e-12), sampled every 5 ms and
    refined by brentq on r ṙ; (current range, 0) when the range already opens, None when no
    minimum before ``t_end``."""

    def g(y):  # r ṙ = Δp · Δv
        dn, de = y[3] - y[0], y[4] - y[1]
        vn = b.speed_mps * np.cos(y[5]) - a.speed_mps * np.cos(y[2])
        ve = b.speed_mps * np.sin(y[5]) - a.speed_mps * np.sin(y[2])
        return dn * vn + de * ve

    def rng(y):
        return float(math.hypot(y[3] - y[0], y[4] - y[1]))

    y = np.array([a.north_m, a.east_m, a.course, b.north_m, b.east_m, b.course])
    if g(y) >= 0.0:
        return rng(y), 0.0
    cuts = {0.0, t_end}
    for p in (pa, pb):
        cuts |= {float(e) for e in np.cumsum(p.durations[:-1]) if e < t_end}
    for t0, t1 in itertools.pairwise(sorted(cuts)):
        w1, w2 = pa.rate_at(0.5 * (t0 + t1)), pb.rate_at(0.5 * (t0 + t1))

        def rhs(t, s, w1=w1, w2=w2):
            return [
                a.speed_mps * math.cos(s[2]),
                a.speed_mps * math.sin(s[2]),
                w1,
                b.speed_mps * math.cos(s[5]),
                b.speed_mps * math.sin(s[5]),
                w2,
            ]

        sol = solve_ivp(
            rhs, (t0, t1), y, method="DOP853", rtol=1e-12, atol=1e-10, dense_output=True
        )
        ts = np.linspace(t0, t1, max(int((t1 - t0) / 0.005), 2) + 1)
        gs = g(sol.sol(ts))
        hit = np.flatnonzero(gs >= 0.0)
        if hit.size:
            k = int(hit[0])
            if k == 0:
                return rng(sol.sol(t0)), t0
            root = brentq(
                lambda t, sol=sol: g(sol.sol(t)), ts[k - 1], ts[k], xtol=1e-13, rtol=1e-15
            )
            return rng(sol.sol(root)), root
        y = sol.y[:, -1]
    return None


def held(rate):
    return RateProfile((math.inf,), (rate,))


#: (own, partner) pairs: several geometries at ν = 1, 0.6 and 1.8, fixed wings (rate-limited
#: and lagged) and a multirotor, straight and already turning.
PAIRS = [
    # ν = 1: trainer vs quad head-on, offset 10 m
    (track(1, TRAINER, 0, 0, 0, 18.0), track(3, QUAD, 300, 10, 180, 18.0)),
    # ν = 1: quad vs trainer crossing from the right, both turning a little
    (track(3, QUAD, 0, 0, 0, 15.0, 0.05), track(1, TRAINER, 160, 170, 265, 15.0, -0.1)),
    # ν = 0.6: surveyor (fast) vs trainer (slow) crossing from the left
    (track(2, SURVEYOR, 0, 0, 10, 20.0), track(1, TRAINER, 180, -150, 80, 12.0, 0.08)),
    # ν = 0.6: trainer vs slow quad nearly head-on, own turning left
    (track(1, TRAINER, 0, 0, 0, 20.0, -0.15), track(3, QUAD, 250, -20, 170, 12.0)),
    # ν = 1.8: quad (slow) vs surveyor (fast) from ahead-right
    (track(3, QUAD, 0, 0, 0, 10.0), track(2, SURVEYOR, 260, 90, 200, 18.0, 0.03)),
    # ν = 1.8: surveyor vs fast trainer overtaking from behind-left
    (track(2, SURVEYOR, 0, 0, 0, 12.0, 0.02), track(1, TRAINER, -120, -40, 15, 21.6)),
]


@pytest.mark.parametrize(("own", "partner"), PAIRS)
def test_by_sense_is_the_integrated_first_minimum(own, partner):
    for rate in (partner.turn_rate, 0.0):
        got = one_sided(own, partner, rate)
        assert got.partner_rate == rate and got.sysid == own.sysid
        assert tuple(got.by_sense) == SENSES
        for sense, (miss, time) in got.by_sense.items():
            p = profile(own.airframe, own.speed_mps, own.turn_rate, sense, 0.0)
            truth = first_minimum(own, p, partner, held(rate))
            assert truth is not None and miss is not None
            assert miss == pytest.approx(truth[0], rel=1e-6, abs=1e-3), (sense, miss, truth)
            assert time == pytest.approx(truth[1], rel=1e-6, abs=1e-3), (sense, time, truth)
        assert got.predicted_miss_m == got.by_sense[got.sense][0]
        best = max(m for m, _ in got.by_sense.values())
        assert got.predicted_miss_m >= best - 1.0  # tie_tol_m


@pytest.mark.parametrize(("ref", "other"), PAIRS)
def test_partner_straight_misses_are_the_integrated_first_minimum(ref, other):
    _, by = outcomes(ref, other, check_speed_ratio=False)
    rest = {t.sysid: profile(t.airframe, t.speed_mps, t.turn_rate, 0, 0.0) for t in (ref, other)}
    for s in STRATEGIES:
        o = by[s]
        assert set(o.miss_alone_m) == {ref.sysid, other.sysid}
        for mover, partner, sense in ((ref, other, s.sigma1), (other, ref, s.sigma2)):
            p = profile(mover.airframe, mover.speed_mps, mover.turn_rate, sense, 0.0)
            truth = first_minimum(mover, p, partner, rest[partner.sysid])
            got = o.miss_alone_m[mover.sysid]
            assert got == pytest.approx(truth[0], rel=1e-6, abs=1e-3), (s, mover.sysid)
        assert o.miss_partner_straight_m == min(o.miss_alone_m.values())


@pytest.mark.parametrize(("own", "partner"), PAIRS)
def test_the_answer_does_not_depend_on_which_vehicle_is_the_reference(own, partner):
    """The kernel's vehicle 1 is either vehicle: the same misses and times (relabeling)."""
    for rate in (partner.turn_rate, 0.0, -0.07):
        a = _by_sense(own, partner, own.sysid, rate)
        b = _by_sense(partner, own, own.sysid, rate)
        for sense in SENSES:
            assert a[sense][0] == pytest.approx(b[sense][0], rel=1e-9, abs=1e-9)
            assert a[sense][1] == pytest.approx(b[sense][1], rel=1e-9, abs=1e-9)
    # with a straight partner, one_sided is outcomes' vehicle alone, either order
    still = dataclasses.replace(partner, turn_rate=0.0)
    one = one_sided(own, still, 0.0)
    for ref, other in ((own, still), (still, own)):
        _, by = outcomes(ref, other, check_speed_ratio=False)
        for s in STRATEGIES:
            sense = s.sigma1 if ref is own else s.sigma2
            assert by[s].miss_alone_m[own.sysid] == pytest.approx(one.by_sense[sense][0], rel=1e-9)


def mirrored(t: Track) -> Track:
    return dataclasses.replace(t, east_m=-t.east_m, course=-t.course, turn_rate=-t.turn_rate)


@pytest.mark.parametrize(("own", "partner"), PAIRS)
def test_mirroring_swaps_right_and_left(own, partner):
    a = one_sided(own, partner)
    b = one_sided(mirrored(own), mirrored(partner))
    for sense in SENSES:
        assert b.by_sense[-sense][0] == pytest.approx(a.by_sense[sense][0], rel=1e-9)
        assert b.by_sense[-sense][1] == pytest.approx(a.by_sense[sense][1], rel=1e-9)
    if a.sense is not None and abs(a.by_sense[1][0] - a.by_sense[-1][0]) > 1e-6:
        assert b.sense == -a.sense
    _, oa = outcomes(own, partner, check_speed_ratio=False)
    _, ob = outcomes(mirrored(own), mirrored(partner), check_speed_ratio=False)
    for s in STRATEGIES:
        assert ob[s.mirrored()].miss_partner_straight_m == pytest.approx(
            oa[s].miss_partner_straight_m, rel=1e-9
        )


def partial(airframe, frac):
    """The airframe whose maximum turn is ``|frac|`` of this one's (the same response)."""
    if airframe.is_fixed_wing:
        return dataclasses.replace(airframe, max_bank=abs(frac) * airframe.max_bank)
    acc = None if airframe.max_accel_mps2 is None else abs(frac) * airframe.max_accel_mps2
    return dataclasses.replace(
        airframe, max_yaw_rate=abs(frac) * airframe.max_yaw_rate, max_accel_mps2=acc
    )


def partial_turns(own, partner):
    """(fraction of the maximum turn, integrated first-minimum miss m) for 41 constant turns
    in [-max, max], each flown through the same roll-in to its partial target, from straight
    flight (a partial airframe would clamp a larger start rate); and one_sided's answer."""
    own0 = dataclasses.replace(own, turn_rate=0.0)
    out = []
    for frac in np.linspace(-1.0, 1.0, 41):
        p = profile(partial(own0.airframe, frac), own0.speed_mps, 0.0, int(np.sign(frac)), 0.0)
        got = first_minimum(own0, p, partner, held(partner.turn_rate))
        assert got is not None
        out.append((float(frac), got[0]))
    return out, one_sided(own0, partner)


@pytest.mark.parametrize(("own", "partner"), PAIRS[:5])
def test_no_constant_partial_turn_beats_the_best_sense(own, partner):
    """Brute force: on these geometries no constant partial turn beats one_sided's best
    (±max or straight) by more than 1 mm."""
    grid, best = partial_turns(own, partner)
    for frac, miss in grid:
        assert miss <= best.predicted_miss_m + 1e-3, (frac, miss, best)


def test_finding_a_partial_turn_can_beat_the_best_sense():
    """A finding, kept visible: one_sided only tries ±max and straight, and the miss at the
    first closest approach is not monotone in the turn rate. Overtaken from behind-left by a
    faster partner (ν = 1.8), the miss peaks inside both senses: a right turn at 0.7 of the
    maximum gives ~58.4 m where the full right turn (the best sense) gives ~53.9 m, and a left
    turn at 0.4 ~57.5 m where the full left gives ~43.8 m. Better still, ~65.2 m: the full
    right turn commanded wings level after 2.7 s (the one-sided counterpart of the
    unequal-speed family's switch to straight flight), which one_sided does not search."""
    grid, best = partial_turns(*PAIRS[5])
    frac, miss = max(grid, key=lambda fm: fm[1])
    assert best.sense == 1 and best.predicted_miss_m == pytest.approx(53.9, abs=0.05)
    assert 0.6 < frac < 0.8 and miss > best.predicted_miss_m + 4.0
    left = max((fm for fm in grid if fm[0] < 0.0), key=lambda fm: fm[1])
    assert -0.5 < left[0] < -0.3 and left[1] > best.by_sense[-1][0] + 13.0
    # the family that does better still: a full turn, then wings level (switched_profile),
    # the one-sided counterpart of the unequal-speed family's switch to straight flight
    own, partner = PAIRS[5]
    own0 = dataclasses.replace(own, turn_rate=0.0)
    pair = nondimensional(own0, partner)
    sw = max(
        (
            pair_cpa(pair, switched_profile(own0.airframe, own0.speed_mps, 0.0, 1, t), held(0.0))[
                1
            ],
            t,
        )
        for t in np.arange(0.0, 15.0, 0.1)
    )
    p = switched_profile(own0.airframe, own0.speed_mps, 0.0, 1, sw[1])
    truth = first_minimum(own0, p, partner, held(0.0))
    assert truth[0] == pytest.approx(sw[0] * pair.length_scale_m, rel=1e-6, abs=1e-3)
    assert truth[0] > miss + 5.0 and truth[0] > best.predicted_miss_m + 10.0, (truth, sw[1])


def test_a_diverging_pair_flies_straight_on():
    own = track(1, TRAINER, 0, 0, 0, 18.0)
    partner = track(3, QUAD, -100, 30, 200, 15.0)  # behind, flying away
    got = one_sided(own, partner)
    rng = math.hypot(100, 30)
    assert all(v == pytest.approx((rng, 0.0)) for v in got.by_sense.values())
    assert got.sense == 0 and got.predicted_miss_m == pytest.approx(rng)
    assert got.predicted_time_s == 0.0


def test_head_on_ties_turn_right():
    """Exactly head-on, equal airframes and speeds: right and left tie, right wins."""
    own = track(1, TRAINER, 0, 0, 0, 18.0)
    partner = track(4, TRAINER, 300, 0, 180, 18.0)
    got = one_sided(own, partner)
    assert got.by_sense[1][0] == pytest.approx(got.by_sense[-1][0], rel=1e-12)
    assert got.sense == 1
    assert got.by_sense[0][0] == pytest.approx(0.0, abs=1e-6)


def test_bad_input():
    own, partner = PAIRS[0]
    with pytest.raises(InvalidInputError):
        one_sided(own, dataclasses.replace(partner, time_s=1.0))
    with pytest.raises(InvalidInputError):
        one_sided(own, partner, math.nan)


def test_advise_json_has_the_partner_straight_miss():
    from advisor.physical.answer import Advisory, AlertState

    ref, other = PAIRS[0]
    _, by = outcomes(ref, other)
    d = Advisory(0.0, AlertState.TRAFFIC, outcomes=by).to_dict()
    for s, o in by.items():
        assert d["candidates"][s.value]["miss_partner_straight_m"] == o.miss_partner_straight_m
        assert o.miss_partner_straight_m is not None
