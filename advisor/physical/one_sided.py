"""The best one-sided maneuver: only one vehicle can be commanded, its partner flies on.

When the partner does not comply (or may not be commanded) the compliant vehicle alone has to
make the miss. It is tried at each sense (+1 right, -1 left, 0 straight), flying its roll-in
(``roll_in.profile``) from its current turn rate to that sense times its maximum turn rate,
while the partner holds a constant turn rate (its observed motion: by default its current
turn, 0 for straight on). Each sense's first closest approach comes from the certified
piecewise kernel (``closest_approach.first_cpa_piecewise``) in the paper's units, which is
exact at any speed ratio ν and any turn-rate ratio, so nothing is refused for the speed ratio.

The best sense is the paper's rule on the three: the largest miss; misses within ``tie_tol_m``
of it are tied and the shortest time to the closest approach wins; exactly equal times keep
the order straight, right, left (so a pair already diverging, where every sense gives the
current range at time 0, is told to fly straight on).

Statuses as the kernel gives them: a start with ṙ ≥ 0 (``NOT_CONVERGING``, condition (3)
fails) is the closest approach *now* — the current range at time 0 —; ``NO_ROOT`` (no closest
approach within the kernel's horizon) is ``None``, as ``outcomes`` treats it.

Limitation: only the three constant senses are searched. The miss at the first closest
approach is not monotone in the turn rate: against a faster partner a partial turn, and
better still a full turn commanded wings level after a while (``roll_in.switched_profile``),
can clear by tens of metres more than the best sense (``tests/test_one_sided.py``, the
finding test; on random conflicts with ν = V_partner/V_own in 1.25-2, about a quarter).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

from ..errors import InvalidInputError
from ..synthesis import closest_approach
from .encounter import Nondimensional, Track, nondimensional
from .roll_in import RateProfile, merge, profile

#: The senses tried, in the order of ``OneSided.by_sense``: right, left, straight.
SENSES = (1, -1, 0)
#: Among exactly tied misses and times (within ``TIME_TIE_S``) the first of these wins.
PREFERENCE = (0, 1, -1)
#: Times closer than this (s) count as equal in the tie-break.
TIME_TIE_S = 1e-9


@dataclass(frozen=True)
class OneSided:
    """The best maneuver of vehicle ``sysid`` alone, its partner ``partner_sysid`` holding the
    turn rate ``partner_rate`` (rad/s, clockwise positive). ``sense``: +1 right, -1 left,
    0 straight (the roll-in to that sense times its maximum turn rate), ``None`` when no sense
    has a closest approach. ``predicted_miss_m`` (m) and ``predicted_time_s`` (s from the
    tracks' instant to the closest approach) of that sense; ``by_sense``: every sense tried,
    (miss m, time s), ``(None, None)`` where the kernel found no closest approach."""

    sysid: int
    partner_sysid: int
    partner_rate: float
    sense: int | None
    predicted_miss_m: float | None
    predicted_time_s: float | None
    by_sense: Mapping[int, tuple[float | None, float | None]] = field(hash=False)


def one_sided(
    own: Track, partner: Track, partner_rate: float | None = None, *, tie_tol_m: float = 1.0
) -> OneSided:
    """The best one-sided maneuver of ``own`` against ``partner``, which holds ``partner_rate``.

    ``own``: the ``Track`` (m, rad, s) of the vehicle that maneuvers (the compliant one);
    ``partner``: the other's ``Track`` at the same instant. ``partner_rate``: the partner's
    turn rate assumed held (rad/s, positive right), by default ``partner.turn_rate`` (it holds
    its current turn); 0.0 = it flies straight on. ``tie_tol_m``: misses within this of the
    best (m) are tied, the shortest time then wins (module docstring). Returns the
    ``OneSided`` answer. Raises ``InvalidInputError`` when the tracks are not at the same
    instant, a vehicle is slower than ``vehicle_state.MIN_SPEED_MPS``, or ``partner_rate`` is not
    a finite number."""
    rate = partner.turn_rate if partner_rate is None else partner_rate
    if not (isinstance(rate, int | float) and math.isfinite(rate)):
        raise InvalidInputError(f"partner turn rate must be a finite number, got {rate!r}")
    by_sense = _by_sense(own, partner, own.sysid, float(rate))
    sense = _best(by_sense, tie_tol_m)
    miss, time = (None, None) if sense is None else by_sense[sense]
    return OneSided(own.sysid, partner.sysid, float(rate), sense, miss, time, by_sense)


def _by_sense(
    ref: Track, other: Track, mover_sysid: int, partner_rate: float
) -> dict[int, tuple[float | None, float | None]]:
    """(miss m, time s) of every sense in ``SENSES`` for vehicle ``mover_sysid`` (``ref`` or
    ``other``) alone, the other holding ``partner_rate`` (rad/s); the kernel's vehicle 1 is
    ``ref``, whichever of the two maneuvers (the answer does not depend on it)."""
    pair = nondimensional(ref, other)
    mover = ref if mover_sysid == ref.sysid else other
    held = RateProfile((math.inf,), (partner_rate,))
    out: dict[int, tuple[float | None, float | None]] = {}
    for sense in SENSES:
        own = profile(mover.airframe, mover.speed_mps, mover.turn_rate, sense, 0.0)
        p1, p2 = (own, held) if mover is ref else (held, own)
        T, r, status = pair_cpa(pair, p1, p2)
        if status == closest_approach.NO_ROOT:
            out[sense] = (None, None)
        else:  # OK, or NOT_CONVERGING: already opening, the closest approach is now (T = 0)
            out[sense] = (r * pair.length_scale_m, T * pair.time_scale_s)
    return out


def pair_cpa(pair: Nondimensional, p1: RateProfile, p2: RateProfile) -> tuple[float, float, int]:
    """``first_cpa_piecewise`` on the rate profiles of vehicle 1 (``p1``, the reference of
    ``pair``) and vehicle 2 (``p2``), both in s and rad/s from the pair's instant: returns the
    non-dimensional (T in 1/ω1max, r_T in R1, status)."""
    durs, r1, r2 = merge(p1, p2, pair.time_scale_s, pair.rate_scale_rps)
    return closest_approach.first_cpa_piecewise(
        pair.x, pair.y, pair.theta, pair.speed_ratio, durs, r1, r2
    )


def _best(by_sense: Mapping[int, tuple[float | None, float | None]], tie_tol_m: float):
    """The paper's rule on ``by_sense`` (module docstring): the winning sense or ``None``."""
    valid = {s: v for s, v in by_sense.items() if v[0] is not None}
    if not valid:
        return None
    top = max(v[0] for v in valid.values())
    winner = None
    for s in PREFERENCE:
        if s not in valid or valid[s][0] < top - tie_tol_m:
            continue
        if winner is None or valid[s][1] < valid[winner][1] - TIME_TIE_S:
            winner = s
    return winner
