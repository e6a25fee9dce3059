r"""First closest approach of a constant-turn pair, and the optimal choice among the strategies.

Compiled with numba (``cache=True``): one state (four strategies) costs a few microseconds, so
the same kernel serves the scalar call, batches and the advisory loop, and results are bitwise
identical between them. Units are the paper's: positions in R1 = V1/ω1max, times in 1/ω1max,
rates in ω1max, angles in radians; ν = V2/V1.

The root search
---------------
With constant rates s1 = σ1 and s2 = ω σ2 the relative position in the inertial frame aligned
with vehicle 1 at t = 0 is (``kinematics``)

    d(t) = q0 + ν e^{iθ0} A(s2, t) - A(s1, t),     v(t) = ν e^{i(θ0 + s2 t)} - e^{i s1 t},

with A(s, t) = (e^{ist} - 1)/(is). The maneuver time T is the first t > 0 with ṙ = 0
(conditions (2)-(3)), that is the first root of

    g(t) = ½ d(r²)/dt = Re(d v̄) = r ṙ,     g' = |v|² + Re(d ā).

Bracketing proof. Let M bound |g''| on [t, t + h]. Taylor's theorem gives, for 0 ≤ τ ≤ h,

    g(t) + g'(t) τ - ½ M τ²  ≤  g(t + τ)  ≤  g(t) + g'(t) τ + ½ M τ².

When g(t) < 0 the majorant (right) is negative for τ below its positive root
τ* = (-g' + sqrt(g'² - 2 M g)) / M, so g has no root in [t, t + min(τ*, h)): stepping by that
amount never passes the first root, and the iterates increase monotonically towards it from
below. Near a simple root τ* is a Newton step less a term of order (M + g'') e²/g', so the
convergence is quadratic. The minorant (left) has a root τ_up when g' > 0 and g'² + 2Mg ≥ 0;
then g(t + τ_up) ≥ 0 and the first root lies in [t + τ*, t + τ_up]. The loop stops when that
certified bracket is narrower than ``T_TOL`` (1e-13) and returns the point one Newton step on
from t, which lies inside it, or when g(t) ≥ 0 lands exactly on the root. A tangency (g
touching 0 from below) is a closest approach by (2) and is returned as one.

Two bounds M are used, in the two branches of ``first_cpa``:

* both rates non-zero (every strategy): d = P + B e^{i s2 t} + C e^{i s1 t} with
  B = ν e^{iθ0}/(i s2), C = i/s1, P = q0 - B - C, so r² = |d|² is a trigonometric polynomial
  with the frequencies s2, s1, s2 - s1 and amplitudes 2|P||B|, 2|P||C|, 2|B||C|, and
  |g''| ≤ |P||B||s2|³ + |P||C||s1|³ + |B||C||s2 - s1|³ for every step length;
* a zero or tiny rate (below ``TINY_RATE``: straight flight, the tails of roll-in and roll-out
  profiles; the bound holds at any rates): g'' = 3 Re(v ā) +
  Re(d j̄) with Re(v ā) = ν (s2 - s1) sin θ(t), |j| ≤ ν s2² + s1², |v| ≤ 1 + ν, hence on
  [t, t + h] |g''| ≤ 3ν|s2 - s1| + (ν s2² + s1²)(|d(t)| + (1 + ν) h), with the step h tied to
  the fastest frequency, h = 1/max(|s1|, |s2|, |s2 - s1|).

Both are inflated by 1e-12 so that rounding in the bound cannot make it too small. At the end
the miss is r² = |d|² + 2gδ + g'δ² one Newton step δ = -g/g' on (inside the bracket), whose
error Mδ³/3 is far below rounding because the bracket width ≈ Mδ²/g' is below T_TOL.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: Convergence of the maneuver time: the last certified step is below this (non-dimensional).
T_TOL = 1e-13
#: Maneuver times closer than this count as equal in the tie-break (10x the root accuracy).
TIME_TIE_TOL = 1e-12
#: Turn rates this close (relative) count as nearly equal frequencies in the step bound.
NEAR_FREQ = 1e-6
#: The nearly-equal-frequency bound is used where it is this much tighter than the global one.
NEAR_GAIN = 1e-3
#: A rate below this (in ω1max) is searched with the bound of the straight-flight branch.
TINY_RATE = 1e-3
#: Iteration cap of the root search (never reached in the supported range; status 2 if it is).
MAX_ITER = 200_000

#: Status codes of one strategy's evaluation.
OK = 0
NOT_CONVERGING = 1  # ṙ(0) ≥ 0: condition (3) fails at the start, the strategy is not admissible
NO_ROOT = 2  # no closest approach found before t_max (or the iteration cap)

_S1 = np.array([1.0, -1.0, 1.0, -1.0])  # RR, LL, RL, LR: vehicle 1
_S2 = np.array([1.0, -1.0, -1.0, 1.0])  # vehicle 2 (multiplied by ω)

TWO_PI = 2.0 * math.pi


@njit(cache=True)
def _turn(s, t):
    """``(e^{ist}, (e^{ist} - 1)/(is))`` from one half-angle sincos, exact for s = 0.

    The half-angle form avoids the cancellation of e^{ist} - 1 at small s t.
    """
    h = 0.5 * s * t
    eh = complex(math.cos(h), math.sin(h))
    if s == 0.0:
        return complex(1.0, 0.0), complex(t, 0.0)
    return eh * eh, eh * (2.0 * math.sin(h) / s)


@njit(cache=True)
def first_cpa(x0, y0, theta0, s1, s2, nu, t_max):
    """First closest approach under constant rates s1 (vehicle 1) and s2 (vehicle 2).

    The maneuver time T is the first t > 0 with ṙ = 0, (2), from a start with ṙ(0) < 0, (3).
    The search is certified, see the module docstring.

    Parameters
    ----------
    x0, y0 : float
        Vehicle 2's initial position in vehicle 1's body frame, in R1.
    theta0 : float
        Initial relative heading θ0, rad.
    s1, s2 : float
        Turn rates in units of ω1max: σ1 and ω σ2 for a strategy; either may be 0 (straight).
    nu : float
        Speed ratio ν = V2/V1.
    t_max : float
        Search horizon, in 1/ω1max.

    Returns
    -------
    (T, r_T, status) : tuple
        Maneuver time (1/ω1max), miss distance (R1) and OK, NOT_CONVERGING (ṙ(0) ≥ 0, then
        T = 0 and r_T the initial range) or NO_ROOT (none before ``t_max``).
    """
    q0 = complex(y0, x0)
    e20 = nu * complex(math.cos(theta0), math.sin(theta0))
    # the trigonometric form has amplitudes ~1/|s|: below TINY_RATE it loses digits and its
    # bound explodes (a roll-out's tail of 1e-14 rad/s gave a false NO_ROOT after 200 000
    # steps); the other branch's bound holds at any rates
    turning = abs(s1) >= TINY_RATE and abs(s2) >= TINY_RATE
    near = False
    dS = aBC = cube1 = dcube = h_near = aP = aB = aC = 0.0
    if turning:
        # r² is a trigonometric polynomial: d = P + B e^{i s2 t} + C e^{i s1 t}
        B = e20 / complex(0.0, s2)
        C = complex(0.0, 1.0 / s1)
        P = q0 - B - C
        aP, aB, aC = abs(P), abs(B), abs(C)
        M_global = aP * aB * abs(s2) ** 3 + aP * aC * abs(s1) ** 3 + aB * aC * abs(s2 - s1) ** 3
        h = math.inf
        # Nearly equal frequencies (RR, LL at ω ≈ 1): B e^{is2t} + C e^{is1t} = (B + C) e^{is1t}
        # + B (e^{is2t} - e^{is1t}); when B + C is small (nearly parallel, formation flight)
        # the bound on that form over a window of one radian is far tighter (module docstring).
        dS = s2 - s1
        near = abs(dS) <= NEAR_FREQ * abs(s1)
        aBC = abs(B + C)
        cube1 = abs(s1) ** 3
        dcube = abs(s2**3 - s1**3)
        h_near = 1.0 / abs(s1)
    else:
        B = C = P = complex(0.0, 0.0)
        M_global = 0.0
        fmax = max(abs(s1), abs(s2), abs(s2 - s1))
        h = 1.0 / fmax if fmax > 0.0 else math.inf
    K = 3.0 * nu * abs(s2 - s1)
    L2 = nu * s2 * s2 + s1 * s1
    t = 0.0
    for it in range(MAX_ITER):
        if turning:
            e2 = B * complex(math.cos(s2 * t), math.sin(s2 * t))  # B e^{i s2 t}
            e1 = C * complex(math.cos(s1 * t), math.sin(s1 * t))  # C e^{i s1 t}
            d = P + e2 + e1
            e2 = complex(0.0, s2) * e2  # ν e^{i(θ0 + s2 t)}
            e1 = complex(0.0, -s1) * e1  # e^{i s1 t}
        else:
            e1, a1 = _turn(s1, t)
            e2, a2 = _turn(s2, t)
            d = q0 + e20 * a2 - a1
            e2 = e20 * e2
        v = e2 - e1
        acc = complex(0.0, s2) * e2 - complex(0.0, s1) * e1
        if near:
            # v = e^{is1t} (ν e^{iφ} - 1), φ = θ0 + (s2 - s1) t, without the cancellation of
            # two unit vectors when v is tiny: ν e^{iφ} - 1 = (ν - 1) e^{iφ} + 2i sin(φ/2) e^{iφ/2}
            phi = theta0 + dS * t
            eh = complex(math.cos(0.5 * phi), math.sin(0.5 * phi))
            w = (nu - 1.0) * (eh * eh) + complex(0.0, 2.0 * math.sin(0.5 * phi)) * eh
            v = e1 * w
            acc = complex(0.0, s1) * v + complex(0.0, dS) * e2
        g = d.real * v.real + d.imag * v.imag
        if it == 0 and g >= 0.0:
            return 0.0, abs(d), NOT_CONVERGING
        gp = v.real * v.real + v.imag * v.imag + d.real * acc.real + d.imag * acc.imag
        if g >= 0.0:
            return t, abs(d), OK  # landed exactly on the root
        if turning:
            M = M_global
            h = math.inf
            if near:
                w = abs(complex(math.cos(dS * t), math.sin(dS * t)) - 1.0) + abs(dS) * h_near
                M_near = aP * (aBC * cube1 + aB * (dcube + cube1 * w)) + aB * aC * abs(dS) ** 3
                if M_near < NEAR_GAIN * M_global:
                    M, h = M_near, h_near
        elif L2 > 0.0:
            M = K + L2 * (abs(d) + (1.0 + nu) * h)
        else:
            M = 0.0  # both straight
        M *= 1.0 + 1e-12  # so that rounding in the bound cannot make it too small
        if M > 0.0:
            # root of the majorant g + g'τ + Mτ²/2 (stable form for either sign of g')
            root = math.sqrt(gp * gp - 2.0 * M * g)
            tau = -2.0 * g / (gp + root) if gp > 0.0 else (root - gp) / M
        elif gp > 0.0:
            tau = -g / gp  # both straight: g is linear and this step is exact
        else:
            return t_max, abs(d), NO_ROOT
        if tau < h and gp > 0.0 and gp * gp + 2.0 * M * g >= 0.0:
            # root of the minorant g + g'τ - Mτ²/2: g(t + up) >= 0, so the first root of g
            # lies in [t + tau, t + up]; stop when that bracket is narrow enough
            up = -2.0 * g / (gp + math.sqrt(gp * gp + 2.0 * M * g)) if M > 0.0 else tau
            if up - tau < T_TOL and up <= h:
                if t + up > t_max:
                    return t_max, abs(d), NO_ROOT
                # the Newton step δ = -g/g' lies in [tau, up]; r² there by Taylor,
                # |d|² + 2gδ + g'δ², off by at most Mδ³/3, where Mδ² ≈ g'(up - tau) is tiny
                step = -g / gp
                r2 = d.real * d.real + d.imag * d.imag + step * (2.0 * g + gp * step)
                return t + step, math.sqrt(max(r2, 0.0)), OK
        tau = min(tau, h)
        if t + tau > t_max:
            return t_max, abs(d), NO_ROOT
        t += tau
    return t, abs(d), NO_ROOT


@njit(cache=True)
def paper_rule(miss, time, status, tie_tol):
    """The paper's rule: largest miss; among misses within ``tie_tol`` of it, shortest time.

    Times within ``TIME_TIE_TOL`` count as equal and keep the array order RR, LL, RL, LR: this
    is deterministic, and it is the rules-of-the-air "both turn right" where the times are
    equal by symmetry (ω = 1 on the RR-LL curve, and the head-on case θ0 = π).

    Parameters
    ----------
    miss, time, status : arrays of length 4
        Each strategy's r_T (R1), T (1/ω1max) and status, in the order RR, LL, RL, LR.
    tie_tol : float
        Misses within this of the best (R1) are tied.

    Returns
    -------
    (winner, tie_break, miss_deficit, time_advantage) : tuple
        winner -1 if no strategy is admissible; ``tie_break`` when two or more candidates were
        tied on miss so the time decided; ``miss_deficit`` = best miss - chosen miss (R1);
        ``time_advantage`` = how much sooner the chosen strategy ends than the next tied one
        (1/ω1max; NaN without a tie).
    """
    best = -1.0
    for k in range(4):
        if status[k] == OK and miss[k] > best:
            best = miss[k]
    if best < 0.0:
        return -1, False, math.nan, math.nan
    winner = -1
    n_tied = 0
    for k in range(4):
        if status[k] == OK and miss[k] >= best - tie_tol:
            n_tied += 1
            if winner < 0 or time[k] < time[winner] - TIME_TIE_TOL:
                winner = k
    advantage = math.nan
    if n_tied >= 2:
        advantage = math.inf
        for k in range(4):
            if k != winner and status[k] == OK and miss[k] >= best - tie_tol:
                advantage = min(advantage, time[k] - time[winner])
    return winner, n_tied >= 2, best - miss[winner], advantage


@njit(cache=True)
def propagate(x0, y0, theta0, s1, s2, nu, T):
    """Body-frame state (x, y, θ) after time T at constant rates (the forward closed form).

    (x0, y0) and the result's (x, y) in R1, θ in rad, rates s1, s2 in ω1max, ν = V2/V1, T in
    1/ω1max. The same map as ``kinematics.relative_state``, inside numba (via ``_turn``).

    ``x0``, ``y0``: vehicle 2's position in vehicle 1's body frame (x right, y ahead), R1.
    ``theta0``: the relative heading at the start, rad. ``s1``, ``s2``: the constant turn rates
    of vehicles 1 and 2, in units of ω1max (0 for straight flight). ``nu``: the speed ratio
    ν = V2/V1. ``T``: the time flown, 1/ω1max. Returns (x, y, θ) at T: the closed-form
    solution, at constant rates, of the equations of motion (1) (in the Cartesian form of the
    forward equations (9), see ``kinematics``); θ = θ0 + (s2 - s1) T is not reduced modulo
    2π.
    """
    e1, a1 = _turn(s1, T)
    _, a2 = _turn(s2, T)
    d = complex(y0, x0) + nu * complex(math.cos(theta0), math.sin(theta0)) * a2 - a1
    q = d * e1.conjugate()
    return q.imag, q.real, theta0 + (s2 - s1) * T


@njit(cache=True)
def first_cpa_piecewise(x0, y0, theta0, nu, durations, rates1, rates2):
    """First closest approach under piecewise-constant rates (roll-in, latency, delays).

    Segment k lasts ``durations[k]`` with rates ``rates1[k]``, ``rates2[k]``; the last segment
    should be long (it is searched up to its duration). Each segment is searched with the
    certified kernel and, without a root, propagated exactly to the next. r ṙ is continuous
    across breakpoints (positions and velocities are), so a segment that starts with ṙ ≥ 0
    means the closest approach is at that breakpoint. Units as in ``first_cpa`` (durations in
    1/ω1max, rates in ω1max). Returns ``(T, r_T, status)`` as ``first_cpa`` does.

    ``x0``, ``y0``: vehicle 2's initial position in vehicle 1's body frame (x right, y ahead),
    in R1. ``theta0``: the initial relative heading θ0, rad. ``nu``: the speed ratio
    ν = V2/V1 (constant over the segments). ``durations``, ``rates1``, ``rates2``: arrays of
    one length, the segments' durations (1/ω1max) and both vehicles' turn rates (ω1max) over
    them. NOT_CONVERGING is returned only when the first segment already opens (ṙ(0) ≥ 0,
    condition (3) fails); NO_ROOT, with T the sum of the durations and r_T the range there,
    when no segment holds a closest approach.
    """
    x, y, th = x0, y0, theta0
    t0 = 0.0
    for k in range(durations.shape[0]):
        T, r, code = first_cpa(x, y, th, rates1[k], rates2[k], nu, durations[k])
        if code == OK:
            return t0 + T, r, OK
        if code == NOT_CONVERGING:
            if k == 0:
                return 0.0, r, NOT_CONVERGING
            return t0, r, OK
        x, y, th = propagate(x, y, th, rates1[k], rates2[k], nu, durations[k])
        t0 += durations[k]
    return t0, math.hypot(x, y), NO_ROOT


@njit(cache=True)
def peak_opening_rate(x0, y0, theta0, s1, s2, nu, T):
    """How firmly the range opens after the closest approach at T: the largest ṙ it reaches
    before closing again, estimated from the Taylor expansion of g = r ṙ at T (g ≈ 0):
    g(T + τ) ≈ g'τ + g''τ²/2 peaks at g'²/(2|g''|) when g'' < 0, so ṙ peaks near that over r_T.
    ``math.inf`` when g'' ≥ 0 (the opening only steepens). A tiny value marks a *fragile*
    maneuver: the first ṙ = 0 is a near-tangency, and a perturbation of the state as small as
    that rate removes it, the closest approach then jumping to a later, different one.

    ``x0``, ``y0`` (R1), ``theta0`` (rad): the state at t = 0; ``s1``, ``s2``: the constant
    rates flown at T (ω1max); ``nu``: ν = V2/V1; ``T``: the closest approach (1/ω1max). Returns
    the peak opening rate in units of V1.
    """
    x, y, th = propagate(x0, y0, theta0, s1, s2, nu, T)
    d = complex(y, x)  # body frame of vehicle 1 at T, which heads along +1
    e2 = nu * complex(math.cos(th), math.sin(th))
    v = e2 - 1.0
    a = complex(0.0, s2) * e2 - complex(0.0, s1)
    j = -(s2 * s2) * e2 + s1 * s1
    gp = v.real * v.real + v.imag * v.imag + d.real * a.real + d.imag * a.imag
    gpp = 3.0 * (v.real * a.real + v.imag * a.imag) + d.real * j.real + d.imag * j.imag
    r = abs(d)
    if gpp >= 0.0 or r == 0.0:
        return math.inf
    return gp * gp / (2.0 * -gpp) / r
