"""The safety figures: NMAC and the risk ratio, with its confidence interval.

NMAC (near mid-air collision) here: the two vehicles closer than ``NMAC_M`` horizontally and
``NMAC_VERT_M`` vertically at some instant of the run. Manned aviation's NMAC (150 m / 30 m,
500 ft / 100 ft: EUROCONTROL, the FAA's 1969 study group) is sized for airliners; these are
small aircraft of wingspans up to ~3 m, and ``NMAC_M`` = 15 m (about 50 ft, three times the
advisor's collision range, ``advisor.physical.vehicle_state.COLLISION_RANGE_M``) is of the order
proposed for small UAS (MIT Lincoln Laboratory's "sNMAC" analog studies). The encounter
model flies co-altitude pairs, so the vertical test always holds (kept in the definition for
a model with altitude offsets). The horizontal separation is the simulator's truth (its
dynamics, not telemetry).

Risk ratio: P(NMAC with the logic) / P(NMAC unequipped), over the same encounters; the
unequipped miss is the straight-flight CPA of the same initial states (closed form,
``sim.encounter_model.straight_cpa``).

Its 95 % interval: a seeded nonparametric bootstrap over encounters, paired (each resample
keeps an encounter's two outcomes together). Each encounter falls into one of four cells
(NMAC with the logic or not × unequipped or not); resampling n encounters with replacement
is drawing the four cell counts from a multinomial with the observed proportions, so
``BOOTSTRAP`` resamples cost nothing at n = 10⁵. Percentile interval (2.5 %, 97.5 %).
With no NMAC under the logic the ratio is 0 and every resample says 0: then the upper bound
is the exact one-sided 97.5 % Clopper-Pearson bound on P(NMAC with the logic),
1 - 0.025^(1/n), over the observed P(NMAC unequipped). No unequipped NMAC: no ratio (None).
"""

from __future__ import annotations

import numpy as np

#: Horizontal and vertical NMAC distances, m.
NMAC_M = 15.0
NMAC_VERT_M = 5.0
#: Bootstrap resamples, and the generator's seed (the interval repeats).
BOOTSTRAP = 10_000
BOOTSTRAP_SEED = 20_140


def risk_ratio(nmac: list[bool], nmac_unequipped: list[bool]) -> tuple[float | None, list]:
    """The risk ratio and its 95 % interval ``[low, high]`` (the module docstring).

    :param nmac: per encounter, an NMAC with the logic.
    :param nmac_unequipped: per encounter, an NMAC flying straight (the same encounters).
    :returns: (ratio or None, [low, high] or [None, None]).
    """
    a = np.asarray(nmac, dtype=bool)
    b = np.asarray(nmac_unequipped, dtype=bool)
    n = a.size
    if n == 0 or not b.any():
        return None, [None, None]
    ratio = float(a.sum() / b.sum())
    if not a.any():
        upper = (1.0 - 0.025 ** (1.0 / n)) / (b.sum() / n)
        return 0.0, [0.0, float(upper)]
    cells = np.array([(a & b).sum(), (a & ~b).sum(), (~a & b).sum(), (~a & ~b).sum()]) / n
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    k = rng.multinomial(n, cells, size=BOOTSTRAP)
    num, den = k[:, 0] + k[:, 1], k[:, 0] + k[:, 2]
    r = np.where(den > 0, num / np.maximum(den, 1), np.inf)
    low, high = np.percentile(r, [2.5, 97.5])
    return ratio, [float(low), float(high)]
