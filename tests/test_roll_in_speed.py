"""``roll_in.merge`` (bisection on the sequential sums) gives the arrays of the straightforward
merge it replaced (kept here as the reference: ``np.cumsum`` breakpoints, the midpoint's rate
by ``RateProfile.rate_at``), byte for byte, on random profiles of every roll-in kind, with
delays, switches to straight flight and profiles that are a single piece."""

from __future__ import annotations

import math
import random

import numpy as np

from advisor.physical import roll_in
from advisor.physical.roll_in import merge, profile, switched_profile
from tests.scene import ROLL_IN_AIRFRAMES as AIRFRAMES


def _reference_merge(p1, p2, time_unit_s, rate_unit):
    edges = sorted(
        {0.0}
        | {float(e) for e in np.cumsum(p1.durations[:-1])}
        | {float(e) for e in np.cumsum(p2.durations[:-1])}
    )
    durs, r1, r2 = [], [], []
    for a, b in zip(edges, [*edges[1:], math.inf], strict=True):
        mid = a + 0.5 * (b - a) if math.isfinite(b) else a + 1.0
        durs.append((b - a) / time_unit_s if math.isfinite(b) else 1e7)
        r1.append(p1.rate_at(mid) / rate_unit)
        r2.append(p2.rate_at(mid) / rate_unit)
    return np.array(durs), np.array(r1), np.array(r2)


def _random_profile(rng: random.Random):
    airframe = rng.choice(AIRFRAMES)
    speed = rng.uniform(5.0, 30.0)
    lim = airframe.max_turn_rate(speed)
    rate = rng.choice([0.0, lim, -lim, rng.uniform(-lim, lim)])
    sense = rng.choice([-1, 0, 1])
    kind = rng.random()
    if kind < 0.2:
        return profile(airframe, speed, rate, sense, rng.uniform(0.0, 2.0))
    if kind < 0.5 and sense != 0:
        return switched_profile(airframe, speed, rate, sense, rng.uniform(0.0, 6.0))
    return profile(airframe, speed, rate, sense, 0.0)


def test_merge_is_the_reference_byte_for_byte():
    rng = random.Random(3)
    for _ in range(600):
        p1, p2 = _random_profile(rng), _random_profile(rng)
        unit = rng.uniform(0.5, 5.0)
        got = merge(p1, p2, unit, 1.0 / unit)
        want = _reference_merge(p1, p2, unit, 1.0 / unit)
        for g, w in zip(got, want, strict=True):
            assert g.dtype == w.dtype and g.shape == w.shape
            assert g.tobytes() == w.tobytes(), (p1, p2)


def test_linspace_is_numpys_bit_for_bit():
    rng = random.Random(5)
    ends = [(0.0, 7.0 * 0.4), (0.0, 0.0), (-0.0, 1e-300), (1.0, 1.0 + 1e-15)]
    for _ in range(3000):
        scale = 10.0 ** rng.uniform(-6, 2)
        ends.append((rng.uniform(-1, 1) * scale, rng.uniform(-1, 1) * scale))
    for start, stop in ends:
        for num in (2, 7, 15):
            got = roll_in.linspace(start, stop, num)
            want = np.linspace(start, stop, num)
            assert np.array(got).tobytes() == want.tobytes(), (start, stop, num)


def test_profiles_are_those_with_numpys_linspace(monkeypatch):
    """Every roll-in kind's profile as before: the same code with ``np.linspace`` (whose
    points were numpy floats in the arithmetic) gives the same durations and rates."""
    rng = random.Random(9)
    cases = []
    for _ in range(400):
        airframe = rng.choice(AIRFRAMES)
        speed = rng.uniform(5.0, 30.0)
        lim = airframe.max_turn_rate(speed)
        rate = rng.choice([0.0, lim, -lim, rng.uniform(-1.5 * lim, 1.5 * lim)])
        cases.append((airframe, speed, rate, rng.choice([-1, 0, 1]), rng.choice([0.0, 0.3])))
    got = [roll_in.profile.__wrapped__(*c) for c in cases]
    monkeypatch.setattr(roll_in, "linspace", np.linspace)
    want = [roll_in.profile.__wrapped__(*c) for c in cases]
    assert repr(got) == repr(want)
