"""The physics step of ``sim.dynamics`` compiled with numba (``cache=True``), on plain floats.

The same equations, integration and floating-point operations in the same order as the
pure-Python code it replaces (kept as the tests' oracle, ``tests/dynamics_reference.py``), so a
run gives the very same bits. Three things make that hold, checked by
``tests/test_dynamics_kernel.py`` bit for bit over random states, targets and steps:

- no ``fastmath`` (no reassociation, and no contraction of ``a * b + c`` into an FMA, which
  LLVM does not do without the ``contract`` flag);
- ``math.sin``, ``math.cos``, ``math.tan``, ``math.atan2``, ``math.sqrt`` and ``%`` on floats
  give the same results in numba as in CPython (both call the C library; numba's ``%`` has
  Python's sign rule);
- ``math.hypot`` does not: CPython (3.10 on) computes it with its own correctly-rounding
  algorithm (``vector_norm``: scaled by a power of two, squared and summed without loss, a
  square root and one differential correction), numba calls the C library's ``hypot``, and
  the two differ in the last bit for about 1 in 160 random pairs. ``hypot`` here is that
  algorithm, written for two arguments with Dekker's exact product (no FMA).

A fixed wing's state is (north m, east m, course rad, bank rad), a multirotor's (north m, east
m, yaw rad, yaw rate rad/s, vn m/s, ve m/s); a control's response is a rate limit
(``limit`` > 0, rad/s or rad/s²) or, when ``limit`` is 0, a first-order lag of time constant
``tau`` (s).
"""

from __future__ import annotations

import math

from numba import njit

#: Longest RK4 sub-step (s): five per 10 ms physics step.
SUBSTEP_S = 0.002
#: The multirotor's velocity loop (s), ``sim.dynamics``'s.
VELOCITY_TIME_CONSTANT_S = 0.5
_DBL_MIN = 2.2250738585072014e-308
_TWO_PI = 2.0 * math.pi


@njit(cache=True)
def _split(x):
    """Veltkamp's split of ``x`` into two halves of 26 bits (Dekker 1971, (5.5)–(5.6))."""
    t = x * 134217729.0  # 2**27 + 1
    hi = t - (t - x)
    return hi, x - hi


@njit(cache=True)
def _exact_product(x, y):
    """``x * y`` as hi + lo without loss (Dekker's mul12, no FMA)."""
    xh, xl = _split(x)
    yh, yl = _split(y)
    p = xh * yh
    q = xh * yl + xl * yh
    z = p + q
    return z, p - z + q + xl * yl


@njit(cache=True)
def _norm_scaled(a, b, mx):
    """|(a, b)| for 0 ≤ a, b ≤ mx, mx > 0 normal: as CPython's ``math.hypot``."""
    _, exponent = math.frexp(mx)
    scale = math.ldexp(1.0, -exponent)
    csum, frac1, frac2 = 1.0, 0.0, 0.0
    for x in (a * scale, b * scale):  # exact scaling
        hi, lo = _exact_product(x, x)
        s = csum + hi  # |csum| ≥ |hi|: fast two-sum
        frac2 += (csum - s) + hi
        csum = s
        frac1 += lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2))
    hi, lo = _exact_product(-h, h)
    s = csum + hi
    frac2 += (csum - s) + hi
    csum = s
    frac1 += lo
    x = csum - 1.0 + (frac1 + frac2)
    h += x / (2.0 * h)  # differential correction
    return h / scale


@njit(cache=True)
def hypot(x, y):
    """√(x² + y²) with CPython's ``math.hypot`` rounding (the module docstring).

    ``x``, ``y``: the two legs (any floats; inf wins over nan, as in CPython)."""
    a, b = abs(x), abs(y)
    mx = a if a > b else b
    if math.isinf(a) or math.isinf(b):
        return math.inf
    if math.isnan(a) or math.isnan(b):
        return math.nan
    if mx == 0.0:
        return mx
    if mx < _DBL_MIN:  # subnormal: scaled up first, as CPython does
        return _DBL_MIN * _norm_scaled(a / _DBL_MIN, b / _DBL_MIN, mx / _DBL_MIN)
    return _norm_scaled(a, b, mx)


# --- fixed wing ----------------------------------------------------------------------------


@njit(cache=True)
def _rk4_wing(n, e, c, u, h, v, g, target, tau, lag, rate):
    """One RK4 step of length ``h`` (s) of a fixed wing at speed ``v`` (m/s), gravity ``g``
    (m/s²), from (n, e, c, u);
    ċ = ``rate`` (rad/s), or (``target`` - c)/``tau`` when ``lag``."""
    hh, h6 = 0.5 * h, h / 6.0
    r1 = (target - u) / tau if lag else rate
    k10, k11, k12, k13 = v * math.cos(c), v * math.sin(c), g * math.tan(u) / v, r1
    c2, u2 = c + hh * k12, u + hh * k13
    r2 = (target - u2) / tau if lag else rate
    k20, k21, k22, k23 = v * math.cos(c2), v * math.sin(c2), g * math.tan(u2) / v, r2
    c3, u3 = c + hh * k22, u + hh * k23
    r3 = (target - u3) / tau if lag else rate
    k30, k31, k32, k33 = v * math.cos(c3), v * math.sin(c3), g * math.tan(u3) / v, r3
    c4, u4 = c + h * k32, u + h * k33
    r4 = (target - u4) / tau if lag else rate
    k40, k41, k42, k43 = v * math.cos(c4), v * math.sin(c4), g * math.tan(u4) / v, r4
    return (
        n + h6 * (k10 + 2.0 * k20 + 2.0 * k30 + k40),
        e + h6 * (k11 + 2.0 * k21 + 2.0 * k31 + k41),
        c + h6 * (k12 + 2.0 * k22 + 2.0 * k32 + k42),
        u + h6 * (k13 + 2.0 * k23 + 2.0 * k33 + k43),
    )


@njit(cache=True)
def wing_step(n, e, course, control, v, g, target, tau, limit, dt):
    """A fixed wing's physics step of ``dt`` (s), RK4 on sub-steps (``sim.dynamics``).

    ``n``, ``e``: position (m); ``course``, ``control``: course and bank (rad); ``v``: speed
    (m/s); ``g``: gravity (m/s², ``G_MPS2``, an argument so that a test may change it);
    ``target``: the commanded bank (rad); ``tau``: the bank's time constant (s, used
    when ``limit`` is 0); ``limit``: its rate limit (rad/s; 0: lag). Returns (n, e, course in
    [0, 2π), bank)."""
    n_sub = max(1, math.ceil(dt / SUBSTEP_S - 1e-9))
    h = dt / n_sub
    c, u = course, control
    for _ in range(n_sub):
        s_h = h
        if limit == 0.0:
            n, e, c, u = _rk4_wing(n, e, c, u, s_h, v, g, target, tau, True, 0.0)
            continue
        err = target - u
        if err == 0.0:
            n, e, c, u = _rk4_wing(n, e, c, u, s_h, v, g, target, tau, False, 0.0)
            continue
        t_reach = abs(err) / limit
        rate = math.copysign(limit, err)
        if t_reach >= s_h:
            n, e, c, u = _rk4_wing(n, e, c, u, s_h, v, g, target, tau, False, rate)
            continue
        n, e, c, u = _rk4_wing(n, e, c, u, t_reach, v, g, target, tau, False, rate)
        u = target
        n, e, c, u = _rk4_wing(n, e, c, u, s_h - t_reach, v, g, target, tau, False, 0.0)
    return n, e, c % _TWO_PI, u


# --- multirotor ----------------------------------------------------------------------------


@njit(cache=True)
def accel(vn, ve, s, tn, te, fn, fe, a_max):
    """A multirotor's acceleration (m/s², north and east) at velocity (``vn``, ``ve``) m/s,
    ``s`` s into the physics step, towards the velocity target (``tn``, ``te``) m/s with the
    feed-forward (``fn``, ``fe``) m/s², clamped to ``a_max`` m/s² (``sim.dynamics``)."""
    tau = VELOCITY_TIME_CONSTANT_S
    an = fn + (tn + fn * s - vn) / tau
    ae = fe + (te + fe * s - ve) / tau
    mag = hypot(an, ae)
    if mag > a_max:
        an, ae = an * a_max / mag, ae * a_max / mag
    return an, ae


@njit(cache=True)
def _rk4_rotor(n, e, c, u, vn, ve, s, h, target, tau, lag, rate, tn, te, fn, fe, a_max):
    """One RK4 step of length ``h`` (s) of a multirotor from ``s`` s into the physics step."""
    hh, h6 = 0.5 * h, h / 6.0
    r1 = (target - u) / tau if lag else rate
    a1n, a1e = accel(vn, ve, s, tn, te, fn, fe, a_max)
    y2u = u + hh * r1  # the stages' n, e and yaw enter no derivative
    y2vn, y2ve = vn + hh * a1n, ve + hh * a1e
    r2 = (target - y2u) / tau if lag else rate
    a2n, a2e = accel(y2vn, y2ve, s + hh, tn, te, fn, fe, a_max)
    y3u = u + hh * r2
    y3vn, y3ve = vn + hh * a2n, ve + hh * a2e
    r3 = (target - y3u) / tau if lag else rate
    a3n, a3e = accel(y3vn, y3ve, s + hh, tn, te, fn, fe, a_max)
    y4u = u + h * r3
    y4vn, y4ve = vn + h * a3n, ve + h * a3e
    r4 = (target - y4u) / tau if lag else rate
    a4n, a4e = accel(y4vn, y4ve, s + h, tn, te, fn, fe, a_max)
    return (
        n + h6 * (vn + 2.0 * y2vn + 2.0 * y3vn + y4vn),
        e + h6 * (ve + 2.0 * y2ve + 2.0 * y3ve + y4ve),
        c + h6 * (u + 2.0 * y2u + 2.0 * y3u + y4u),
        u + h6 * (r1 + 2.0 * r2 + 2.0 * r3 + r4),
        vn + h6 * (a1n + 2.0 * a2n + 2.0 * a3n + a4n),
        ve + h6 * (a1e + 2.0 * a2e + 2.0 * a3e + a4e),
    )


@njit(cache=True)
def rotor_step(n, e, yaw, rate, vn, ve, course, target, tau, limit, tn, te, fn, fe, a_max, dt):
    """A multirotor's physics step of ``dt`` (s), RK4 on sub-steps (``sim.dynamics``).

    ``n``, ``e``: position (m); ``yaw`` (rad) and ``rate``, its rate (rad/s); ``vn``, ``ve``:
    velocity (m/s); ``course``: the current course (rad, kept when it stops); ``target``: the
    commanded yaw rate (rad/s); ``tau``: its time constant (s, used when ``limit`` is 0);
    ``limit``: its rate limit (rad/s²; 0: lag); ``tn``, ``te``: the velocity target (m/s);
    ``fn``, ``fe``: the feed-forward acceleration (m/s²); ``a_max``: the acceleration limit
    (m/s²). Returns (n, e, yaw in [0, 2π), yaw rate, vn, ve, speed, course)."""
    n_sub = max(1, math.ceil(dt / SUBSTEP_S - 1e-9))
    h = dt / n_sub
    c, u = yaw, rate
    for k in range(n_sub):
        s = k * h
        if limit == 0.0:
            n, e, c, u, vn, ve = _rk4_rotor(
                n, e, c, u, vn, ve, s, h, target, tau, True, 0.0, tn, te, fn, fe, a_max
            )
            continue
        err = target - u
        if err == 0.0:
            n, e, c, u, vn, ve = _rk4_rotor(
                n, e, c, u, vn, ve, s, h, target, tau, False, 0.0, tn, te, fn, fe, a_max
            )
            continue
        t_reach = abs(err) / limit
        r = math.copysign(limit, err)
        if t_reach >= h:
            n, e, c, u, vn, ve = _rk4_rotor(
                n, e, c, u, vn, ve, s, h, target, tau, False, r, tn, te, fn, fe, a_max
            )
            continue
        n, e, c, u, vn, ve = _rk4_rotor(
            n, e, c, u, vn, ve, s, t_reach, target, tau, False, r, tn, te, fn, fe, a_max
        )
        u = target
        n, e, c, u, vn, ve = _rk4_rotor(
            n, e, c, u, vn, ve, s + t_reach, h - t_reach, target, tau, False, 0.0,
            tn, te, fn, fe, a_max,
        )  # fmt: skip
    speed = hypot(vn, ve)
    if speed > 1e-6:  # stopped: the course is the last one
        course = math.atan2(ve, vn) % _TWO_PI
    return n, e, c % _TWO_PI, u, vn, ve, speed, course
