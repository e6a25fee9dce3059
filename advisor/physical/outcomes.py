"""What each of the four strategies would give if commanded at one instant, in metres and seconds.

The *ideal* outcome is the paper's: both vehicles at their maximum turn rate at once (constant
rates, with the speed ratio ν). The *predicted* outcome flies each airframe's roll-in
(``roll_in``) as piecewise-constant rates. Both come from the closest-approach kernel
(``advisor.synthesis.closest_approach``) in the paper's units and are scaled back here.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import InvalidInputError
from ..synthesis import closest_approach
from ..synthesis.optimal import SPEED_RATIO_MAX, SPEED_RATIO_MESSAGE, SPEED_RATIO_MIN, T_MAX
from ..synthesis.strategies import STRATEGIES, Strategy
from .encounter import Nondimensional, Track, nondimensional
from .roll_in import merge, profile

EQUAL_SPEED_NOTE = (
    "the paper's dispersal curves assume equal speeds; with speed ratio {nu:.3g} the strategies "
    "are evaluated directly (their predicted miss is exact, but nearly parallel, slowly closing "
    "pairs can do better with gentler turns)"
)


@dataclass(frozen=True)
class Outcome:
    """What one strategy would give if commanded now: misses in metres, times in seconds
    from the moment the command takes effect (now + latency). ``None`` where the kernel found
    no closest approach (the strategy is not admissible)."""

    strategy: Strategy
    predicted_miss_m: float | None
    predicted_time_s: float | None
    ideal_miss_m: float | None
    ideal_time_s: float | None

    @property
    def admissible(self) -> bool:
        """True when the predicted (roll-in) closest approach exists."""
        return self.predicted_miss_m is not None


def outcomes(
    ref: Track, other: Track, *, check_speed_ratio: bool = True
) -> tuple[Nondimensional, dict[Strategy, Outcome]]:
    """Ideal and predicted (roll-in) outcome of every strategy, from the tracks' common time.

    ``ref`` is the paper's vehicle 1 and ``other`` vehicle 2, both ``Track`` (m, rad, s) at
    the same instant; the ideal outcome is ``first_cpa`` at the constant rates (σ1, ω σ2) of
    the equations of motion (1) with the terminal conditions (2)-(3), the predicted one
    ``first_cpa_piecewise`` on both roll-in profiles (from the current turn rates, no delay).
    Returns the pair in the paper's units and, by strategy, its ``Outcome`` (misses in m,
    times in s from that instant). Raises ``InvalidInputError`` outside the supported speed
    ratios (``SPEED_RATIO_MIN`` .. ``SPEED_RATIO_MAX``) or when the tracks are not at the same
    instant. ``check_speed_ratio``: False skips the speed-ratio refusal — the kernel is exact
    at any ν, only the optimality of the best constant strategy is not established outside the
    range; for flying a strategy already committed (``committed``), never for choosing one."""
    pair = nondimensional(ref, other)
    if check_speed_ratio and not speed_ratio_supported(pair.speed_ratio):
        raise InvalidInputError(SPEED_RATIO_MESSAGE.format(nu=pair.speed_ratio))
    length, time = pair.length_scale_m, pair.time_scale_s
    by_strategy: dict[Strategy, Outcome] = {}
    for s in STRATEGIES:
        Ti, ri, status_i = closest_approach.first_cpa(
            pair.x,
            pair.y,
            pair.theta,
            float(s.sigma1),
            pair.omega * s.sigma2,
            pair.speed_ratio,
            T_MAX,
        )
        p1 = profile(ref.airframe, ref.speed_mps, ref.turn_rate, s.sigma1, 0.0)
        p2 = profile(other.airframe, other.speed_mps, other.turn_rate, s.sigma2, 0.0)
        durs, r1, r2 = merge(p1, p2, time, pair.rate_scale_rps)
        Tp, rp, status_p = closest_approach.first_cpa_piecewise(
            pair.x, pair.y, pair.theta, pair.speed_ratio, durs, r1, r2
        )
        ok_p, ok_i = status_p == closest_approach.OK, status_i == closest_approach.OK
        by_strategy[s] = Outcome(
            s,
            rp * length if ok_p else None,
            Tp * time if ok_p else None,
            ri * length if ok_i else None,
            Ti * time if ok_i else None,
        )
    return pair, by_strategy


def speed_ratio_supported(nu: float) -> bool:
    """Whether the speed ratio ``nu`` = V2/V1 (dimensionless) is one for which a strategy may
    be chosen: within [``SPEED_RATIO_MIN``, ``SPEED_RATIO_MAX``]."""
    return SPEED_RATIO_MIN <= nu <= SPEED_RATIO_MAX


def speed_ratio_note(pair: Nondimensional) -> str:
    """The advisory's note for unequal speeds (``EQUAL_SPEED_NOTE``), empty at ν = 1.

    ``pair``: the encounter in the paper's units (``Nondimensional``), of which only the speed
    ratio ν = V2/V1 (dimensionless) is read; within 1e-9 of 1 counts as equal."""
    if abs(pair.speed_ratio - 1.0) < 1e-9:
        return ""
    return EQUAL_SPEED_NOTE.format(nu=pair.speed_ratio)
