"""The one propagator (``kinematics.advance``) against hand-computed circle geometry, and the
physical layer's dead reckoning and predicted paths built on it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from advisor.physical.encounter import Track, pair_at
from advisor.physical.paths import fly
from advisor.physical.roll_in import RateProfile
from advisor.synthesis.kinematics import advance

import scene


def test_right_turn_from_north_is_a_circle_centred_to_the_east():
    """Heading north at V, turning right at w: centre R = V/w east, north = R sin wt,
    east = R (1 - cos wt), course wt."""
    v, w = 12.0, 0.3
    t = np.linspace(0.0, 30.0, 61)
    p, c = advance(0j, 0.0, v, w, t)
    r = v / w
    assert np.allclose(p.real, r * np.sin(w * t), rtol=0, atol=1e-9)
    assert np.allclose(p.imag, r * (1.0 - np.cos(w * t)), rtol=0, atol=1e-9)
    assert np.allclose(c, w * t, rtol=0, atol=1e-15)


def test_straight_at_rate_zero_and_continuous_near_it():
    p, c = advance(5.0 + 2.0j, math.radians(30.0), 10.0, 0.0, 4.0)
    assert p == pytest.approx(5.0 + 2.0j + 40.0 * complex(math.cos(math.pi / 6), 0.5), abs=1e-12)
    assert c == pytest.approx(math.radians(30.0), abs=0)
    q, _ = advance(5.0 + 2.0j, math.radians(30.0), 10.0, 1e-9, 4.0)
    assert abs(q - p) < 1e-6


def test_track_and_pair_dead_reckoning_are_the_propagator():
    cfg = scene.config()
    af = cfg.airframe_of(1)
    a = Track(1, 2.0, 100.0, -50.0, 500.0, 1.5, 18.0, 0.4, -0.2, af)
    b = Track(2, 2.0, -30.0, 80.0, 480.0, 0.0, 15.0, 2.0, 0.1, af)
    for tr in (a, b):
        p, c = advance(complex(tr.north_m, tr.east_m), tr.course, tr.speed_mps, tr.turn_rate, 3.0)
        moved = tr.at(5.0)
        assert (moved.north_m, moved.east_m, moved.course) == pytest.approx(
            (p.real, p.imag, c), abs=1e-9
        )
        assert moved.alt_m == pytest.approx(tr.alt_m + 3.0 * tr.climb_mps, abs=1e-12)
    pa, pb = pair_at(a, b, 5.0)
    for got, want in ((pa, a.at(5.0)), (pb, b.at(5.0))):
        assert (got.north_m, got.east_m, got.course) == pytest.approx(
            (want.north_m, want.east_m, want.course), abs=1e-9
        )


def test_fly_chains_the_pieces_of_a_profile():
    """A left quarter circle at 0.2 rad/s, then straight: the second piece starts where the
    first ends, on the course the first ends with."""
    cfg = scene.config()
    tr = Track(1, 0.0, 0.0, 0.0, 500.0, 0.0, 10.0, 0.0, 0.0, cfg.airframe_of(1))
    quarter = (math.pi / 2) / 0.2
    prof = RateProfile((quarter, math.inf), (-0.2, 0.0))
    n, e = fly(tr, prof, np.array([quarter, quarter + 7.0]))
    r = 10.0 / 0.2
    assert (n[0], e[0]) == pytest.approx((r, -r), abs=1e-9)
    assert (n[1], e[1]) == pytest.approx((r, -r - 70.0), abs=1e-9)
