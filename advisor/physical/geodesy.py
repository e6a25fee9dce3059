"""WGS-84 geodetic coordinates to a local tangent plane (north, east, down), and back.

The transformation is exact: geodetic → ECEF → NED at one origin per run, velocities rotated
from each vehicle's own NED axes into the origin's. The one approximation is what comes next:
treating the horizontal (north, east) plane as flat for the dynamics. For a point at surface
distance s from the origin, its horizontal distance in the tangent plane is R sin(s/R) (R the
local radius of curvature), short of the geodesic by

    ε(s) ≈ s³ / (6 R²)          1 km: 4 µm    10 km: 4 mm    50 km: 0.5 m

which the tests check against geographiclib's geodesics (``tests/test_geodesy.py`` holds the
bound), and headings between the plane's
axes and each vehicle's local north differ by the meridian convergence, which the velocity
rotation removes. The plane's "down" coordinate includes the drop of the surface below the
plane (s²/2R, 7.8 m at 10 km); vertical separation is therefore taken from altitudes, not from
it (``vertically_separated`` in ``encounter``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# WGS-84
A = 6378137.0
F = 1.0 / 298.257223563
E2 = F * (2.0 - F)
B = A * (1.0 - F)


def geodetic_to_ecef(lat: float, lon: float, h: float) -> np.ndarray:
    """ECEF position (m) of geodetic latitude, longitude (rad) and ellipsoidal height (m).

    ``lat``: geodetic latitude (rad); ``lon``: longitude (rad, east positive); ``h``: height
    above the WGS-84 ellipsoid (m). Returns the array (x, y, z) in metres, exact (closed form
    with the prime-vertical radius of curvature)."""
    s, c = math.sin(lat), math.cos(lat)
    n = A / math.sqrt(1.0 - E2 * s * s)
    return np.array(
        [(n + h) * c * math.cos(lon), (n + h) * c * math.sin(lon), (n * (1.0 - E2) + h) * s]
    )


def ecef_to_geodetic(p: np.ndarray) -> tuple[float, float, float]:
    """Geodetic (latitude, longitude in rad, ellipsoidal height in m) of the ECEF position ``p``
    (m): the inverse of ``geodetic_to_ecef`` (Bowring's iteration, converged to < 1e-12 rad)."""
    x, y, z = (float(v) for v in p)
    lon = math.atan2(y, x)
    rho = math.hypot(x, y)
    lat = math.atan2(z, rho * (1.0 - E2))
    for _ in range(10):
        s = math.sin(lat)
        n = A / math.sqrt(1.0 - E2 * s * s)
        new = math.atan2(z + E2 * n * s, rho)
        if abs(new - lat) < 1e-14:
            lat = new
            break
        lat = new
    s, c = math.sin(lat), math.cos(lat)
    n = A / math.sqrt(1.0 - E2 * s * s)
    h = rho / c - n if abs(c) > 1e-10 else abs(z) - B
    return lat, lon, h


def ned_rotation(lat: float, lon: float) -> np.ndarray:
    """The 3×3 rotation whose rows are the north, east and down unit vectors at latitude
    ``lat`` and longitude ``lon`` (rad), in ECEF axes."""
    sl, cl = math.sin(lat), math.cos(lat)
    so, co = math.sin(lon), math.cos(lon)
    return np.array(
        [
            [-sl * co, -sl * so, cl],
            [-so, co, 0.0],
            [-cl * co, -cl * so, -sl],
        ]
    )


@dataclass(frozen=True)
class TangentPlane:
    """A local north-east-down frame at the origin ``lat0``, ``lon0`` (rad), ``h0`` (m, above
    the ellipsoid)."""

    lat0: float
    lon0: float
    h0: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "_origin", geodetic_to_ecef(self.lat0, self.lon0, self.h0))
        object.__setattr__(self, "_rot", ned_rotation(self.lat0, self.lon0))

    def to_ned(self, lat: float, lon: float, h: float) -> np.ndarray:
        """(north, east, down) in metres of the geodetic point ``lat``, ``lon`` (rad), ``h``
        (m)."""
        return self._rot @ (geodetic_to_ecef(lat, lon, h) - self._origin)

    def from_ned(self, ned: np.ndarray) -> tuple[float, float, float]:
        """Geodetic (lat, lon in rad, h in m) of the point ``ned`` (north, east, down in m)
        given in this plane."""
        return ecef_to_geodetic(self._origin + self._rot.T @ np.asarray(ned, dtype=float))

    def velocity_to_plane(self, lat: float, lon: float, v_ned: np.ndarray) -> np.ndarray:
        """A velocity ``v_ned`` (m/s) given in the local NED axes at ``lat``, ``lon`` (rad),
        rotated into this plane's axes (m/s)."""
        return self._rot @ (ned_rotation(lat, lon).T @ np.asarray(v_ned, dtype=float))

    def velocity_from_plane(self, lat: float, lon: float, v_plane: np.ndarray) -> np.ndarray:
        """A velocity ``v_plane`` (m/s) in this plane's axes, rotated into the local NED axes
        at ``lat``, ``lon`` (rad): the inverse of ``velocity_to_plane``."""
        return ned_rotation(lat, lon) @ (self._rot.T @ np.asarray(v_plane, dtype=float))
