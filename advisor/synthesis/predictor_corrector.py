r"""Adaptive predictor-corrector continuation that stays on one branch of roots.

``follow_all`` steps a Newton corrector along a one-parameter family of solutions (the
continuation parameter is log ω or log r_T in ``continuation``), with a linear predictor and a
step that halves on failure and grows after success. A step counts as a success only when the
corrector stays on the branch being followed: no component jumps by more than ``MAX_JUMP`` of
its size, and the orientation (a Jacobian determinant, ``loci.*_orientation``) keeps its sign;
for small θ0 a neighbouring root of the same equations lies a fraction of a percent away, and
only the sign test tells them apart. ``follow`` is the one-stop case.

The module is unit-agnostic: parameters and states are what the corrector takes; in this
package they are logarithms of ω (dimensionless) or r_T (R1), and maneuver times in 1/ω1max
and misses in R1.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

from ..errors import ContinuationError

#: Continuation steps may change a component by at most this fraction of its size (or of
#: JUMP_FLOOR for components near zero).
MAX_JUMP = 0.2
JUMP_FLOOR = 1e-12


def follow(
    solve_at: Callable[[float, Any], Any | None],
    start: float,
    stop: float,
    state: Any,
    max_step: float,
    what: str,
    orientation: Callable[[float, Any], float] | None = None,
) -> Any:
    """Follow ``solve_at(param, guess)`` from ``start`` to ``stop`` with adaptive steps.

    ``follow_all`` with the single stop ``stop`` (the branch tests are described there).

    Parameters
    ----------
    solve_at : callable
        Corrector: ``solve_at(param, guess)`` returns the solution at ``param`` (a float or a
        tuple of floats, like ``state``) or None when it does not converge.
    start : float
        Continuation parameter at the known solution: log ω (ω dimensionless) or log r_T
        (r_T in R1); the error message shows its exponential.
    stop : float
        Parameter at which the solution is wanted, in the same units as ``start``.
    state : float or tuple of float
        The solution at ``start``: maneuver times in 1/ω1max and, for the triple point, the
        miss in R1.
    max_step : float
        Largest step in the parameter (in log ω or log r_T, dimensionless).
    what : str
        What is being followed, for the error message.
    orientation : callable, optional
        ``orientation(param, solution)``: a quantity whose sign identifies the branch, e.g. a
        Jacobian determinant from ``loci.*_orientation``; None for no branch test.

    Returns
    -------
    float or tuple of float
        The solution at ``stop``.

    Raises
    ------
    ContinuationError
        When the step shrinks below 1e-9 of the interval without progress.
    """
    return follow_all(solve_at, start, [stop], state, max_step, what, orientation)[0]


def follow_all(
    solve_at: Callable[[float, Any], Any | None],
    start: float,
    stops: Sequence[float],
    state: Any,
    max_step: float,
    what: str,
    orientation: Callable[[float, Any], float] | None = None,
) -> list[Any]:
    """Follow ``solve_at(param, guess)`` from ``start`` through ``stops`` with adaptive steps.

    One continuation through all the stops (ordered away from ``start``): the step size and the
    predictor carry over from one stop to the next, a stop only shortens the step that reaches
    it, so the branch followed does not depend on how many stops are asked for. Linear
    predictor from the last two solutions. A step is accepted only when Newton converges on
    the branch being followed: no component changed by more than ``MAX_JUMP`` of its size,
    the corrector stayed within ``MAX_JUMP`` of the predictor, and ``orientation`` (the
    Jacobian determinant of the equations, ``loci.*_orientation``) kept the sign it has at
    ``start``. A sign change means Newton converged to a neighbouring root, another
    intersection of the loci (from which, for small θ0, the RL path violates (3)) only a
    fraction of a percent away, which the size checks cannot see. Otherwise the step halves;
    after a success it grows again.

    Parameters
    ----------
    solve_at : callable
        Corrector: ``solve_at(param, guess)`` returns the solution at ``param`` (a float or a
        tuple of floats, like ``state``) or None when it does not converge.
    start : float
        Continuation parameter at the known solution: log ω (ω dimensionless) or log r_T
        (r_T in R1); the error message shows its exponential, ω or r_T.
    stops : sequence of float
        Parameters at which the solution is wanted, monotone away from ``start``.
    state : float or tuple of float
        The solution at ``start``: maneuver times in 1/ω1max and, for the triple point, the
        miss in R1.
    max_step : float
        Largest step in the parameter (in log ω or log r_T, dimensionless).
    what : str
        What is being followed, for the error message.
    orientation : callable, optional
        ``orientation(param, solution)``: a quantity whose sign identifies the branch.

    Returns
    -------
    list
        The solutions at ``stops``.

    Raises
    ------
    ContinuationError
        When the step shrinks below 1e-9 of the interval without progress.
    """
    p, x = start, state
    prev: tuple[float, Any] | None = None
    span = max(1.0, max((abs(s - start) for s in stops), default=0.0))
    o0 = 0.0 if orientation is None else orientation(start, state)
    sign0 = 0.0 if o0 == 0.0 else math.copysign(1.0, o0)  # 0: no branch test (a fold)
    h = max_step
    out = []
    for stop in stops:
        direction = math.copysign(1.0, stop - p)
        while p != stop:
            nxt = stop if abs(stop - p) <= h else p + direction * h
            guess = x
            if prev is not None and p != prev[0]:
                k = (nxt - p) / (p - prev[0])
                guess = _extrapolate(prev[1], x, k)
            sol = solve_at(nxt, guess)
            if sol is None and guess is not x:
                sol = solve_at(nxt, x)
            if sol is not None and not _on_branch(x, guess, sol, nxt, orientation, sign0):
                sol = None
            if sol is None:
                h = 0.5 * abs(nxt - p)
                if h < 1e-9 * span:
                    raise ContinuationError(
                        f"{what}: continuation stalled at {math.exp(p):.6g} on its way to "
                        f"{math.exp(stop):.6g}"
                    )
                continue
            # a step cut short by the stop does not set the size of the next one
            full = abs(nxt - p) >= h
            prev, p, x = (p, x), nxt, sol
            if full:
                h = min(max_step, h * 1.5)
        out.append(x)
    return out


def _on_branch(x, guess, sol, param, orientation, sign0) -> bool:
    """The step's solution ``sol`` is a smooth continuation of ``x`` (see ``follow_all``)."""
    if _jump(x, sol) > MAX_JUMP or _jump(guess, sol) > MAX_JUMP:
        return False
    if orientation is None or sign0 == 0.0:
        return True
    return orientation(param, sol) * sign0 > 0.0


def _jump(a, b) -> float:
    """Largest relative change between two continuation states (floats or tuples of them)."""
    pairs = zip(a, b, strict=True) if isinstance(b, tuple) else [(a, b)]
    return max(abs(bi - ai) / max(abs(ai), JUMP_FLOOR) for ai, bi in pairs)


def _extrapolate(a, b, k: float):
    """Linear predictor b + k (b - a), componentwise for tuples."""
    if isinstance(b, tuple):
        return tuple(bi + k * (bi - ai) for ai, bi in zip(a, b, strict=True))
    return b + k * (b - a)
