"""The tangent plane: hand-computed cases, geographiclib's geodesics, round trips."""

from __future__ import annotations

import math

import numpy as np
import pytest
from geographiclib.geodesic import Geodesic

from advisor.physical.geodesy import (
    E2,
    A,
    TangentPlane,
    ecef_to_geodetic,
    geodetic_to_ecef,
)

WGS84 = Geodesic.WGS84


def flat_plane_error_bound(s: float, lat: float = 0.0) -> float:
    """Bound on |horizontal plane distance - geodesic distance| at surface distance s (m).

    s³/(6 R_min²) with R_min the smallest radius of curvature at ``lat`` (the meridional one),
    with a factor 1.5 for the ellipsoid's variation of curvature along the path.
    """
    sl = math.sin(lat)
    r_min = A * (1.0 - E2) / (1.0 - E2 * sl * sl) ** 1.5
    return 1.5 * s**3 / (6.0 * r_min**2)


def test_hand_computed_offsets_at_the_equator():
    """0.001° of latitude at the equator is M·Δφ with M = a(1 - e²) = 6 335 439.327 m
    (110.574 m); 0.001° of longitude is a·Δλ (111.319 m)."""
    tp = TangentPlane(0.0, 0.0, 0.0)
    d = math.radians(0.001)
    n, e, _ = tp.to_ned(d, 0.0, 0.0)
    assert n == pytest.approx(6335439.327 * d, abs=2e-3) and abs(e) < 1e-9
    n, e, _ = tp.to_ned(0.0, d, 0.0)
    assert e == pytest.approx(6378137.0 * d, abs=2e-3) and abs(n) < 1e-9
    # straight up is "down" negative
    assert tp.to_ned(0.0, 0.0, 100.0)[2] == pytest.approx(-100.0, abs=1e-9)


@pytest.mark.parametrize("s", [100.0, 1_000.0, 10_000.0, 50_000.0])
def test_plane_distance_against_geodesics(s):
    rng = np.random.default_rng(int(s))
    for _ in range(100):
        lat0, lon0, az = rng.uniform(-80, 80), rng.uniform(-180, 180), rng.uniform(0, 360)
        g = WGS84.Direct(lat0, lon0, az, s)
        tp = TangentPlane(math.radians(lat0), math.radians(lon0), 0.0)
        n, e, _ = tp.to_ned(math.radians(g["lat2"]), math.radians(g["lon2"]), 0.0)
        err = abs(math.hypot(n, e) - s)
        assert err <= flat_plane_error_bound(s, math.radians(lat0)) + 1e-7
        # the direction in the plane is the geodesic's initial azimuth to ~s/(2R)
        bearing = math.degrees(math.atan2(e, n))
        diff = (bearing - az + 180.0) % 360.0 - 180.0
        assert abs(math.radians(diff)) < s / 6.3e6 + 1e-9


def test_error_bound_values_written_in_the_docstring():
    assert flat_plane_error_bound(1e3) < 1e-5
    assert flat_plane_error_bound(1e4) < 1e-2
    assert flat_plane_error_bound(5e4) < 1.0


def test_round_trips():
    rng = np.random.default_rng(1)
    for _ in range(200):
        lat, lon, h = (
            math.radians(rng.uniform(-89, 89)),
            math.radians(rng.uniform(-180, 180)),
            rng.uniform(-100, 1e4),
        )
        lat2, lon2, h2 = ecef_to_geodetic(geodetic_to_ecef(lat, lon, h))
        assert abs(lat2 - lat) < 1e-12 and abs(lon2 - lon) < 1e-12 and abs(h2 - h) < 1e-6
        tp = TangentPlane(lat, lon, 0.0)
        ned = np.array(rng.uniform(-5000, 5000, 3))
        back = tp.to_ned(*tp.from_ned(ned))
        assert np.allclose(back, ned, atol=1e-6)


def test_velocity_rotation_removes_meridian_convergence():
    """A vehicle 20 km east of the origin at 60° N flying due north (its own local north) is,
    in the origin's axes, turned by the meridian convergence Δλ sin φ towards the west."""
    lat0 = math.radians(60.0)
    tp = TangentPlane(lat0, 0.0, 0.0)
    n_radius = A / math.sqrt(1 - E2 * math.sin(lat0) ** 2)
    dlon = 20_000.0 / (n_radius * math.cos(lat0))
    v = tp.velocity_to_plane(lat0, dlon, np.array([10.0, 0.0, 0.0]))
    convergence = dlon * math.sin(lat0)
    assert math.atan2(-v[1], v[0]) == pytest.approx(convergence, rel=1e-3)
    assert np.linalg.norm(v) == pytest.approx(10.0, abs=1e-12)
    back = tp.velocity_from_plane(lat0, dlon, v)
    assert np.allclose(back, [10.0, 0.0, 0.0], atol=1e-12)
