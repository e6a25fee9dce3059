"""Closed-form relative motion of two vehicles flying constant-rate turns.

Frames and signs follow ``docs/conventions.md``. Vehicle 1 sits at the origin of its own body
frame heading along +y, +x to its right. Positions in that frame are handled as the complex
number ``q = y + i x = r e^{iφ}``: a heading ψ clockwise from +y is then ``e^{iψ}`` and a right
turn multiplies by ``e^{+i rate t}``. In these terms the paper's forward equations (9) (with
τ = T - t) read

    dq/dt = ν e^{iθ} - 1 - i σ1 q,        dθ/dt = -σ1 + ω σ2,

with ν the speed ratio V2/V1 (ν = 1 in the paper). With constant rates both vehicles fly
circular arcs, so, in the inertial frame that coincides with vehicle 1's body frame at t = 0,

    d(t) = q0 + ν e^{iθ0} A(ω σ2, t) - A(σ1, t),      A(s, t) = (e^{ist} - 1)/(is),

and the body-frame position is q(t) = d(t) e^{-iσ1 t}. No ODE stepping is involved anywhere.
Rates are non-dimensional (units of ω1max) and may be zero (straight flight).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


def arc(rate: ArrayLike, t: ArrayLike) -> NDArray[np.complex128]:
    """Displacement along a unit-speed arc, A(s, t) = (e^{i s t} - 1)/(i s), exact at s = 0.

    The closed form of every constant-rate path in (9): A(s, t) is where a unit-speed vehicle
    turning at rate s ends after time t, relative to its start, in the frame of its initial
    heading (as y + i x).

    Parameters
    ----------
    rate : array_like
        Turn rate s, in units of ω1max (+ right, - left, 0 straight).
    t : array_like
        Time, in 1/ω1max; broadcast against ``rate``.

    Returns
    -------
    ndarray of complex
        A(s, t), in R1 (units of V1/ω1max).
    """
    s = np.asarray(rate, dtype=float)
    t = np.asarray(t, dtype=float)
    half = 0.5 * s * t
    # (e^{2ih} - 1)/(i s) = e^{ih} 2 sin(h)/s = e^{ih} t sin(h)/h, and e^{ih} t at h = 0. The
    # quotient sin(h)/h directly (not np.sinc(h/π)) is exact in relative terms near h = kπ and
    # costs fewer numpy calls, which matters to the scalar Newton steps of ``loci``.
    ratio = np.divide(np.sin(half), half, out=np.ones(half.shape), where=half != 0.0)
    return np.exp(1j * half) * (t * ratio)


def relative_position_inertial(
    x0: ArrayLike,
    y0: ArrayLike,
    theta0: ArrayLike,
    rate1: ArrayLike,
    rate2: ArrayLike,
    t: ArrayLike,
    speed_ratio: ArrayLike = 1.0,
) -> NDArray[np.complex128]:
    """Relative position ``d(t) = y + i x`` in the inertial frame of vehicle 1 at t = 0.

    d(t) = q0 + ν e^{iθ0} A(rate2, t) - A(rate1, t), the closed-form solution of (9) under
    constant rates (module docstring).

    Parameters
    ----------
    x0, y0 : array_like
        Vehicle 2's initial position in vehicle 1's body frame, in R1 = V1/ω1max.
    theta0 : array_like
        Initial relative heading θ0, rad (clockwise).
    rate1, rate2 : array_like
        Constant turn rates of vehicles 1 and 2, in units of ω1max (σ1 and ω σ2 for a strategy).
    t : array_like
        Time, in 1/ω1max.
    speed_ratio : array_like
        ν = V2/V1 (1 in the paper).

    Returns
    -------
    ndarray of complex
        d(t), in R1; all arguments broadcast.
    """
    q0 = np.asarray(y0, dtype=float) + 1j * np.asarray(x0, dtype=float)
    nu = np.asarray(speed_ratio, dtype=float)
    return q0 + nu * np.exp(1j * np.asarray(theta0, dtype=float)) * arc(rate2, t) - arc(rate1, t)


def relative_state(
    x0: ArrayLike,
    y0: ArrayLike,
    theta0: ArrayLike,
    rate1: ArrayLike,
    rate2: ArrayLike,
    t: ArrayLike,
    speed_ratio: ArrayLike = 1.0,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Body-frame state (x, y, θ) of the pair at time(s) t under constant turn rates.

    This is the exact solution of the forward equations (conventions; the paper's (9) in
    forward time), θ left unwrapped.

    Parameters
    ----------
    x0, y0, theta0, rate1, rate2, t, speed_ratio : array_like
        As in ``relative_position_inertial`` (R1, rad, ω1max, 1/ω1max, V2/V1).

    Returns
    -------
    (x, y, theta) : tuple of ndarray
        Body-frame position in R1 and relative heading θ(t) = θ0 + (rate2 - rate1) t in rad.
    """
    t = np.asarray(t, dtype=float)
    r1 = np.asarray(rate1, dtype=float)
    d = relative_position_inertial(x0, y0, theta0, rate1, rate2, t, speed_ratio)
    q = d * np.exp(-1j * r1 * t)
    theta = np.asarray(theta0, dtype=float) + (np.asarray(rate2, dtype=float) - r1) * t
    return q.imag, q.real, theta


def range_rate(
    x: ArrayLike, y: ArrayLike, theta: ArrayLike, speed_ratio: ArrayLike = 1.0
) -> FloatArray:
    """ṙ = ν cos(θ - φ) - cos φ (first row of the paper's (1); ν = 1 there).

    Parameters
    ----------
    x, y : array_like
        Vehicle 2's position in vehicle 1's body frame, in R1 (not both zero).
    theta : array_like
        Relative heading θ, rad.
    speed_ratio : array_like
        ν = V2/V1.

    Returns
    -------
    ndarray
        Range rate ṙ, in units of V1 (R1 per 1/ω1max).
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    theta = np.asarray(theta, dtype=float)
    r = np.hypot(x, y)
    nu = np.asarray(speed_ratio, dtype=float)
    # Re(conj(q) (ν e^{iθ} - 1)) / r with q = y + ix
    return (x * (nu * np.sin(theta)) + y * (nu * np.cos(theta) - 1.0)) / r


def start_from_terminal(
    q_terminal: ArrayLike,
    theta0: ArrayLike,
    rate1: ArrayLike,
    rate2: ArrayLike,
    T: ArrayLike,
    speed_ratio: ArrayLike = 1.0,
) -> NDArray[np.complex128]:
    """Initial body-frame position ``q0`` of the arc pair that reaches ``q_terminal`` at time T.

    The backward (retrograde) solution of (9): with the relative heading θ0 at t = 0,

        q0 = e^{i σ1 T} q_T - ν e^{iθ0} A(ω σ2, T) + A(σ1, T).

    The paper's loci (10)-(15) are this map with the terminal conditions (4)-(5) inserted.

    Parameters
    ----------
    q_terminal : array_like
        Terminal position q_T = y_T + i x_T in vehicle 1's body frame at time T, in R1.
    theta0 : array_like
        Initial relative heading θ0, rad.
    rate1, rate2 : array_like
        Constant turn rates, in units of ω1max (σ1 and ω σ2 for a strategy).
    T : array_like
        Maneuver time, in 1/ω1max.
    speed_ratio : array_like
        ν = V2/V1.

    Returns
    -------
    ndarray of complex
        The initial position q0 = y0 + i x0, in R1.
    """
    T = np.asarray(T, dtype=float)
    r1 = np.asarray(rate1, dtype=float)
    nu = np.asarray(speed_ratio, dtype=float)
    return (
        np.exp(1j * r1 * T) * np.asarray(q_terminal, dtype=complex)
        - nu * np.exp(1j * np.asarray(theta0, dtype=float)) * arc(rate2, T)
        + arc(rate1, T)
    )


def advance(
    position: ArrayLike, course: ArrayLike, speed: ArrayLike, rate: ArrayLike, t: ArrayLike
) -> tuple[NDArray[np.complex128], FloatArray]:
    """A vehicle flown for time ``t`` at constant speed and turn rate: (position, course).

    ``position`` is the complex ``north + i east`` (or the body frame's ``y + i x``), ``course``
    clockwise from north (+y), ``rate`` positive to the right; any consistent units (metres,
    seconds, rad/s in the physical layer). Exact arcs, straight at rate 0:

        position + speed e^{i course} A(rate, t),        course + rate t,

    with ``A`` = ``arc``. Arguments broadcast; ``t`` may be an array of times.
    """
    c = np.asarray(course, dtype=float)
    velocity = np.asarray(speed, dtype=float) * np.exp(1j * c)
    moved = np.asarray(position, dtype=complex) + velocity * arc(rate, t)
    return moved, c + np.asarray(rate, dtype=float) * np.asarray(t, dtype=float)
