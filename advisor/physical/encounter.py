"""Two vehicles' states, as the link layer delivers them, in the plane and in the paper's units.

``VehicleState`` (``vehicle_state``) is the boundary type (SI units and radians, the unit in
each name). It is put into a local tangent plane (``geodesy``), dead-reckoned along its
current turn to a common instant, and the pair is expressed as the paper's non-dimensional
state with a reference vehicle: lengths in R1 = V1/ω1max and times in 1/ω1max of the
reference, θ the course of the other minus the reference's, ω = ω2max/ω1max and the speed
ratio ν = V2/V1.

Vehicles fly the path of their *course* (the direction of their ground velocity, a unicycle);
a multirotor's yaw may differ from it. Turn rates of fixed wings use the ground speed (no wind
model).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInputError
from ..synthesis.kinematics import advance
from .airframes import Airframe
from .geodesy import TangentPlane
from .vehicle_state import MIN_SPEED_MPS, VehicleState


@dataclass(frozen=True)
class Track:
    """A vehicle in the tangent plane (metres, radians, seconds)."""

    sysid: int
    time_s: float
    north_m: float
    east_m: float
    alt_m: float
    climb_mps: float
    speed_mps: float
    course: float  # rad, clockwise from north
    turn_rate: float  # rad/s, current
    airframe: Airframe

    @property
    def max_turn_rate(self) -> float:
        """The largest turn rate of its path at its ground speed (rad/s)."""
        return self.airframe.max_turn_rate(self.speed_mps)

    def at(self, t: float) -> Track:
        """This vehicle dead-reckoned to time ``t`` (s, the advisor's clock) along its current
        turn: an exact arc (``kinematics.advance``), the altitude at the current climb rate."""
        p, course = advance(
            complex(self.north_m, self.east_m),
            self.course,
            self.speed_mps,
            self.turn_rate,
            t - self.time_s,
        )
        return self.moved(t, complex(p), float(course))

    def moved(self, t: float, position: complex, course: float) -> Track:
        """This vehicle at time ``t`` (s) at ``position`` (north + i east, m) on ``course``
        (rad), its speed, turn and climb unchanged, its altitude at the climb rate."""
        return Track(
            self.sysid,
            t,
            float(position.real),
            float(position.imag),
            self.alt_m + self.climb_mps * (t - self.time_s),
            self.climb_mps,
            self.speed_mps,
            float(course),
            self.turn_rate,
            self.airframe,
        )


def pair_at(a: Track, b: Track, t: float) -> tuple[Track, Track]:
    """Both tracks dead-reckoned to time ``t`` (s) along their current turns (``Track.at``),
    in one call of the propagator (``kinematics.advance``).

    ``a`` and ``b``: the two vehicles' ``Track`` (tangent plane, m, rad, s), each at its own
    ``time_s``. Returns the pair (``a`` at ``t``, ``b`` at ``t``), altitudes at their climb
    rates."""
    return PairClock(a, b).pair(t)  # advance's arithmetic, its constant parts done once


class PairClock:
    """``pair_at`` for one pair at many instants, the same floats bit for bit as
    ``kinematics.advance`` with the work that does not depend on the instant done once: the
    positions, the velocities (speed e^{i course}) and the half rates are hoisted; per
    instant (``planar``) the sines, the complex exponential and the complex products are
    numpy's on the same two-element arrays as there (so the same loops, whatever numpy's
    SIMD dispatch), the real products, sums and quotients are done on floats.

    ``a`` and ``b``: the two vehicles' ``Track`` (tangent plane, m, rad, s)."""

    def __init__(self, a: Track, b: Track):
        self.a, self.b = a, b
        self._position = np.asarray(
            (complex(a.north_m, a.east_m), complex(b.north_m, b.east_m)), dtype=complex
        )
        course = np.asarray((a.course, b.course), dtype=float)
        self._velocity = np.asarray((a.speed_mps, b.speed_mps), dtype=float) * np.exp(1j * course)
        self._half_rates = 0.5 * a.turn_rate, 0.5 * b.turn_rate

    def planar(self, t: float) -> tuple[float, float, float, float, float, float]:
        """Both vehicles' north (m), east (m) and course (rad) at time ``t`` (s), as
        ``pair_at(a, b, t)`` gives them: (north a, east a, course a, north b, east b,
        course b).

        The real products and sums of ``advance`` are done on floats (an elementwise product
        or sum of two float64 is rounded once, in numpy as here); the sines, the complex
        exponential and the complex products stay numpy's, on two-element arrays as there.
        sin(h)/h (1 at h = 0, ``arc``'s masked ``np.divide``) is a plain division per
        element: correctly rounded wherever it is done, at a tenth of the masked one's
        cost."""
        a, b = self.a, self.b
        d1, d2 = t - a.time_s, t - b.time_s
        hr1, hr2 = self._half_rates
        h1, h2 = hr1 * d1, hr2 * d2
        half = np.array((h1, h2))
        s1, s2 = np.sin(half).tolist()
        arc_len = np.array(
            (d1 * (s1 / h1 if h1 != 0.0 else 1.0), d2 * (s2 / h2 if h2 != 0.0 else 1.0))
        )
        p = self._position + self._velocity * (np.exp(1j * half) * arc_len)
        pa, pb = complex(p[0]), complex(p[1])
        return (
            pa.real,
            pa.imag,
            float(a.course + a.turn_rate * d1),
            pb.real,
            pb.imag,
            float(b.course + b.turn_rate * d2),
        )

    def pair(self, t: float) -> tuple[Track, Track]:
        """``pair_at(a, b, t)``: both tracks at time ``t`` (s)."""
        na, ea, ca, nb, eb, cb = self.planar(t)
        a, b = self.a, self.b
        return a.moved(t, complex(na, ea), ca), b.moved(t, complex(nb, eb), cb)


def to_track(state: VehicleState, plane: TangentPlane, airframe: Airframe) -> Track:
    """Telemetry ``state`` into the tangent plane ``plane`` as a ``Track`` flown by
    ``airframe``. The current turn rate (rad/s) comes from the roll angle (fixed wing,
    coordinated turn) or the yaw rate (multirotor), clamped to the airframe's limit; the course
    is the direction of the ground velocity. Raises ``InvalidInputError`` for impossible
    input."""
    state.validate()
    ned = plane.to_ned(state.lat_rad, state.lon_rad, state.alt_m)
    v = plane.velocity_to_plane(
        state.lat_rad, state.lon_rad, np.array([state.vn_mps, state.ve_mps, state.vd_mps])
    )
    speed = math.hypot(v[0], v[1])
    path_speed = max(speed, MIN_SPEED_MPS)  # a hovering vehicle: no division by zero
    if airframe.is_fixed_wing:
        rate = airframe.turn_rate_of(state.roll_rad or 0.0, path_speed)
    else:
        rate = state.yaw_rate_rps or 0.0
    lim = airframe.max_turn_rate(path_speed)
    rate = max(-lim, min(lim, rate))
    return Track(
        state.sysid,
        state.time_s,
        float(ned[0]),
        float(ned[1]),
        state.alt_m,
        float(-v[2]),
        speed,
        math.atan2(v[1], v[0]),
        rate,
        airframe,
    )


def too_slow_reason(sysid: int, speed_mps: float) -> str:
    """The words for a vehicle too slow for the turn model (system id ``sysid``, ground speed
    ``speed_mps`` in m/s): the conflict stands, but no turn can be advised."""
    return (
        f"vehicle {sysid}: ground speed {round(speed_mps, 2):g} m/s is below {MIN_SPEED_MPS} "
        "m/s: too slow to fly a path, the turn model does not apply; no turn advised"
    )


@dataclass(frozen=True)
class Nondimensional:
    """The pair in the paper's units with ``reference_sysid`` as vehicle 1.

    ``x``, ``y``: the other vehicle in the reference's body frame (+x right, +y ahead), in units
    of ``length_scale_m``; ``theta`` its course minus the reference's (rad, in [0, 2π));
    ``omega`` = ω2max/ω1max; ``speed_ratio`` ν = V2/V1.
    """

    reference_sysid: int
    other_sysid: int
    x: float
    y: float
    theta: float
    omega: float
    speed_ratio: float
    length_scale_m: float  # R1 = V1 / ω1max
    time_scale_s: float  # 1 / ω1max
    rate_scale_rps: float  # ω1max

    def to_dict(self) -> dict[str, float | int]:
        """The ``nondimensional`` object of ``advise --json`` (the scales in metres, seconds)."""
        return {
            "reference_sysid": self.reference_sysid,
            "x": self.x,
            "y": self.y,
            "theta": self.theta,
            "omega": self.omega,
            "speed_ratio": self.speed_ratio,
            "length_scale_m": self.length_scale_m,
            "time_scale_s": self.time_scale_s,
        }


def nondimensional(ref: Track, other: Track) -> Nondimensional:
    """The paper's (x, y, θ, ω) and ν for two tracks at the same instant, ``ref`` as vehicle 1.

    ``ref``: the reference vehicle's ``Track`` (m, rad, s), whose speed V1 and maximum turn
    rate ω1max set the scales (R1 = V1/ω1max in m, 1/ω1max in s). ``other``: the other
    vehicle's ``Track`` (vehicle 2) at the same instant. Returns the ``Nondimensional`` pair:
    ``other``'s position (x right, y ahead) in ``ref``'s body frame in R1, θ = the course of
    ``other`` minus that of ``ref`` (rad, in [0, 2π)), ω = ω2max/ω1max, ν = V2/V1, and the
    scales. Raises ``InvalidInputError`` when the tracks are not at the same instant, or when
    a vehicle is slower than ``MIN_SPEED_MPS`` (hovering: the turn model does not apply)."""
    if abs(ref.time_s - other.time_s) > 1e-9:
        raise InvalidInputError("tracks must be at the same instant")
    for t in (ref, other):
        if t.speed_mps < MIN_SPEED_MPS:
            raise InvalidInputError(too_slow_reason(t.sysid, t.speed_mps))
    w1 = ref.max_turn_rate
    R1 = ref.speed_mps / w1
    dn = other.north_m - ref.north_m
    de = other.east_m - ref.east_m
    c, s = math.cos(ref.course), math.sin(ref.course)
    y = (dn * c + de * s) / R1
    x = (-dn * s + de * c) / R1
    theta = (other.course - ref.course) % (2.0 * math.pi)
    return Nondimensional(
        ref.sysid,
        other.sysid,
        x,
        y,
        theta,
        other.max_turn_rate / w1,
        other.speed_mps / ref.speed_mps,
        R1,
        1.0 / w1,
        w1,
    )


def straight_line_cpa(a: Track, b: Track) -> tuple[float, float]:
    """Time from ``a.time_s`` to the closest approach flying straight, and its horizontal miss.

    ``a`` and ``b``: the two vehicles' ``Track`` (tangent plane, m, rad, s) at the same
    instant, each flying straight on its course at its speed (the current turns are ignored).
    Returns (seconds, metres). A time ≤ 0 means the range is already opening; the miss is then
    the current range. Raises ``InvalidInputError`` when the tracks are not at the same
    instant."""
    if abs(a.time_s - b.time_s) > 1e-9:
        raise InvalidInputError("tracks must be at the same instant")
    dn, de = b.north_m - a.north_m, b.east_m - a.east_m
    vn = b.speed_mps * math.cos(b.course) - a.speed_mps * math.cos(a.course)
    ve = b.speed_mps * math.sin(b.course) - a.speed_mps * math.sin(a.course)
    v2 = vn * vn + ve * ve
    t = -(dn * vn + de * ve) / v2 if v2 > 0.0 else 0.0
    tt = max(t, 0.0)
    return t, math.hypot(dn + vn * tt, de + ve * tt)


def vertically_separated(a: Track, b: Track, horizon_s: float, threshold_m: float) -> bool:
    """True when the altitude difference of two tracks at the same instant stays
    ≥ ``threshold_m`` (m) over the next ``horizon_s`` seconds (altitudes extrapolated at the
    current climb rates) without changing sign.

    ``a`` and ``b``: the two vehicles' ``Track`` (altitude ``alt_m`` in m, ``climb_mps`` in
    m/s); the order does not matter. A negative ``horizon_s`` counts as 0 (now only)."""
    dz = b.alt_m - a.alt_m
    dvz = b.climb_mps - a.climb_mps
    end = dz + dvz * max(horizon_s, 0.0)
    if dz * end <= 0.0:
        return False  # the altitude difference changes sign: they cross
    return min(abs(dz), abs(end)) >= threshold_m


def range_rate_mps(a: Track, b: Track) -> float:
    """Rate of change of the horizontal range (m/s, > 0 opening) of two tracks at the same
    instant; 0 when they coincide.

    ``a`` and ``b``: the two vehicles' ``Track`` (tangent plane, m, rad, s), each taken at its
    course and speed (symmetric in ``a`` and ``b``)."""
    dn, de = b.north_m - a.north_m, b.east_m - a.east_m
    vn = b.speed_mps * math.cos(b.course) - a.speed_mps * math.cos(a.course)
    ve = b.speed_mps * math.sin(b.course) - a.speed_mps * math.sin(a.course)
    r = math.hypot(dn, de)
    return (dn * vn + de * ve) / r if r > 0 else 0.0
