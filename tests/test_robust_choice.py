"""The robust choice at engagement: among strategies within the switch margin of the choice,
prefer one whose halves alone (the partner doing nothing) still clear the required miss."""

from __future__ import annotations

import math

import numpy as np
import pytest

from advisor.physical.choice import Switch, engagement_choice, robust_alternative
from advisor.physical.encounter import Track
from advisor.physical.outcomes import Outcome, outcomes
from advisor.synthesis.strategies import STRATEGIES, Strategy

import scene

RR, LL, RL, LR = Strategy.RR, Strategy.LL, Strategy.RL, Strategy.LR
CFG = scene.config()


def track(sysid, north, east, course_deg, speed, rate=0.0):
    af = CFG.airframe_of(sysid)
    return Track(sysid, 0.0, north, east, 100.0, 0.0, speed, math.radians(course_deg), rate, af)


#: Conflicts at ν = 1, 0.6, 1.8 (trainer 1, surveyor 2, quad 3).
PAIRS = [
    (track(1, 0, 0, 0, 18.0), track(3, 300, 10, 180, 18.0)),
    (track(3, 0, 0, 0, 15.0, 0.05), track(1, 160, 170, 265, 15.0, -0.1)),
    (track(2, 0, 0, 10, 20.0), track(1, 180, -150, 80, 12.0, 0.08)),
    (track(3, 0, 0, 0, 10.0), track(2, 260, 90, 200, 18.0, 0.03)),
]


def o(s, miss, alone, time=10.0, fragile=False):
    return Outcome(s, miss, time, miss, time, None, fragile, miss_partner_straight_m=alone)


def test_a_near_choice_that_clears_alone_is_preferred():
    outs = {
        RR: o(RR, 80.0, 30.0),
        LL: o(LL, 75.0, 60.0),
        RL: o(RL, 60.0, 70.0),  # clears alone, but 20 m worse together: outside the margin
        LR: o(LR, 40.0, 20.0),
    }
    assert engagement_choice(outs, 1.0, 10.0) == (RR, False)
    assert engagement_choice(outs, 1.0, 10.0, required_m=50.0) == (LL, False)
    sw = robust_alternative(outs, RR, 1.0, 10.0, 50.0)
    assert isinstance(sw, Switch) and sw.strategy is LL
    assert "30.0 m" in sw.reason and "50 m" in sw.reason and "60.0 m" in sw.reason
    # a larger margin reaches RL too; LL still wins the paper's rule (larger miss)
    assert engagement_choice(outs, 1.0, 25.0, required_m=50.0) == (LL, False)


def test_none_clears_alone_keeps_the_choice():
    outs = {
        RR: o(RR, 80.0, 30.0),
        LL: o(LL, 75.0, 45.0),
        RL: o(RL, 72.0, None),  # no closest approach alone: does not clear
        LR: o(LR, 40.0, 90.0),  # clears, far outside the margin
    }
    assert engagement_choice(outs, 1.0, 10.0, required_m=50.0) == (RR, False)
    assert robust_alternative(outs, RR, 1.0, 10.0, 50.0) is None


def test_a_choice_that_clears_alone_stays():
    outs = {RR: o(RR, 80.0, 55.0), LL: o(LL, 79.0, 75.0), RL: o(RL, 10, 5), LR: o(LR, 10, 5)}
    assert engagement_choice(outs, 0.5, 10.0, required_m=50.0) == (RR, False)
    assert robust_alternative(outs, RR, 0.5, 10.0, 50.0) is None


def test_a_choice_whose_alone_miss_is_unknown_counts_as_not_clearing():
    outs = {RR: o(RR, 80.0, None), LL: o(LL, 78.0, 60.0), RL: o(RL, 9, 5), LR: o(LR, 9, 5)}
    assert engagement_choice(outs, 1.0, 10.0, required_m=50.0) == (LL, False)


def test_the_paper_rule_among_the_candidates():
    outs = {
        RR: o(RR, 80.0, 20.0, time=9.0),
        LL: o(LL, 75.0, 60.0, time=12.0),
        RL: o(RL, 74.5, 65.0, time=8.0),  # tied with LL within 1 m, shorter: wins, tie-break
        LR: o(LR, 30.0, 20.0),
    }
    assert engagement_choice(outs, 1.0, 10.0, required_m=50.0) == (RL, True)
    assert robust_alternative(outs, RR, 1.0, 10.0, 50.0).strategy is RL


def test_the_fragile_preference_is_kept():
    outs = {
        RR: o(RR, 90.0, 30.0, fragile=True),
        LL: o(LL, 80.0, 30.0),
        RL: o(RL, 78.0, 60.0),
        LR: o(LR, 79.0, 70.0, fragile=True),
    }
    # today: the fragile RR gives way to the firm LL (need 75 m)
    assert engagement_choice(outs, 1.0, 10.0, 75.0) == (LL, False)
    # LL alone 30 m < 50 m: within 10 m of LL, the firm RL clears; the fragile LR is not taken
    assert engagement_choice(outs, 1.0, 10.0, 75.0, required_m=50.0) == (RL, False)
    # without the firm preference the choice is the fragile RR; then a fragile one may do
    assert engagement_choice(outs, 0.5, 12.0, required_m=50.0) == (LR, False)


def test_no_required_miss_is_todays_choice_exactly():
    rng = np.random.default_rng(7)
    for _ in range(2000):
        outs = {}
        for s in STRATEGIES:
            miss = None if rng.random() < 0.1 else float(rng.uniform(0, 100))
            alone = None if miss is None or rng.random() < 0.1 else float(rng.uniform(0, 100))
            t = None if miss is None else float(rng.uniform(1, 20))
            ideal = None if miss is None else miss + float(rng.normal(0, 5))
            outs[s] = Outcome(s, miss, t, ideal, t, None, bool(rng.random() < 0.2), alone)
        need = None if rng.random() < 0.5 else float(rng.uniform(0, 100))
        base = engagement_choice(outs, 1.0, 10.0, need)
        assert engagement_choice(outs, 1.0, 10.0, need, required_m=None) == base
        req = float(rng.uniform(0, 100))
        got, _ = engagement_choice(outs, 1.0, 10.0, need, required_m=req)
        if got is base[0]:
            continue
        b, g = outs[base[0]], outs[got]
        assert b.miss_partner_straight_m is None or b.miss_partner_straight_m < req
        assert g.miss_partner_straight_m >= req
        assert g.predicted_miss_m >= b.predicted_miss_m - 10.0
        assert b.fragile or not g.fragile


@pytest.mark.parametrize(("ref", "other"), PAIRS)
def test_on_real_outcomes(ref, other):
    """With outcomes() (both vehicles' alone misses computed), the robust choice either is
    today's or clears the required miss alone within the margin."""
    req, margin = CFG.alerting.required_miss_m, CFG.alerting.switch_margin_m
    _, by = outcomes(ref, other, check_speed_ratio=False)
    assert all(
        o.miss_partner_straight_m is None or math.isfinite(o.miss_partner_straight_m)
        for o in by.values()
    )
    base, _ = engagement_choice(by, 1.0, margin, req + 10.0)
    got, _ = engagement_choice(by, 1.0, margin, req + 10.0, required_m=req)
    sw = robust_alternative(by, base, 1.0, margin, req)
    assert got is (base if sw is None else sw.strategy)
    if got is not base:
        assert by[got].miss_partner_straight_m >= req
        assert by[got].predicted_miss_m >= by[base].predicted_miss_m - margin
