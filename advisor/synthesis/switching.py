r"""The unequal-speed family: the slower vehicle's switch from its max-rate turn to straight flight.

Maurer, Tarnopolskaya & Fulton (ANZIAM J. 53, 2012) show for equal turn rates and unequal speeds
that the only singular control is flying straight, never by both at once; their numerics, and
this project's brute force at unequal turn rates too (``docs/unequal_speeds.md``), have only the
slower vehicle use it, once, after a max-rate turn. ``best_switch`` finds the best such switch
time for one direction pair exactly (closed-form stationary times, located jumps, each scored
by the certified kernel of ``closest_approach``). Units are the paper's: lengths in R1, times in
1/ω1max, rates in ω1max, ν = V2/V1.
"""

from __future__ import annotations

import math

from numba import njit

from .closest_approach import NOT_CONVERGING, OK, TWO_PI, first_cpa, propagate

#: Most stationary switch times tried per strategy (a long, slowly closing maneuver by a vehicle
#: with a high turn rate has many; the earliest are kept).
MAX_SWITCH_CANDIDATES = 256


@njit(cache=True)
def switch_times(x0, y0, theta0, s1, s2, nu, t_end, out):
    r"""The stationary switch times of the slower vehicle, in (0, ``t_end``); returns how many.

    The maneuver: both turn at s1, s2 until t_s, then the slower vehicle (vehicle 2 when ν < 1,
    vehicle 1 when ν > 1; none at ν = 1) flies straight to the first closest approach T. Let
    a be the switching vehicle (speed v_a, rate s_a, heading h_a and position p_a at t = 0, in
    the inertial frame of vehicle 1 at t = 0, as y + i x) and b the other. The relative position
    D = p_b - p_a at T is stationary in t_s (by the envelope theorem, since ṙ(T) = 0) when

        d r_T² / d t_s ∝ (T - t_s) Im(e^{-iψ_a} D(T)) = 0,      ψ_a = h_a + s_a t_s,

    that is when D(T) lies along a's straight track; with ṙ(T) = 0 this needs
    cos(ψ_b(T) - ψ_a) = v_a/v_b, possible only for the slower vehicle (so the faster never has an
    interior optimum; at equal speeds none exists). Putting ψ_b(T) = ψ_a ± α, α = arccos(v_a/v_b),
    into Im(e^{-iψ_a} D(T)) = 0 removes T and leaves a sinusoid in t_s:

        Im(W e^{-i s_a t_s}) = -Im(c±),
        W = e^{-ih_a} (p_b - p_a - v_b e^{ih_b}/(i s_b)) + v_a/(i s_a),
        c± = v_b e^{±iα}/(i s_b) - v_a/(i s_a),

    solved in closed form: up to four times per period 2π/|s_a|. ``x0``, ``y0``: vehicle 2's
    position in vehicle 1's body frame, R1; ``theta0``: relative heading, rad; ``s1``, ``s2``:
    the turn rates before the switch, ω1max; ``nu``: ν = V2/V1; ``t_end``: only times below it
    (1/ω1max); ``out`` (length ``MAX_SWITCH_CANDIDATES``) gets the times, ascending per
    family, not sorted overall.
    """
    if nu == 1.0 or s1 == 0.0 or s2 == 0.0:
        return 0
    q0 = complex(y0, x0)
    e_th = complex(math.cos(theta0), math.sin(theta0))
    if nu < 1.0:  # vehicle 2 switches
        pa, ea, va, sa = q0, e_th, nu, s2
        pb, eb, vb, sb = complex(0.0, 0.0), complex(1.0, 0.0), 1.0, s1
    else:
        pa, ea, va, sa = complex(0.0, 0.0), complex(1.0, 0.0), 1.0, s1
        pb, eb, vb, sb = q0, e_th, nu, s2
    W = ea.conjugate() * (pb - pa - vb * eb / complex(0.0, sb)) + va / complex(0.0, sa)
    R = abs(W)
    if R == 0.0:
        return 0
    phi = math.atan2(W.imag, W.real)
    alpha = math.acos(va / vb)
    period = TWO_PI / abs(sa)
    n = 0
    for sign in (1.0, -1.0):
        c = vb * complex(math.cos(sign * alpha), math.sin(sign * alpha)) / complex(0.0, sb)
        c -= va / complex(0.0, sa)
        kappa = -c.imag / R
        if abs(kappa) > 1.0:
            continue
        beta = math.asin(kappa)
        for base in (phi - beta, phi - math.pi + beta):
            t = base / sa
            t -= period * math.floor(t / period)
            while t < t_end and n < out.shape[0]:
                if t > 0.0:
                    out[n] = t
                    n += 1
                t += period
    return n


@njit(cache=True)
def switched_cpa(x0, y0, theta0, s1, s2, nu, vehicle, ts, t_max):
    """First closest approach when ``vehicle`` (1 or 2) goes straight at ``ts`` (1/ω1max).

    Exact arcs to ``ts`` (``propagate``), then the certified search with that vehicle's rate 0.
    A closing start is assumed and the first closest approach is assumed to lie after ``ts``
    (``ts`` below the no-switch maneuver time). Returns ``(T, r_T, status)`` as ``first_cpa``,
    T counted from t = 0; a range already opening at ``ts`` (rounding at the very end) is a
    closest approach there. ``x0``, ``y0`` (R1), ``theta0`` (rad): the state at t = 0; ``s1``,
    ``s2``: both turn rates before the switch (ω1max); ``nu``: ν = V2/V1; ``t_max``: the search
    horizon from t = 0 (1/ω1max).
    """
    x, y, th = x0, y0, theta0
    if ts > 0.0:
        x, y, th = propagate(x0, y0, theta0, s1, s2, nu, ts)
    r1 = 0.0 if vehicle == 1 else s1
    r2 = 0.0 if vehicle == 2 else s2
    T, r, code = first_cpa(x, y, th, r1, r2, nu, t_max - ts)
    if code == NOT_CONVERGING:
        return ts, r, OK
    return ts + T, r, code


#: Switch times sampled per strategy to find the jumps of the first closest approach.
SWITCH_GRID = 8
#: Bisection steps locating a jump (the bracket shrinks to 2^-BISECT_STEPS of a grid cell:
#: a miss within about 1e-10 of the tangency's).
BISECT_STEPS = 32


@njit(cache=True)
def _better(r, T, best_r, best_T):
    return r > best_r or (r == best_r and best_T > T)


@njit(cache=True)
def _range_at(x0, y0, theta0, s1, s2, nu, ts):
    """The range at ``ts`` flying the constant pair (closed form): r_T of any switch at or after
    ``ts`` is at most this, since the range decreases from 0 to the no-switch maneuver time."""
    x, y, _ = propagate(x0, y0, theta0, s1, s2, nu, ts)
    return math.hypot(x, y)


@njit(cache=True)
def best_switch(x0, y0, theta0, s1, s2, nu, T0, floor, t_max, buf):
    """The slower vehicle's best switch to straight flight in [0, ``T0``) for rates s1, s2,
    among those whose miss exceeds ``floor``.

    The miss r_T(t_s) is smooth except where the first closest approach jumps (a tangency
    ṙ = 0 appears or vanishes before the later minimum: T jumps, r_T with it). So its maximum
    is at t_s = 0, at a stationary time (``switch_times``, closed form) or at a jump, where
    the tangency itself is the closest approach and the larger side is attained. Jumps are
    found on a grid of ``SWITCH_GRID`` times over [0, T0) (T changing by more than three times
    the step) and located by bisection to the side with the larger miss. Every candidate is
    scored exactly by ``switched_cpa``; the largest miss wins, the shorter maneuver among
    equal ones. A switch at t_s misses by at most the range at t_s on the constant pair
    (``_range_at``, decreasing in t_s), so candidates where that is below the best so far (or
    ``floor``) are not scored: they cannot win. Returns ``(vehicle, t_s, T, r_T)``: vehicle 0
    when no switch beats ``floor`` (at ν = 1 always), else 1 or 2. ``x0``, ``y0`` (R1),
    ``theta0`` (rad): the state; ``s1``, ``s2`` (ω1max): the direction pair's rates; ``nu``:
    ν = V2/V1; ``T0``: the constant pair's maneuver time (1/ω1max); ``floor``: the miss to beat
    (R1; the constant pair's plus the tie tolerance); ``t_max``: the search horizon (1/ω1max);
    ``buf``: scratch of length ``MAX_SWITCH_CANDIDATES``.
    """
    if nu == 1.0:
        return 0, 0.0, 0.0, -1.0
    vehicle = 2 if nu < 1.0 else 1
    best_ts, best_T, best_r = 0.0, 0.0, floor
    Ta, ra, ca = switched_cpa(x0, y0, theta0, s1, s2, nu, vehicle, 0.0, t_max)
    if ca == OK and ra > best_r:
        best_ts, best_T, best_r = 0.0, Ta, ra
    n = switch_times(x0, y0, theta0, s1, s2, nu, T0, buf)
    buf[:n].sort()  # ascending: the bound decreases, so the first that cannot win ends it
    for k in range(n):
        if _range_at(x0, y0, theta0, s1, s2, nu, buf[k]) <= best_r:
            break
        T, r, code = switched_cpa(x0, y0, theta0, s1, s2, nu, vehicle, buf[k], t_max)
        if code == OK and _better(r, T, best_r, best_T):
            best_ts, best_T, best_r = buf[k], T, r
    step = T0 / SWITCH_GRID
    ta = 0.0
    for k in range(SWITCH_GRID):
        if _range_at(x0, y0, theta0, s1, s2, nu, ta) <= best_r:
            break  # no later switch can beat the best: the bound only decreases
        tb = (k + 1) * step if k + 1 < SWITCH_GRID else T0 * (1.0 - 1e-15)
        Tb, rb, cb = switched_cpa(x0, y0, theta0, s1, s2, nu, vehicle, tb, t_max)
        if cb == OK and _better(rb, Tb, best_r, best_T):
            best_ts, best_T, best_r = tb, Tb, rb
        if ca == OK and cb == OK and abs(Tb - Ta) > 3.0 * (tb - ta):
            lo, hi, Tlo, Thi, rlo, rhi = ta, tb, Ta, Tb, ra, rb
            for _ in range(BISECT_STEPS):
                mid = 0.5 * (lo + hi)
                if mid <= lo or mid >= hi:
                    break
                Tm, rm, cm = switched_cpa(x0, y0, theta0, s1, s2, nu, vehicle, mid, t_max)
                if cm != OK:
                    break
                # keep the half whose ends still differ like a jump
                if abs(Tm - Tlo) > abs(Thi - Tm):
                    hi, Thi, rhi = mid, Tm, rm
                else:
                    lo, Tlo, rlo = mid, Tm, rm
            if _better(rlo, Tlo, best_r, best_T):
                best_ts, best_T, best_r = lo, Tlo, rlo
            if _better(rhi, Thi, best_r, best_T):
                best_ts, best_T, best_r = hi, Thi, rhi
        ta, Ta, ra, ca = tb, Tb, rb, cb
    if best_r <= floor:
        return 0, 0.0, 0.0, -1.0
    return vehicle, best_ts, best_T, best_r
