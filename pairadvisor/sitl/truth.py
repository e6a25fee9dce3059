"""What the SITL vehicles really did, from their own simulated states (SIMSTATE: the physics,
not the EKF) and attitude, set against what the advisor commanded (its tlog).

Times are host wall-clock seconds (receive times of one process on one machine, so the two
vehicles' samples share a clock); positions are metres in the tangent plane at vehicle 1's
home. The separation is taken at vehicle 1's sample times with vehicle 2's position
interpolated linearly (25 Hz samples: at a closest approach the error this makes is of order
(v·Δt)²/miss, millimetres).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from advisor.physical.geodesy import TangentPlane


def local_track(samples: list[tuple[float, float, float]], origin: TangentPlane) -> np.ndarray:
    """(t, north, east) rows (s, m, m) of (t, lat_deg, lon_deg) ``samples`` in ``origin``."""
    out = np.empty((len(samples), 3))
    for i, (t, lat, lon) in enumerate(samples):
        n, e, _ = origin.to_ned(math.radians(lat), math.radians(lon), 0.0)
        out[i] = (t, n, e)
    return out


@dataclass(frozen=True)
class Closest:
    """The closest approach of two tracks in a time window: ``miss_m`` (m) at ``time_s``
    (host time, s); ``samples`` used."""

    miss_m: float
    time_s: float
    samples: int


def closest(a: np.ndarray, b: np.ndarray, t0: float = -math.inf, t1: float = math.inf):
    """The closest approach of tracks ``a`` and ``b`` ((t, n, e) rows) within [t0, t1] s,
    or None when they share no sample time there.

    :param a: the first track (its times are the evaluation times).
    :param b: the second track (interpolated at ``a``'s times).
    :param t0: window start, s.
    :param t1: window end, s.
    """
    if len(a) < 2 or len(b) < 2:
        return None
    lo, hi = max(t0, b[0, 0]), min(t1, b[-1, 0])
    sel = (a[:, 0] >= lo) & (a[:, 0] <= hi)
    if not sel.any():
        return None
    t = a[sel, 0]
    dn = a[sel, 1] - np.interp(t, b[:, 0], b[:, 1])
    de = a[sel, 2] - np.interp(t, b[:, 0], b[:, 2])
    d = np.hypot(dn, de)
    i = int(np.argmin(d))
    return Closest(float(d[i]), float(t[i]), int(sel.sum()))


@dataclass(frozen=True)
class RollTracking:
    """How a fixed wing flew its first engagement's bank (degrees, s from its first command).

    ``commanded_deg`` the first command; ``t10_s``/``t90_s`` to 10 % / 90 % of it (None when
    never reached); ``peak_deg`` the largest roll the same way before the commands end;
    ``overshoot_deg`` beyond the command; ``rms_error_deg`` from 1.5 s after the first command
    to the last one (None when shorter); ``commands`` sent to it."""

    commanded_deg: float
    t10_s: float | None
    t90_s: float | None
    peak_deg: float
    overshoot_deg: float
    rms_error_deg: float | None
    commands: int

    def to_dict(self) -> dict:
        """JSON-ready fields."""
        return dict(self.__dict__)


def first_block(commands: list[tuple[float, float]], gap_s: float = 1.0):
    """The first engagement's commands: ``commands`` (host s, value) up to the first pause
    longer than ``gap_s`` (s) — a later engagement is another maneuver, and the autopilot
    flies its own mission in between."""
    for i in range(1, len(commands)):
        if commands[i][0] - commands[i - 1][0] > gap_s:
            return commands[:i]
    return commands


def roll_tracking(commands: list[tuple[float, float]], roll: list[tuple[float, float]]):
    """Roll tracking of one fixed wing, or None without commands or attitude.

    :param commands: (host time s, commanded bank rad) the advisor sent, in order.
    :param roll: (host time s, roll rad) the vehicle reported.
    """
    if not commands or len(roll) < 2:
        return None
    commands = first_block(commands)
    t_cmd0, c0 = commands[0]
    t_last = commands[-1][0]
    r = np.array(roll)
    after = r[(r[:, 0] >= t_cmd0) & (r[:, 0] <= t_last + 0.5)]
    if len(after) == 0:
        return None
    sign = 1.0 if c0 >= 0 else -1.0
    along = sign * after[:, 1]

    def reach(frac: float) -> float | None:
        hit = np.nonzero(along >= frac * abs(c0))[0]
        return None if len(hit) == 0 else float(after[hit[0], 0] - t_cmd0)

    ct = np.array(commands)
    steady = r[(r[:, 0] >= t_cmd0 + 1.5) & (r[:, 0] <= t_last)]
    rms = None
    if len(steady):
        # the command in force at each sample: the latest one sent before it
        k = np.searchsorted(ct[:, 0], steady[:, 0], side="right") - 1
        err = steady[:, 1] - ct[k, 1]
        rms = math.degrees(float(np.sqrt(np.mean(err**2))))
    peak = math.degrees(float(along.max()))
    return RollTracking(
        commanded_deg=math.degrees(c0),
        t10_s=reach(0.1),
        t90_s=reach(0.9),
        peak_deg=sign * peak,
        overshoot_deg=max(0.0, peak - math.degrees(abs(c0))),
        rms_error_deg=rms,
        commands=len(commands),
    )


def course_rate(velocity: list[tuple[float, float, float]], t0: float, t1: float):
    """Mean rate of change of the ground course (rad/s) over [t0, t1] from (t, vn, ve)
    samples, or None with fewer than two samples there.

    :param velocity: the vehicle's (host time s, vn, ve m/s).
    :param t0: window start, s.
    :param t1: window end, s.
    """
    v = np.array([x for x in velocity if t0 <= x[0] <= t1])
    if len(v) < 2:
        return None
    course = np.unwrap(np.arctan2(v[:, 2], v[:, 1]))
    return float((course[-1] - course[0]) / (v[-1, 0] - v[0, 0]))
