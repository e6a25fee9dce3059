"""Vehicle dynamics of the simulator: constant speed, turning like ArduPilot's controllers.

A fixed wing banks towards its roll target at its roll-rate limit (or with its time constant)
and turns at g tan(bank)/V, a coordinated turn. A multirotor flying a path turns its velocity
at a yaw rate that follows the commanded yaw rate within its yaw-acceleration limit (or time
constant). Each step integrates the turn exactly over the step (the control is piecewise
constant between steps), so the truth depends on the step length only through the response.

This is the simulator's truth, independent of the advisor's prediction code.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from advisor.physical.airframes import Airframe, G
from advisor.physical.encounter import VehicleState
from advisor.physical.geodesy import TangentPlane


@dataclass
class VehicleModel:
    """One simulated vehicle in a tangent plane (metres, radians, seconds)."""

    sysid: int
    airframe: Airframe
    plane: TangentPlane
    north_m: float
    east_m: float
    alt_m: float
    course: float
    speed_mps: float
    climb_mps: float = 0.0
    control: float = 0.0  # bank (rad) or yaw rate (rad/s), as flown
    target: float = 0.0  # as commanded

    @property
    def turn_rate(self) -> float:
        if self.airframe.is_fixed_wing:
            return G * math.tan(self.control) / self.speed_mps
        return self.control

    def command(self, value: float) -> None:
        """Set the control target, clamped to the airframe's limit."""
        lim = self.airframe.max_control
        self.target = max(-lim, min(lim, value))

    def _respond(self, dt: float) -> None:
        resp = self.airframe.response
        err = self.target - self.control
        if resp.rate_limit is not None:
            step = resp.rate_limit * dt
            self.control += max(-step, min(step, err))
        else:
            self.control += err * (1.0 - math.exp(-dt / resp.time_constant_s))

    def step(self, dt: float) -> None:
        """Advance by ``dt``: the control responds, then the vehicle flies the arc."""
        self._respond(dt)
        w = self.turn_rate
        h = 0.5 * w * dt
        chord = self.speed_mps * dt * (math.sin(h) / h if h != 0.0 else 1.0)
        self.north_m += chord * math.cos(self.course + h)
        self.east_m += chord * math.sin(self.course + h)
        self.course = (self.course + w * dt) % (2.0 * math.pi)
        self.alt_m += self.climb_mps * dt

    def state(
        self, time_s: float, rng: np.random.Generator | None = None, gps_sigma_m: float = 0.0
    ) -> VehicleState:
        """Telemetry as a vehicle reports it (geodetic, local NED velocity), with optional
        seeded GPS noise on the horizontal position."""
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
        fw = self.airframe.is_fixed_wing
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
