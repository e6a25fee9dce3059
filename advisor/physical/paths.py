"""Predicted paths in the tangent plane: where each vehicle goes under a strategy, with its
airframe's roll-in, from the moment a command takes effect. Arrays for a plotting or logging
layer; nothing here draws.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ..synthesis.strategies import Strategy
from .encounter import Track
from .roll_in import RateProfile, profile


def fly(track: Track, prof: RateProfile, t: NDArray[np.float64]) -> tuple[np.ndarray, np.ndarray]:
    """(north, east) of ``track`` at times ``t`` (seconds from its time) under ``prof``:
    exact arcs piece by piece."""
    t = np.asarray(t, dtype=float)
    n = np.full(t.shape, track.north_m)
    e = np.full(t.shape, track.east_m)
    course = np.full(t.shape, track.course)
    start = 0.0
    for dur, w in zip(prof.durations, prof.rates, strict=True):
        dt = np.clip(t - start, 0.0, dur)
        h = 0.5 * w * dt
        chord = track.speed_mps * dt * np.sinc(h / np.pi)
        n = n + chord * np.cos(course + h)
        e = e + chord * np.sin(course + h)
        course = course + w * dt
        start += dur
        if not math.isfinite(start) or start >= t.max():
            break
    return n, e


def strategy_paths(
    ref: Track, other: Track, strategy: Strategy, duration_s: float, samples: int = 60
) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """Both vehicles' predicted (north, east) under ``strategy`` for ``duration_s`` seconds."""
    t = np.linspace(0.0, max(duration_s, 0.0), samples)
    out = {}
    for track, sigma in ((ref, strategy.sigma1), (other, strategy.sigma2)):
        prof = profile(track.airframe, track.speed_mps, track.turn_rate, sigma, 0.0)
        out[track.sysid] = fly(track, prof, t)
    return out
