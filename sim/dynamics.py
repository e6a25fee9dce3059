"""Vehicle dynamics of the simulator: constant speed, turning like ArduPilot's controllers.

The simulator's truth, with its own vehicle description (``sim.vehicle_spec``) and its own
equations of motion, integrated numerically; nothing here uses the advisor's airframe model
or its closed-form arcs, so the closed-loop tests compare two independent computations.

State: north n, east e (m), course ψ (rad, clockwise from north), control c (bank φ in rad
for a fixed wing, yaw rate r in rad/s for a multirotor); speed V (m/s) and climb rate are
constant, altitude changes linearly.

    ṅ = V cos ψ,   ė = V sin ψ,   ψ̇ = g tan(φ)/V (fixed wing, coordinated turn) or r,
    ċ = ±L towards the target until it is reached (rate limit L), or (c* - c)/τ (lag τ).

Integration: each physics step ``dt`` is cut into sub-steps of at most ``SUBSTEP_S`` and each
sub-step is integrated by classical fourth-order Runge-Kutta on (n, e, ψ, c). A rate-limited
control has a kink where it reaches its target; the sub-step is split there, so that RK4 only
ever sees a smooth right-hand side (ċ = ±L, then ċ = 0) and the control lands exactly on its
target instead of chattering about it. The target is constant over a physics step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from advisor.physical.encounter import VehicleState
from advisor.physical.geodesy import TangentPlane

from .vehicle_spec import G_MPS2, VehicleSpec

#: Longest RK4 sub-step (s): five per 10 ms physics step.
SUBSTEP_S = 0.002

_State = tuple[float, float, float, float]  # north m, east m, course rad, control


@dataclass
class VehicleModel:
    """One simulated vehicle in a tangent plane (metres, radians, seconds).

    ``control`` is the bank (rad, fixed wing) or yaw rate (rad/s, multirotor) as flown,
    ``target`` the one commanded (clamped to ``spec.max_control``).
    """

    sysid: int
    spec: VehicleSpec
    plane: TangentPlane
    north_m: float
    east_m: float
    alt_m: float
    course: float  # rad, clockwise from north
    speed_mps: float
    climb_mps: float = 0.0
    control: float = 0.0  # bank (rad) or yaw rate (rad/s), as flown
    target: float = 0.0  # as commanded

    @property
    def turn_rate(self) -> float:
        """Current course rate (rad/s, positive to the right)."""
        return self._course_rate(self.control)

    def _course_rate(self, control: float) -> float:
        if self.spec.is_fixed_wing:
            return G_MPS2 * math.tan(control) / self.speed_mps
        return control

    def command(self, value: float) -> None:
        """Set the control target (bank rad or yaw rate rad/s), clamped to the limit.

        ``value``: the commanded bank (rad, fixed wing) or yaw rate (rad/s, multirotor),
        clamped to ±``spec.max_control``; the flown ``control`` follows it from the next
        ``step`` on (rate limit or lag)."""
        lim = self.spec.max_control
        self.target = max(-lim, min(lim, value))

    def _derivative(self, y: _State, control_rate: float | None) -> _State:
        _, _, course, control = y
        v = self.speed_mps
        if control_rate is None:  # first-order lag
            control_rate = (self.target - control) / self.spec.control_time_constant_s
        turn = self._course_rate(control)
        return (v * math.cos(course), v * math.sin(course), turn, control_rate)

    def _rk4(self, y: _State, h: float, control_rate: float | None) -> _State:
        """One classical RK4 step of length ``h`` (s); ``control_rate`` is ċ when it is a
        constant of the piece (rate limit), None for the lag (ċ from the state)."""
        f = self._derivative
        k1 = f(y, control_rate)
        k2 = f(tuple(a + 0.5 * h * b for a, b in zip(y, k1, strict=True)), control_rate)
        k3 = f(tuple(a + 0.5 * h * b for a, b in zip(y, k2, strict=True)), control_rate)
        k4 = f(tuple(a + h * b for a, b in zip(y, k3, strict=True)), control_rate)
        return tuple(
            a + h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
            for a, b1, b2, b3, b4 in zip(y, k1, k2, k3, k4, strict=True)
        )

    def _substep(self, y: _State, h: float) -> _State:
        limit = self.spec.control_rate_limit
        if limit is None:
            return self._rk4(y, h, None)
        err = self.target - y[3]
        if err == 0.0:
            return self._rk4(y, h, 0.0)
        t_reach = abs(err) / limit
        if t_reach >= h:
            return self._rk4(y, h, math.copysign(limit, err))
        n, e, course, _ = self._rk4(y, t_reach, math.copysign(limit, err))
        return self._rk4((n, e, course, self.target), h - t_reach, 0.0)

    def step(self, dt: float) -> None:
        """Advance by ``dt`` (s) towards the current target: RK4 on sub-steps (module doc)."""
        n_sub = max(1, math.ceil(dt / SUBSTEP_S - 1e-9))
        h = dt / n_sub
        y: _State = (self.north_m, self.east_m, self.course, self.control)
        for _ in range(n_sub):
            y = self._substep(y, h)
        self.north_m, self.east_m, course, self.control = y
        self.course = course % (2.0 * math.pi)
        self.alt_m += self.climb_mps * dt

    def state(
        self, time_s: float, rng: np.random.Generator | None = None, gps_sigma_m: float = 0.0
    ) -> VehicleState:
        """Telemetry as a vehicle reports it at ``time_s`` (s): geodetic position, local NED
        velocity (m/s), roll (rad, fixed wing) or yaw rate (rad/s, multirotor), with optional
        seeded GPS noise of ``gps_sigma_m`` (m, per horizontal axis) drawn from ``rng``."""
        n, e = self.north_m, self.east_m
        if rng is not None and gps_sigma_m > 0.0:
            n += rng.normal(0.0, gps_sigma_m)
            e += rng.normal(0.0, gps_sigma_m)
        # horizontal position from the plane; the altitude is the model's own (geodetic)
        lat, lon, _ = self.plane.from_ned(np.array([n, e, -self.alt_m]))
        v_plane = np.array(
            [
                self.speed_mps * math.cos(self.course),
                self.speed_mps * math.sin(self.course),
                -self.climb_mps,
            ]
        )
        v = self.plane.velocity_from_plane(lat, lon, v_plane)
        fw = self.spec.is_fixed_wing
        return VehicleState(
            sysid=self.sysid,
            time_s=time_s,
            lat_rad=lat,
            lon_rad=lon,
            alt_m=self.alt_m,
            vn_mps=float(v[0]),
            ve_mps=float(v[1]),
            vd_mps=float(v[2]),
            heading_rad=self.course,
            roll_rad=self.control if fw else 0.0,
            yaw_rate_rps=None if fw else self.control,
        )
