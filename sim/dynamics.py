"""Vehicle dynamics of the simulator: turning like ArduPilot's controllers.

The simulator's truth, with its own vehicle description (``sim.vehicle_spec``) and its own
equations of motion, integrated numerically; nothing here uses the advisor's airframe model
or its closed-form arcs, so the closed-loop tests compare two independent computations.

Fixed wing: north n, east e (m), course ψ (rad, clockwise from north), bank φ (rad); speed V
(m/s) and climb rate constant, altitude changing linearly; the nose points along the course.

    ṅ = V cos ψ,   ė = V sin ψ,   ψ̇ = g tan(φ)/V (coordinated turn),

Multirotor, as ArduCopter's GUIDED flies it (``ModeGuided::velaccel_control_run``): the
horizontal velocity v = (vn, ve) and the yaw are controlled apart. The velocity tracks a
target v* with a feed-forward acceleration a* (both from the command); ArduCopter projects
its target forward by the acceleration (``AC_PosControl::input_vel_accel_NE``), so within a
physics step v*(s) = v*₀ + a* s. The velocity loop is first order with time constant
``VELOCITY_TIME_CONSTANT_S`` plus the feed-forward, its acceleration clamped to the spec's
``max_accel_mps2`` (WPNAV_ACCEL):

    ṅ = vn,  ė = ve,  v̇ = clamp(a* + (v*(s) - v)/τv, |·| ≤ a_max),  ψ̇ = r (the yaw),

and the yaw rate r follows its command. The ground course is the direction of v. With the
velocity on its target and a* the centripetal acceleration of a target turning at rate ω
(|a*| = |v| ω ≤ a_max), the path turns at ω whatever the yaw does; a path that is to turn
faster than a_max/V cannot. Stated simplifications: no jerk limit, and the whole acceleration
(feed-forward included) is clamped to a_max, where ArduCopter clamps the correction to
WPNAV_ACCEL and the total to its lean-angle limit (the cautious reading).

Controls (bank φ for a fixed wing, yaw rate r for a multirotor): ċ = ±L towards the target
until it is reached (rate limit L), or (c* - c)/τ (lag τ).

Integration: each physics step ``dt`` is cut into sub-steps of at most ``SUBSTEP_S`` and each
sub-step is integrated by classical fourth-order Runge-Kutta on (n, e, ψ, c) (fixed wing) or
(n, e, ψ, r, vn, ve) (multirotor). A rate-limited control has a kink where it reaches its
target; the sub-step is split there, so that RK4 only ever sees a smooth control (ċ = ±L,
then ċ = 0) and it lands exactly on its target instead of chattering about it. The targets
are constant over a physics step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from advisor.physical.encounter import VehicleState
from advisor.physical.geodesy import TangentPlane

from .dynamics_kernel import SUBSTEP_S, VELOCITY_TIME_CONSTANT_S, rotor_step, wing_step
from .vehicle_spec import G_MPS2, VehicleSpec

# SUBSTEP_S (s), the longest RK4 sub-step: five per 10 ms physics step.
# VELOCITY_TIME_CONSTANT_S (s), the multirotor's velocity loop: its correction is (v* - v)/τv,
# of the order of ArduCopter's shaping at its defaults; the centripetal feed-forward, not
# this, turns it. Both are defined in sim.dynamics_kernel, which compiles ``step``.

#: ``VehicleModel.step`` runs the compiled kernel (``sim.dynamics_kernel``) when True, else the
#: same operations interpreted (``_substep`` over ``_rk4``): the same bits either way (tested).
#: ``python -m sim`` (``sim.server.main``) interprets: numba's first compiled call in a process
#: costs ~0.35 s even from its cache, more than 90 s of flight interpreted (~0.2 s); in an
#: in-process run the advisor has paid it already and the kernel's own first call is ~7 ms.
COMPILED = True

#: (north m, east m, heading rad, control) or, multirotor, (..., vn m/s, ve m/s)
_State = tuple[float, ...]


@dataclass
class VehicleModel:
    """One simulated vehicle in a tangent plane (metres, radians, seconds).

    ``control`` is the bank (rad, fixed wing) or yaw rate (rad/s, multirotor) as flown,
    ``target`` the one commanded (clamped to ``spec.max_control``). ``course`` is the
    direction of the ground velocity; ``speed_mps`` the ground speed (a multirotor's changes
    with its velocity, ``vn_mps`` and ``ve_mps``, which start along ``course``). ``yaw`` is
    a multirotor's heading (rad; starts on the course, None until then); a fixed wing's is
    its course. ``vel_target`` and ``accel_ff`` are a multirotor's velocity target (m/s,
    north and east; None: its own velocity, held) and feed-forward acceleration (m/s²).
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
    yaw: float | None = None
    vn_mps: float | None = None
    ve_mps: float | None = None
    vel_target: tuple[float, float] | None = None
    accel_ff: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        if self.yaw is None:
            self.yaw = self.course
        if self.vn_mps is None or self.ve_mps is None:
            self.vn_mps = self.speed_mps * math.cos(self.course)
            self.ve_mps = self.speed_mps * math.sin(self.course)

    @property
    def heading(self) -> float:
        """Where the nose points (rad, clockwise from north): a multirotor's yaw, a fixed
        wing's course."""
        return self.course if self.spec.is_fixed_wing else self.yaw % (2.0 * math.pi)

    @property
    def turn_rate(self) -> float:
        """Current heading rate (rad/s, positive to the right): a fixed wing's course rate,
        a multirotor's yaw rate (its path turns by its velocity, ``path_rate``)."""
        return self._course_rate(self.control)

    @property
    def path_rate(self) -> float:
        """Current course rate of the path (rad/s, positive to the right)."""
        if self.spec.is_fixed_wing:
            return self.turn_rate
        vn, ve = self.vn_mps, self.ve_mps
        an, ae = self._accel(vn, ve, 0.0)
        v2 = vn * vn + ve * ve
        return 0.0 if v2 < 1e-12 else (vn * ae - ve * an) / v2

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

    def command_velocity(
        self, vel: tuple[float, float] | None, accel: tuple[float, float] = (0.0, 0.0)
    ) -> None:
        """A multirotor's horizontal velocity target ``vel`` (m/s, north and east; None: hold
        the velocity it has) and feed-forward acceleration ``accel`` (m/s², north and east),
        from the next ``step`` on (the module docstring)."""
        self.vel_target = None if vel is None else (float(vel[0]), float(vel[1]))
        self.accel_ff = (float(accel[0]), float(accel[1]))

    def _accel(self, vn: float, ve: float, s: float) -> tuple[float, float]:
        """The multirotor's acceleration (m/s²) at velocity (vn, ve) ``s`` s into the step."""
        fn, fe = self.accel_ff
        tn, te = self.vel_target if self.vel_target is not None else (vn, ve)
        tau = VELOCITY_TIME_CONSTANT_S
        an = fn + (tn + fn * s - vn) / tau
        ae = fe + (te + fe * s - ve) / tau
        mag, lim = math.hypot(an, ae), self.spec.max_accel_mps2
        if mag > lim:
            an, ae = an * lim / mag, ae * lim / mag
        return an, ae

    def _derivative(self, y: _State, s: float, control_rate: float | None) -> _State:
        if control_rate is None:  # first-order lag
            control_rate = (self.target - y[3]) / self.spec.control_time_constant_s
        if self.spec.is_fixed_wing:
            _, _, course, control = y
            v = self.speed_mps
            turn = self._course_rate(control)
            return (v * math.cos(course), v * math.sin(course), turn, control_rate)
        _, _, _, rate, vn, ve = y
        an, ae = self._accel(vn, ve, s)
        return (vn, ve, rate, control_rate, an, ae)

    def _rk4(self, y: _State, s: float, h: float, control_rate: float | None) -> _State:
        """One classical RK4 step of length ``h`` (s) from ``s`` s into the physics step;
        ``control_rate`` is ċ when it is a constant of the piece (rate limit), None for the
        lag (ċ from the state). ``_derivative``'s stages written out, with the very same
        floating-point operations in the same order (the same bits: a run repeats exactly),
        for speed: the simulator steps each vehicle 500 times per simulated second. ``step``
        also runs a compiled copy (``sim.dynamics_kernel``, ``COMPILED``)."""
        hh, h6 = 0.5 * h, h / 6.0
        tau, target = self.spec.control_time_constant_s, self.target
        lag = control_rate is None
        if self.spec.is_fixed_wing:
            n, e, c, u = y
            v = self.speed_mps
            cos, sin, tan = math.cos, math.sin, math.tan
            r1 = (target - u) / tau if lag else control_rate
            k1 = (v * cos(c), v * sin(c), G_MPS2 * tan(u) / v, r1)
            c2, u2 = c + hh * k1[2], u + hh * k1[3]
            r2 = (target - u2) / tau if lag else control_rate
            k2 = (v * cos(c2), v * sin(c2), G_MPS2 * tan(u2) / v, r2)
            c3, u3 = c + hh * k2[2], u + hh * k2[3]
            r3 = (target - u3) / tau if lag else control_rate
            k3 = (v * cos(c3), v * sin(c3), G_MPS2 * tan(u3) / v, r3)
            c4, u4 = c + h * k3[2], u + h * k3[3]
            r4 = (target - u4) / tau if lag else control_rate
            k4 = (v * cos(c4), v * sin(c4), G_MPS2 * tan(u4) / v, r4)
            return (
                n + h6 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
                e + h6 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
                c + h6 * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]),
                u + h6 * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3]),
            )
        acc = self._accel
        n, e, c, u, vn, ve = y  # a multirotor: yaw, yaw rate, velocity
        r1 = (target - u) / tau if lag else control_rate
        k1 = (vn, ve, u, r1, *acc(vn, ve, s))
        y2 = (n + hh * k1[0], e + hh * k1[1], c + hh * k1[2], u + hh * k1[3])
        y2 += (vn + hh * k1[4], ve + hh * k1[5])
        r2 = (target - y2[3]) / tau if lag else control_rate
        k2 = (y2[4], y2[5], y2[3], r2, *acc(y2[4], y2[5], s + hh))
        y3 = (n + hh * k2[0], e + hh * k2[1], c + hh * k2[2], u + hh * k2[3])
        y3 += (vn + hh * k2[4], ve + hh * k2[5])
        r3 = (target - y3[3]) / tau if lag else control_rate
        k3 = (y3[4], y3[5], y3[3], r3, *acc(y3[4], y3[5], s + hh))
        y4 = (n + h * k3[0], e + h * k3[1], c + h * k3[2], u + h * k3[3])
        y4 += (vn + h * k3[4], ve + h * k3[5])
        r4 = (target - y4[3]) / tau if lag else control_rate
        k4 = (y4[4], y4[5], y4[3], r4, *acc(y4[4], y4[5], s + h))
        return tuple(
            a + h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
            for a, b1, b2, b3, b4 in zip(y, k1, k2, k3, k4, strict=True)
        )

    def _substep(self, y: _State, s: float, h: float) -> _State:
        limit = self.spec.control_rate_limit
        if limit is None:
            return self._rk4(y, s, h, None)
        err = self.target - y[3]
        if err == 0.0:
            return self._rk4(y, s, h, 0.0)
        t_reach = abs(err) / limit
        if t_reach >= h:
            return self._rk4(y, s, h, math.copysign(limit, err))
        y = self._rk4(y, s, t_reach, math.copysign(limit, err))
        y = (*y[:3], self.target, *y[4:])
        return self._rk4(y, s + t_reach, h - t_reach, 0.0)

    def _step_interpreted(self, dt: float) -> None:
        """``step`` without numba (``COMPILED`` False): the same operations, the same bits."""
        n_sub = max(1, math.ceil(dt / SUBSTEP_S - 1e-9))
        h = dt / n_sub
        fw = self.spec.is_fixed_wing
        y: _State = (self.north_m, self.east_m, self.course if fw else self.yaw, self.control)
        if not fw:
            if self.vel_target is None:  # hold the velocity it has now (over this step)
                self.vel_target = (self.vn_mps, self.ve_mps)
                self.accel_ff = (0.0, 0.0)
            y = (*y, self.vn_mps, self.ve_mps)
        for k in range(n_sub):
            y = self._substep(y, k * h, h)
        self.north_m, self.east_m, heading, self.control = y[:4]
        self.alt_m += self.climb_mps * dt
        if fw:
            self.course = heading % (2.0 * math.pi)
            return
        self.yaw = heading % (2.0 * math.pi)
        self.vn_mps, self.ve_mps = y[4], y[5]
        self.speed_mps = math.hypot(self.vn_mps, self.ve_mps)
        if self.speed_mps > 1e-6:  # stopped: the course is the last one
            self.course = math.atan2(self.ve_mps, self.vn_mps) % (2.0 * math.pi)

    def step(self, dt: float) -> None:
        """Advance by ``dt`` (s) towards the current targets: RK4 on sub-steps (module doc),
        compiled (``sim.dynamics_kernel``) unless ``COMPILED`` is False: the same bits."""
        if not COMPILED:
            return self._step_interpreted(dt)
        spec = self.spec
        limit = spec.control_rate_limit
        limit = 0.0 if limit is None else limit
        tau = spec.control_time_constant_s
        tau = 1.0 if tau is None else tau  # unused with a rate limit
        if spec.is_fixed_wing:
            self.north_m, self.east_m, self.course, self.control = wing_step(
                self.north_m, self.east_m, self.course, self.control, self.speed_mps, G_MPS2,
                self.target, tau, limit, dt,
            )  # fmt: skip
            self.alt_m += self.climb_mps * dt
            return
        if self.vel_target is None:  # hold the velocity it has now (over this step)
            self.vel_target = (self.vn_mps, self.ve_mps)
            self.accel_ff = (0.0, 0.0)
        (tn, te), (fn, fe) = self.vel_target, self.accel_ff
        (
            self.north_m, self.east_m, self.yaw, self.control,
            self.vn_mps, self.ve_mps, self.speed_mps, self.course,
        ) = rotor_step(
            self.north_m, self.east_m, self.yaw, self.control, self.vn_mps, self.ve_mps,
            self.course, self.target, tau, limit, tn, te, fn, fe, spec.max_accel_mps2, dt,
        )  # fmt: skip
        self.alt_m += self.climb_mps * dt

    def velocity(self) -> tuple[float, float]:
        """The ground velocity (m/s, north and east)."""
        if self.spec.is_fixed_wing:
            return self.speed_mps * math.cos(self.course), self.speed_mps * math.sin(self.course)
        return self.vn_mps, self.ve_mps

    def state(
        self, time_s: float, rng: np.random.Generator | None = None, gps_sigma_m: float = 0.0
    ) -> VehicleState:
        """Telemetry as a vehicle reports it at ``time_s`` (s): geodetic position, local NED
        velocity (m/s), heading (rad), roll (rad, fixed wing) or yaw rate (rad/s,
        multirotor), with optional seeded GPS noise of ``gps_sigma_m`` (m, per horizontal
        axis) drawn from ``rng``."""
        n, e = self.north_m, self.east_m
        if rng is not None and gps_sigma_m > 0.0:
            n += rng.normal(0.0, gps_sigma_m)
            e += rng.normal(0.0, gps_sigma_m)
        # horizontal position from the plane; the altitude is the model's own (geodetic)
        lat, lon, _ = self.plane.from_ned(np.array([n, e, -self.alt_m]))
        vn, ve = self.velocity()
        v = self.plane.velocity_from_plane(lat, lon, np.array([vn, ve, -self.climb_mps]))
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
            heading_rad=self.heading,
            roll_rad=self.control if fw else 0.0,
            yaw_rate_rps=None if fw else self.control,
        )
