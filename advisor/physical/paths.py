"""Predicted paths in the tangent plane: where each vehicle goes under a strategy, with its
airframe's roll-in, from the moment a command takes effect. Arrays for a plotting or logging
layer; nothing here draws.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ..synthesis.kinematics import advance
from ..synthesis.strategies import Strategy
from .encounter import Track
from .outcomes import StraightPlan
from .roll_in import RateProfile, profile, switched_profile


def fly(track: Track, prof: RateProfile, t: NDArray[np.float64]) -> tuple[np.ndarray, np.ndarray]:
    """Where ``track`` is at times ``t`` (seconds from its time) under the rate profile ``prof``.

    Returns (north, east) arrays in metres, shaped like ``t``: exact arcs piece by piece
    (``kinematics.advance``)."""
    t = np.asarray(t, dtype=float)
    position = np.full(t.shape, complex(track.north_m, track.east_m))
    course = np.full(t.shape, track.course)
    start = 0.0
    for dur, w in zip(prof.durations, prof.rates, strict=True):
        position, course = advance(
            position, course, track.speed_mps, w, np.clip(t - start, 0.0, dur)
        )
        start += dur
        if not math.isfinite(start) or start >= t.max():
            break
    return position.real, position.imag


def _profile(
    track: Track, sigma: int, plan: StraightPlan | None, straight_sysid: int | None
) -> RateProfile:
    """``track``'s turn-rate profile under its half ``sigma`` of a strategy: straight when it is
    ``straight_sysid``, turning then straight when ``plan`` is its switch, else the turn."""
    if track.sysid == straight_sysid:
        sigma = 0
    elif plan is not None and plan.sysid == track.sysid:
        return switched_profile(
            track.airframe, track.speed_mps, track.turn_rate, sigma, plan.command_in_s
        )
    return profile(track.airframe, track.speed_mps, track.turn_rate, sigma, 0.0)


def strategy_paths(
    ref: Track,
    other: Track,
    strategy: Strategy,
    duration_s: float,
    samples: int = 60,
    plan: StraightPlan | None = None,
    straight_sysid: int | None = None,
) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """Both vehicles' predicted paths under ``strategy``, with roll-in, from the tracks' time.

    ``ref`` and ``other``: the two vehicles' ``Track`` (m, rad, s); ``ref`` flies the
    strategy's σ1 and ``other`` its σ2, each commanded at once (no delay) from its current turn
    rate with its airframe's roll-in (``roll_in.profile``). ``plan``: the strategy's switch
    to straight flight (``outcomes.StraightPlan``; its vehicle rolls out at its time),
    ``straight_sysid``: a vehicle already sent straight. ``duration_s``: seconds to cover,
    in ``samples`` equal steps (``samples`` points from 0 to ``duration_s`` inclusive; a
    negative duration counts as 0). Returns, by system id, (north, east) arrays in metres."""
    t = np.linspace(0.0, max(duration_s, 0.0), samples)
    paths = {}
    for track, sigma in ((ref, strategy.sigma1), (other, strategy.sigma2)):
        paths[track.sysid] = fly(track, _profile(track, sigma, plan, straight_sysid), t)
    return paths


def switch_position(ref: Track, other: Track, strategy: Strategy, plan: StraightPlan):
    """Where the switching vehicle of ``plan`` is when its straight-flight command is given
    (``plan.command_in_s`` s from the tracks' time, turning until then): (north, east) m.
    ``ref``, ``other``: the tracks (``ref`` flies σ1 of ``strategy``, ``other`` σ2)."""
    track, sigma = (ref, strategy.sigma1) if plan.sysid == ref.sysid else (other, strategy.sigma2)
    prof = profile(track.airframe, track.speed_mps, track.turn_rate, sigma, 0.0)
    n, e = fly(track, prof, np.array([plan.command_in_s]))
    return float(n[0]), float(e[0])
