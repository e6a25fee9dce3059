"""GUIDED as ArduPilot flies it between and after targets, on the simulator's own model.

A GUIDED target (a fixed wing's roll, a multirotor's velocity and yaw rate) is in force for
``GUIDED_TIMEOUT_S`` after it arrived (ArduPlane: the forced roll is flown while less than
3 s old; ArduCopter: GUID_TIMEOUT). Without one in force:

- a multirotor's velocity target is zero (it decelerates and stops) and its yaw rate too;
- a fixed wing loiters round its GUIDED waypoint, which on entering GUIDED is where it was
  (ArduPlane ``ModeGuided::_enter`` makes the current location the guided waypoint and GUIDED
  navigates to it by loitering), at the radius ``VehicleSpec.loiter_radius_m`` (ArduPlane's
  WP_LOITER_RAD: positive clockwise seen from above, negative counter-clockwise), its bank
  within its limit.

The loiter controller is the simulator's own, not ArduPlane's L1: a guidance vector field
(Nelson et al., "Vector field path following for miniature air vehicles", 2007). At
distance d from the centre, bearing γ from the centre to the aircraft, radius ρ = |R| and
direction λ = sign R (+1 clockwise), the course it wants is

    χd = γ + λ (π/2 + atan(k (d - ρ)/ρ)),

along the circle's tangent on it, turned inwards outside it (towards the centre from far off)
and outwards inside it (from the centre itself, atan(1/k) off the course it has, to the side
of λ); every path of the field ends on the circle, flown in the direction λ. The course
rate commanded is the field's own rate along the path plus a correction of the course error,

    ω = dχd/dt + K_COURSE wrap(χd - χ),   dχd/dt = γ̇ + λ k ḋ / (ρ (1 + (k (d - ρ)/ρ)²)),

with γ̇ = V sin(χ - γ)/d and ḋ = V cos(χ - γ), flown as the coordinated bank atan(ω V / g),
clamped to the bank limit (on the circle ω = λ V/ρ: the bank of a ρ turn). At the centre
itself (d < ``CENTRE_M``) γ is taken along the course, as if the aircraft were just past the
centre. A circle tighter than the bank allows is flown at the bank limit, wider than asked
(ArduPlane too can only bank to its limit). Simplifications, stated: no wind, and the radius
is not scaled with altitude (ArduPlane scales it by EAS2TAS²). The gains are the
simulator's choice (converged onto the circle within about 20 s from its centre at 18 m/s),
not ArduPlane's NAVL1_PERIOD and NAVL1_DAMPING.
"""

from __future__ import annotations

import math

from .dynamics import VehicleModel
from .targets import CopterTarget
from .vehicle_spec import G_MPS2

#: How long a GUIDED target stays in force after it arrived (s).
GUIDED_TIMEOUT_S = 3.0
#: The loiter's course-error gain K_COURSE (1/s).
K_COURSE = 1.0
#: The loiter field's convergence gain k (dimensionless): 63° off the tangent one radius out.
K_FIELD = 2.0
#: Closer to the loiter centre than this (m), the bearing from it is taken along the course.
CENTRE_M = 0.1


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def loiter_bank(model: VehicleModel, centre: tuple[float, float], radius_m: float) -> float:
    """The bank (rad, positive right) that steers a fixed wing onto a loiter circle.

    ``model``: the fixed wing (its position, course and speed); ``centre``: the circle's
    centre (m north and east in the model's plane); ``radius_m``: its radius (m), positive
    clockwise seen from above, negative counter-clockwise. Returns the coordinated bank of
    the vector field's course rate (module docstring), clamped to ``spec.max_bank_rad``."""
    lam, rho = math.copysign(1.0, radius_m), abs(radius_m)
    dn, de = model.north_m - centre[0], model.east_m - centre[1]
    d, v, chi = math.hypot(dn, de), max(model.speed_mps, 0.1), model.course
    gamma = chi if d < CENTRE_M else math.atan2(de, dn)
    gamma_rate = 0.0 if d < CENTRE_M else v * math.sin(chi - gamma) / d
    d_rate = v * math.cos(chi - gamma)
    e = K_FIELD * (d - rho) / rho
    want = gamma + lam * (0.5 * math.pi + math.atan(e))
    want_rate = gamma_rate + lam * K_FIELD * d_rate / (rho * (1.0 + e * e))
    rate = want_rate + K_COURSE * _wrap(want - chi)
    lim = model.spec.max_bank_rad
    return max(-lim, min(lim, math.atan(rate * v / G_MPS2)))


def fly_guided(
    model: VehicleModel,
    target: tuple[float, float] | CopterTarget | None,
    entry: tuple[float, float],
    now_s: float,
) -> tuple[float, float] | CopterTarget | None:
    """Set ``model``'s commands for one GUIDED control step; returns the target still in force.

    ``model``: the vehicle; ``target``: its last GUIDED target, (roll rad, received s) for a
    fixed wing or a ``CopterTarget``, or None; ``entry``: where it entered GUIDED (m north and
    east), the fixed wing's loiter centre; ``now_s``: simulator time (s). A target older than
    ``GUIDED_TIMEOUT_S`` lapses (None is returned); without one the fixed wing loiters round
    ``entry`` and the multirotor stops (module docstring)."""
    fixed_wing = model.spec.is_fixed_wing
    stamp = None if target is None else target[-1] if fixed_wing else target.time_s
    if stamp is None or now_s - stamp > GUIDED_TIMEOUT_S:
        if fixed_wing:
            model.command(loiter_bank(model, entry, model.spec.loiter_radius_m))
        else:
            model.command(0.0)
            model.command_velocity((0.0, 0.0))
        return None
    if fixed_wing:
        model.command(target[0])
    else:
        model.command(target.yaw_rate)
        model.command_velocity(target.velocity_at(now_s), (target.an, target.ae))
    return target
