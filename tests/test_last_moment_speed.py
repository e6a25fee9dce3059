"""The last-moment search's fast paths give the same floats, bit for bit, as the
straightforward code they replace (kept here as the reference): the Monte-Carlo rows merged
across runs must not change with a speed-up.

* ``encounter.PairClock`` and ``encounter.pair_at`` against ``kinematics.advance``;
* ``last_moment._Scan.enough`` (one evaluation of the search) against the two
  ``commanded_at`` calls it replaces;
* ``last_moment.last_moment`` against the search written with those calls;

on random pairs of every roll-in kind (fixed wing with a roll-rate limit or a time constant,
multirotor with a yaw-acceleration limit or a time constant), at ν = 1 and ν ≠ 1, turning or
not."""

from __future__ import annotations

import math
import random

import pytest

import advisor.physical.last_moment as lm
from advisor.errors import InvalidInputError
from advisor.formats.airframe_file import default_config
from advisor.physical.airframes import Airframe
from advisor.physical.encounter import PairClock, Track, pair_at
from advisor.synthesis.kinematics import advance
from tests.scene import ROLL_IN_AIRFRAMES as AIRFRAMES

_CFG = default_config({1: "trainer", 2: "quad"})
SETTINGS = _CFG.alerting


def _track(rng: random.Random, sysid: int, airframe: Airframe, t: float, **kw) -> Track:
    speed = kw.get("speed", rng.uniform(8.0, 25.0))
    lim = airframe.max_turn_rate(speed)
    rate = rng.choice([0.0, rng.uniform(-lim, lim), lim])
    return Track(
        sysid,
        t,
        kw.get("north", rng.uniform(-50.0, 50.0)),
        kw.get("east", rng.uniform(-50.0, 50.0)),
        500.0,
        0.0,
        speed,
        kw.get("course", rng.uniform(-math.pi, math.pi)),
        rate,
        airframe,
    )


def _pair(rng: random.Random, equal_speed: bool) -> tuple[Track, Track]:
    """A converging pair 400-1500 m apart (the conflicts the search runs on)."""
    t = rng.uniform(0.0, 500.0)
    one = _track(rng, 1, rng.choice(AIRFRAMES), t)
    d = rng.uniform(400.0, 1500.0)
    bearing = rng.uniform(-math.pi, math.pi)
    north, east = one.north_m + d * math.cos(bearing), one.east_m + d * math.sin(bearing)
    toward = math.atan2(one.east_m - east, one.north_m - north) + rng.uniform(-0.6, 0.6)
    kw = {"north": north, "east": east, "course": toward}
    if equal_speed:
        kw["speed"] = one.speed_mps
    return one, _track(rng, 2, rng.choice(AIRFRAMES), t, **kw)


def _reference_enough(ref: Track, other: Track, t_eff: float, need: float) -> bool:
    """The search's evaluation as it was: the constant pairs, then with the switches."""
    if lm.commanded_at(ref, other, t_eff, family=False, alone_misses=False)[2] >= need:
        return True
    return lm.commanded_at(ref, other, t_eff, alone_misses=False)[2] >= need


def _reference_last_moment(ref, other, now_s, settings, hint_s=None) -> float:
    """``last_moment``'s wait (cooperative) written with ``_reference_enough``."""
    need = settings.required_miss_m + settings.engage_margin_m

    def enough(wait: float) -> bool:
        return _reference_enough(ref, other, now_s + wait + settings.latency_s, need)

    *_, m0 = lm.commanded_at(ref, other, now_s + settings.latency_s)
    if m0 < need:
        return 0.0
    t_cpa, _ = lm.straight_line_cpa(ref, other)
    hi, lo = max(t_cpa, 0.0), 0.0
    for k in range(1, lm.SCAN_STEPS + 1):
        w = hi * k / lm.SCAN_STEPS
        if not enough(w):
            hi = w
            break
        lo = w
    else:
        return hi
    lo, hi = lm._hinted(enough, lo, hi, hint_s)
    for _ in range(lm.BISECTIONS):
        if hi - lo < lm.TOLERANCE_S:
            break
        mid = 0.5 * (lo + hi)
        if enough(mid):
            lo = mid
        else:
            hi = mid
        if hi - lo < lm.TOLERANCE_S:
            break
    return lo


def _reference_pair_at(a: Track, b: Track, t: float) -> tuple[Track, Track]:
    """``pair_at`` as it was: one call of ``kinematics.advance``."""
    p, c = advance(
        (complex(a.north_m, a.east_m), complex(b.north_m, b.east_m)),
        (a.course, b.course),
        (a.speed_mps, b.speed_mps),
        (a.turn_rate, b.turn_rate),
        (t - a.time_s, t - b.time_s),
    )
    return a.moved(t, p[0], c[0]), b.moved(t, p[1], c[1])


def test_the_pair_clock_is_advance_bit_for_bit():
    rng = random.Random(7)
    for _ in range(300):
        a, b = _pair(rng, equal_speed=rng.random() < 0.3)
        if rng.random() < 0.3:  # each at its own instant, as pair_tracks has them
            a = Track(a.sysid, a.time_s - 0.37, *_rest(a))
        clock = PairClock(a, b)
        for dt in (0.0, 0.3, rng.uniform(0.0, 60.0), 1e-9, -2.0, 250.0):
            t = b.time_s + dt
            want = repr(_reference_pair_at(a, b, t))
            assert repr(clock.pair(t)) == want
            assert repr(pair_at(a, b, t)) == want


def _rest(track: Track) -> list:
    return [getattr(track, f) for f in Track.__dataclass_fields__][2:]


@pytest.mark.parametrize("equal_speed", [True, False])
def test_one_evaluation_is_the_two_commanded_at_calls(equal_speed):
    rng = random.Random(11 if equal_speed else 12)
    checked = {True: 0, False: 0}
    switch_decides = 0
    for _ in range(40):
        ref, other = _pair(rng, equal_speed)
        now = ref.time_s
        try:
            pair, _, _ = lm.commanded_at(ref, other, now + SETTINGS.latency_s)
        except InvalidInputError:
            continue  # a speed ratio no strategy is chosen at: the search never runs
        for wait in (0.0, rng.uniform(0.0, 40.0), 60.0):
            t_eff = now + wait + SETTINGS.latency_s
            constant = lm.commanded_at(ref, other, t_eff, family=False, alone_misses=False)[2]
            family = lm.commanded_at(ref, other, t_eff, alone_misses=False)[2]
            # needs on both sides of, and exactly at, the misses on offer
            needs = {30.0, 250.0, constant, math.nextafter(constant, math.inf), family}
            needs |= {math.nextafter(family, math.inf), 0.5 * (constant + family)}
            switch_decides += family > constant + 1e-6
            for need in sorted(needs):
                got = lm._Scan(ref, other, pair, need).enough(t_eff)
                assert got == _reference_enough(ref, other, t_eff, need), (ref, other, t_eff)
                checked[got] += 1
    assert checked[True] > 20 and checked[False] > 20, checked
    assert equal_speed or switch_decides >= 5, switch_decides


@pytest.mark.parametrize("equal_speed", [True, False])
def test_the_search_gives_the_same_wait(equal_speed):
    rng = random.Random(21 if equal_speed else 22)
    searched = 0
    for _ in range(12):
        ref, other = _pair(rng, equal_speed)
        try:
            want = _reference_last_moment(ref, other, ref.time_s, SETTINGS)
        except InvalidInputError:
            continue
        got = lm.last_moment(ref, other, ref.time_s, SETTINGS)
        assert got.wait_s == want, (ref, other)
        searched += want > 0.0
        hint = want - 0.004
        got = lm.last_moment(ref, other, ref.time_s, SETTINGS, hint_s=hint)
        assert got.wait_s == _reference_last_moment(ref, other, ref.time_s, SETTINGS, hint)
    assert searched >= 3
