"""The last-moment search in ``traffic`` (the advisory cycle's largest cost): prints medians.

    .venv/bin/python benchmarks/bench_last_moment.py

Each call is ``last_moment.last_moment`` on one conflict of two default airframes (a head-on
pair of trainers at equal speed, and a trainer / quad pair at ν = 0.59 where the unequal-speed
switch search runs), 1.5 km apart. Baseline in the same process: one ``outcomes`` call on the
same pair (the strategies' outcomes if commanded now, with the partner-does-nothing misses),
so the ratio says how many outcome evaluations one last-moment search costs.

Then ``Advisor.update`` per encounter (CPU seconds of this thread, summed over the encounter's
900 cycles) on the in-process encounters ``random_100`` .. ``random_102`` (issue 14: the
last-moment search is most of it), the median of ``ENCOUNTER_REPEAT`` runs each.

Every repetition is a new pair (the second vehicle's speed differs by a micrometre per second):
the roll-in profiles are remembered (``roll_in.CACHE_SIZE``), and a loop sees new telemetry
each cycle, so each call here starts cold, as a cycle's first does.
"""

from __future__ import annotations

import math
import statistics
import time

from advisor.formats.airframe_file import default_config
from advisor.physical.encounter import Track
from advisor.physical.last_moment import last_moment
from advisor.physical.outcomes import outcomes, warm_up

REPEAT = 41
ENCOUNTER_REPEAT = 3


def _pair(kind2: str, speed2: float) -> tuple[Track, Track, object]:
    cfg = default_config({1: "trainer", 2: kind2})
    a1, a2 = cfg.airframe_of(1), cfg.airframe_of(2)
    one = Track(1, 0.0, 0.0, 0.0, 500.0, 0.0, 17.0, 0.0, 0.0, a1)
    two = Track(2, 0.0, 900.0, 30.0, 500.0, 0.0, speed2, math.pi, 0.0, a2)
    return one, two, cfg.alerting


def _median_ms(fn, kind2: str, speed2: float) -> float:
    """Median (ms) of ``fn(one, two, settings)`` over ``REPEAT`` new pairs of a trainer and a
    ``kind2`` at ``speed2`` (m/s)."""
    times = []
    for k in range(REPEAT):
        one, two, settings = _pair(kind2, speed2 + 1e-6 * (k + 1))
        t0 = time.perf_counter()
        fn(one, two, settings)
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def main() -> None:
    warm_up()
    print(f"{'last moment in traffic (median of ' + str(REPEAT) + ')':<52} {'ms':>8} {'ratio':>8}")
    for label, kind2, speed2 in (
        ("trainer / trainer, nu = 1", "trainer", 17.0),
        ("trainer / quad, nu = 0.59", "quad", 10.0),
    ):
        base = _median_ms(lambda a, b, _s: outcomes(a, b), kind2, speed2)
        search = _median_ms(lambda a, b, s: last_moment(a, b, 0.0, s), kind2, speed2)
        print(f"  {label:<50} {search:>8.2f} {search / base:>7.1f}x")
        print(f"    {'baseline: one outcomes() with the alone misses':<48} {base:>8.2f}")


def advisor_seconds(seed: int) -> float:
    """CPU seconds (this thread) spent in ``Advisor.update`` over the in-process encounter
    ``random_SEED`` (``seed``), the rest of the encounter (the simulated vehicles) not
    counted."""
    import advisor.physical.advisory as advisory
    from pairadvisor.inprocess import simulate_inprocess

    spent = [0.0]
    real = advisory.Advisor.update

    def timed(self, *a, **k):
        t0 = time.thread_time()
        try:
            return real(self, *a, **k)
        finally:
            spent[0] += time.thread_time() - t0

    advisory.Advisor.update = timed
    try:
        simulate_inprocess(f"random_{seed}", seed=seed)
    finally:
        advisory.Advisor.update = real
    return spent[0]


def encounters() -> None:
    """Prints ``Advisor.update``'s CPU seconds per encounter on random_100..102."""
    advisor_seconds(100)  # warm: imports, compiled kernels
    print(
        f"{'Advisor.update per encounter (median of ' + str(ENCOUNTER_REPEAT) + ')':<52} {'s':>8}"
    )
    for seed in (100, 101, 102):
        runs = [advisor_seconds(seed) for _ in range(ENCOUNTER_REPEAT)]
        print(f"  random_{seed:<43} {statistics.median(runs):>8.3f}")


if __name__ == "__main__":
    main()
    encounters()
