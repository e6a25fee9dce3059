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
from .roll_in import RateProfile, profile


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


def strategy_paths(
    ref: Track, other: Track, strategy: Strategy, duration_s: float, samples: int = 60
) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """Both vehicles' predicted paths under ``strategy``, with roll-in, from the tracks' time.

    ``ref`` and ``other``: the two vehicles' ``Track`` (m, rad, s); ``ref`` flies the
    strategy's σ1 and ``other`` its σ2, each commanded at once (no delay) from its current turn
    rate with its airframe's roll-in (``roll_in.profile``). ``duration_s``: seconds to cover,
    in ``samples`` equal steps (``samples`` points from 0 to ``duration_s`` inclusive; a
    negative duration counts as 0). Returns, by system id, (north, east) arrays in metres."""
    t = np.linspace(0.0, max(duration_s, 0.0), samples)
    paths = {}
    for track, sigma in ((ref, strategy.sigma1), (other, strategy.sigma2)):
        prof = profile(track.airframe, track.speed_mps, track.turn_rate, sigma, 0.0)
        paths[track.sysid] = fly(track, prof, t)
    return paths
