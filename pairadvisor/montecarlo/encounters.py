"""One encounter of the Monte-Carlo: flown, then reduced to a row (a small JSON-able dict)
that is all the summary needs, so that 10⁵ of them fit in memory and travel cheaply from a
Dask worker."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..results import EncounterResult
from ..trust import Signing
from .safety import NMAC_M, NMAC_VERT_M


@dataclass(frozen=True)
class Settings:
    """How every encounter of a run is flown: ``faults`` (``sim.faults`` text, every
    encounter, or None), ``model_faults`` (also each seed's own drawn faults,
    ``sim.encounter_model.draw_faults``), ``udp`` (the simulator in its own process over UDP,
    else in process), ``signing`` (both sides' key, ``pairadvisor.trust``, or None),
    ``altitudes`` (each seed's altitude offset: ``random3d_SEED``, else co-altitude
    ``random_SEED``), ``robust_engagement`` (the advisor's ``[alerting]`` setting, else the
    scenario's: off)."""

    faults: str | None = None
    model_faults: bool = False
    udp: bool = False
    signing: Signing | None = None
    altitudes: bool = False
    robust_engagement: bool = False

    @property
    def alerting(self) -> dict[str, object] | None:
        """The advisor's ``AlertSettings`` fields changed from the scenario's, or None."""
        return {"robust_engagement": True} if self.robust_engagement else None


def scenario_name(seed: int, settings: Settings) -> str:
    """The scenario flown for ``seed``: ``random_SEED``, or ``random3d_SEED`` with altitudes.

    :param seed: the encounter's seed.
    :param settings: the run's settings.
    """
    return f"random{'3d' if settings.altitudes else ''}_{seed}"


def faults_of(seed: int, settings: Settings) -> str | None:
    """The faults encounter ``seed`` is flown with under ``settings``.

    :param seed: the encounter's seed.
    :param settings: the run's settings.
    """
    from sim.encounter_model import combine_faults, draw_faults

    own = draw_faults(seed) if settings.model_faults else None
    return combine_faults(own, settings.faults)


def fly(seed: int, settings: Settings) -> EncounterResult:
    """Encounter ``random_SEED`` (or ``random3d_SEED``) flown in lockstep, unrecorded, as
    ``settings`` say.

    :param seed: the encounter's seed (its geometry and its faults' seed).
    :param settings: the run's settings.
    """
    faults = faults_of(seed, settings)
    if settings.udp:
        from ..runs import simulate

        return simulate(
            scenario_name(seed, settings),
            fast=True,
            faults=faults,
            seed=seed,
            record=False,
            signing=settings.signing,
            alerting=settings.alerting,
        )
    from ..inprocess import simulate_inprocess

    return simulate_inprocess(
        scenario_name(seed, settings),
        faults=faults,
        seed=seed,
        signing=settings.signing,
        alerting=settings.alerting,
    )


def row(seed: int, r: EncounterResult, faults: str | None, altitudes: bool = False) -> dict:
    """What the summary keeps of encounter ``seed``: ``r``, its unequipped straight flight
    (``sim.encounter_model.straight_cpa``) and where it sat in the paper's plane when it
    engaged (``plane``).

    :param seed: the encounter's seed.
    :param r: the flown encounter.
    :param faults: the faults it was flown with.
    :param altitudes: it was ``random3d_SEED`` (vehicle 2 at its altitude offset).

    An NMAC needs the vertical separation under ``NMAC_VERT_M`` too: flown, the truth's at
    the closest horizontal approach; flying straight, the starts' altitude offset (the
    encounter model's pairs fly level, ``sim.encounter_model``).
    """
    from sim.encounter_model import straight_cpa
    from sim.scenarios import random_scenario

    from .plane import engagement_plane

    sc = random_scenario(seed, altitudes)
    unequipped, t_cpa = straight_cpa(sc.starts, sc.duration_s)
    dz = sc.starts[1].alt_m - sc.starts[0].alt_m
    close = abs(dz) < NMAC_VERT_M
    best = r.noncompliant[0].get("best_available_m") if r.noncompliant else None
    return {
        "seed": seed,
        "scenario": sc.name,
        "faults": faults,
        "strategy": r.strategy,
        "engaged": bool(r.engagements),
        "engagements": r.engagements,
        "switches": r.switches,
        "stale_commands": r.stale_commands,
        "achieved_miss_m": r.achieved_miss_m,
        "min_separation_m": r.min_separation_m,
        "ideal_miss_m": r.ideal_miss_m,
        "predicted_miss_m": r.predicted_miss_m,
        "required_miss_m": r.required_miss_m,
        "best_available_m": best,
        "noncompliant": bool(r.noncompliant),
        "refusals": sum(v.get("count", 0) for v in r.refusals.values()),
        "alerted": any(s in ("traffic", "resolution") for s in r.states),
        "unequipped_miss_m": unequipped,
        "unequipped_cpa_s": t_cpa,
        "late": bool(
            r.engagements
            and r.predicted_miss_m is not None
            and r.predicted_miss_m < r.required_miss_m
        ),
        "nmac": r.min_separation_m < NMAC_M and (r.vertical_at_min_m or 0.0) < NMAC_VERT_M,
        "nmac_unequipped": close and unequipped < NMAC_M,
        "cycle_ms_p99": r.cycle_ms_p99 if math.isfinite(r.cycle_ms_p99 or math.nan) else None,
        "engage_time_s": r.engage_time_s,
        "alt_offset_m": dz,
    } | engagement_plane(seed, r.engage_time_s)


def run_seed(seed: int, settings: Settings) -> dict:
    """Encounter ``seed`` flown and reduced (``fly``, ``row``); one that could not be flown
    (``RunError``: a simulator that failed) is a row ``{"seed", "error"}``, so that one bad
    encounter of 10⁵ is counted and named, not the end of the run.

    :param seed: the encounter's seed.
    :param settings: the run's settings.
    """
    from ..runs import RunError

    faults = faults_of(seed, settings)
    try:
        return row(seed, fly(seed, settings), faults, settings.altitudes)
    except RunError as e:
        return {"seed": seed, "faults": faults, "error": str(e)}


def run_batch(seeds: list[int], settings: Settings) -> list[dict]:
    """The rows of ``seeds`` (a Dask task: one batch).

    :param seeds: the encounters' seeds.
    :param settings: the run's settings.
    """
    return [run_seed(s, settings) for s in seeds]
