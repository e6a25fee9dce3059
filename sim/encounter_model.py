"""The encounter model of ``pairadvisor eval``: what ``random_SEED`` is, drawn from seed SEED.

Geometry (``draw``; numpy's ``default_rng(SEED)``, in this order, so that every seed keeps
the encounter it has always named):

- airframe pair: uniform over the five pairs of ``PAIRS`` (of the packaged airframe file:
  trainer and surveyor fixed wings, the quad multirotor), vehicle 1 first;
- speeds: vehicle 1 uniform in [15.5, 19] m/s; vehicle 2 that times a factor uniform in
  [0.5, 1.5], clipped to [8, 28] m/s (mixed pairs, speed ratio inside the supported
  [0.25, 4]);
- crossing angle (vehicle 2's course minus vehicle 1's): uniform in [60°, 300°] (no
  overtaking from behind: those take longer than a run);
- meeting time: uniform in [35, 50] s after the start (vehicle 1 reaches the meeting point
  then);
- miss offset: uniform in [-40, 40] m: where vehicle 2 passes, east of vehicle 1's position at
  the meeting time, flying straight (so the unequipped horizontal CPA is at most 40 m, below
  the required 50 m: every encounter is a conflict);
- altitude offset: 0 for ``random_SEED`` (co-altitude, the paper's planar model and the
  vertical worst case: every unequipped CPA closer than ``NMAC_M`` is an NMAC). For
  ``random3d_SEED`` (``eval --altitude-offsets``), the same encounter with vehicle 2
  ``draw_altitude_offset(SEED)`` above vehicle 1 (a third generator, ``default_rng([SEED,
  2])``, so the rest is untouched): uniform in [-60, 60] m, twice the alerting file's
  vertical separation (30 m) either way, so about half the pairs are vertically separated by
  the logic's own rule (no conflict: a nuisance alert if it alerts) and 1 in 12 is within the
  5 m of an NMAC. Both fly level: the offset holds all the run.

Vehicle 1 starts at the home point flying north; vehicle 2 where, flying straight, it meets
the offset point at the meeting time. Both fly 90 s in AUTO on a straight mission leg.

Faults (``draw_faults``, only with ``eval --model-faults``; a second generator,
``default_rng([SEED, 1])``, so the geometry is untouched): telemetry faults on both vehicles
with probability 1/2 — loss uniform in [0, 0.2] per datagram, latency uniform in [0, 0.3] s,
GPS noise σ uniform in [0, 2] m; and vehicle 2's non-compliance (``sim.faults``): complies
with probability 0.85, else ``2.no_turn`` (0.07), ``2.wrong_way`` (0.04) or
``2.refuse_guided`` (0.04). The faults string is ``sim.faults`` syntax: ``pairadvisor demo
--scenario random_SEED --faults "…" --seed SEED`` replays the encounter.

The unequipped encounter (``straight_cpa``): both vehicles flying their initial straight
lines, in closed form (constant velocities): the horizontal closest approach within the
run, and when.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: The airframe pairs drawn (names of the packaged airframe file), vehicle 1's first.
PAIRS: tuple[tuple[str, str], ...] = (
    ("trainer", "surveyor"),
    ("trainer", "trainer"),
    ("surveyor", "surveyor"),
    ("trainer", "quad"),
    ("surveyor", "quad"),
)
#: Vehicle 2's non-compliance and its probability (the rest complies).
NONCOMPLIANCE: tuple[tuple[str, float], ...] = (
    ("2.no_turn", 0.07),
    ("2.wrong_way", 0.04),
    ("2.refuse_guided", 0.04),
)


@dataclass(frozen=True)
class Draw:
    """One encounter's geometry: the airframes ``a`` and ``b`` (vehicles 1 and 2), speeds
    ``va`` and ``vb`` (m/s), ``crossing_deg`` (vehicle 2's course minus vehicle 1's, degrees),
    ``t_meet`` (s), ``miss_m`` (the signed offset at the meeting time, m) and ``alt_offset_m``
    (vehicle 2 above vehicle 1, m)."""

    a: str
    b: str
    va: float
    vb: float
    crossing_deg: float
    t_meet: float
    miss_m: float
    alt_offset_m: float = 0.0


def draw(seed: int) -> Draw:
    """The geometry of ``random_SEED`` (the module docstring's distributions).

    :param seed: the encounter's seed.
    """
    rng = np.random.default_rng(seed)
    a, b = PAIRS[int(rng.integers(len(PAIRS)))]
    va = float(rng.uniform(15.5, 19.0))
    vb = float(np.clip(va * rng.uniform(0.5, 1.5), 8.0, 28.0))
    angle = float(rng.uniform(60.0, 300.0))
    t_meet = float(rng.uniform(35.0, 50.0))
    miss = float(rng.uniform(-40.0, 40.0))
    return Draw(a, b, va, vb, angle, t_meet, miss)


#: The altitude offsets of ``random3d_SEED`` are uniform in ± this (m).
ALT_OFFSET_MAX_M = 60.0


def draw_altitude_offset(seed: int) -> float:
    """Vehicle 2's height above vehicle 1 in ``random3d_SEED`` (m; the module docstring).

    :param seed: the encounter's seed.
    """
    return float(np.random.default_rng([seed, 2]).uniform(-ALT_OFFSET_MAX_M, ALT_OFFSET_MAX_M))


def draw_faults(seed: int) -> str | None:
    """The faults of encounter ``seed`` (``sim.faults`` syntax), or None: none drawn.

    :param seed: the encounter's seed.
    """
    rng = np.random.default_rng([seed, 1])
    parts = []
    if rng.uniform() < 0.5:
        loss, latency, gps = rng.uniform(0, 0.2), rng.uniform(0, 0.3), rng.uniform(0, 2.0)
        parts.append(f"loss={loss:.3f},latency={latency:.3f},gps={gps:.2f}")
    u, acc = rng.uniform(), 0.0
    for key, p in NONCOMPLIANCE:
        acc += p
        if u < acc:
            parts.append(key)
            break
    return ",".join(parts) or None


def combine_faults(*faults: str | None) -> str | None:
    """Fault strings joined (``sim.faults`` syntax; a key given twice: the last wins).

    :param faults: strings or None.
    """
    parts = [f for f in faults if f]
    return ",".join(parts) or None


def straight_cpa(starts, duration_s: float) -> tuple[float, float]:
    """The unequipped encounter: the horizontal closest approach (m) of the first two
    ``starts`` (``sim.scenarios.Start``) flying their initial courses and speeds straight,
    within ``duration_s`` (s) from the start, and when (s); closed form.

    :param starts: the scenario's starts (the first two are the pair).
    :param duration_s: the run's length, s.
    """
    s1, s2 = starts[0], starts[1]
    c1, c2 = math.radians(s1.course_deg), math.radians(s2.course_deg)
    dn, de = s2.north_m - s1.north_m, s2.east_m - s1.east_m
    vn = s2.speed_mps * math.cos(c2) - s1.speed_mps * math.cos(c1)
    ve = s2.speed_mps * math.sin(c2) - s1.speed_mps * math.sin(c1)
    v2 = vn * vn + ve * ve
    t = 0.0 if v2 == 0.0 else min(max(-(dn * vn + de * ve) / v2, 0.0), duration_s)
    return math.hypot(dn + vn * t, de + ve * t), t
