"""Where an engaged encounter sat in the paper's plane (``pairadvisor.montecarlo.plane``),
checked against the geometry done by hand: straight flight from the scenario's starts, the
relative position rotated into vehicle 1's body frame, in units of R1 = V1²/(g tan φmax) for a
fixed wing vehicle 1 (every pair of the encounter model has one)."""

from __future__ import annotations

import math

import pytest

from pairadvisor.montecarlo.plane import PLANE_KEYS, engagement_plane
from sim.scenarios import random_scenario

G = 9.80665


@pytest.mark.parametrize("seed", [3, 17, 1000005, 2024])
def test_the_plane_is_the_hand_geometry(seed):
    t = 31.5
    sc = random_scenario(seed)
    s1, s2 = sc.starts[0], sc.starts[1]
    c1, c2 = math.radians(s1.course_deg), math.radians(s2.course_deg)
    n1, e1 = (
        s1.north_m + s1.speed_mps * math.cos(c1) * t,
        s1.east_m + s1.speed_mps * math.sin(c1) * t,
    )
    n2, e2 = (
        s2.north_m + s2.speed_mps * math.cos(c2) * t,
        s2.east_m + s2.speed_mps * math.sin(c2) * t,
    )
    dn, de = n2 - n1, e2 - e1
    ahead = dn * math.cos(c1) + de * math.sin(c1)
    right = -dn * math.sin(c1) + de * math.cos(c1)
    af = sc.config().airframe_of(1)
    assert af.kind == "fixed_wing"
    r1 = s1.speed_mps**2 / (G * math.tan(af.max_bank))
    got = engagement_plane(seed, t)
    assert got["plane_x"] == pytest.approx(right / r1, rel=1e-9)
    assert got["plane_y"] == pytest.approx(ahead / r1, rel=1e-9)
    assert got["plane_theta_deg"] == pytest.approx((s2.course_deg - s1.course_deg) % 360.0)


def test_no_engagement_no_plane():
    assert engagement_plane(3, None) == dict.fromkeys(PLANE_KEYS)
