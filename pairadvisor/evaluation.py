"""``pairadvisor eval``: Monte-Carlo over seeded random encounters, each one ``runs.simulate``
(lockstep, over real UDP, the simulator in its own process)."""

from __future__ import annotations

import math
import time
from typing import TextIO

import numpy as np

from .recorder.files import Viewer
from .results import EncounterResult, EvalResult, RatioQuantiles
from .runs import simulate
from .trust import Signing


def evaluate(
    n: int,
    *,
    faults: str | None,
    seed: int,
    progress: TextIO,
    record: bool = True,
    viewer: Viewer | None = None,
    signing: Signing | None = None,
) -> EvalResult:
    """Monte-Carlo over ``n`` seeded random encounters (``random_SEED`` from ``seed`` on, with
    the simulated ``faults``), each a lockstep run over real UDP, each recorded under ``logs/``
    unless ``record`` is False, streamed as ``viewer`` says (its ``save`` names no single file
    here; it is ignored), with ``signing``. A progress bar goes to ``progress``. Returns the
    totals and every encounter."""
    rows: list[EncounterResult] = []
    t0 = time.monotonic()
    for i in range(n):
        r = simulate(
            f"random_{seed + i}",
            fast=True,
            faults=faults,
            seed=seed + i,
            record=record,
            viewer=None if viewer is None or viewer.save else viewer,
            signing=signing,
        )
        rows.append(r)
        done = i + 1
        bar = "#" * (30 * done // n) + "." * (30 - 30 * done // n)
        eta = (time.monotonic() - t0) / done * (n - done)
        progress.write(f"\reval [{bar}] {done}/{n}  eta {eta:4.0f} s")
        progress.flush()
    progress.write("\n")
    coop = [r for r in rows if r.ideal_miss_m]  # cooperative: the synthesis's ideal miss
    ratio = np.array([r.achieved_miss_m / r.ideal_miss_m for r in coop]) if coop else np.array([])
    req = rows[0].required_miss_m if rows else math.nan
    below = sum(1 for r in rows if r.achieved_miss_m < req)
    pct = (lambda q: float(np.percentile(ratio, q))) if ratio.size else (lambda q: None)
    judged = [r for r in rows if r.noncompliant and r.noncompliant[0].get("best_available_m")]
    vs_best = np.array([r.achieved_miss_m / r.noncompliant[0]["best_available_m"] for r in judged])
    bq = (lambda q: float(np.percentile(vs_best, q))) if vs_best.size else (lambda q: None)
    return EvalResult(
        n=n,
        faults=faults,
        engaged=sum(1 for r in rows if r.engagements),
        one_sided=sum(1 for r in rows if r.engagements and not r.ideal_miss_m),
        below_required=below,
        required_miss_m=req,
        achieved_over_optimal=RatioQuantiles(pct(0), pct(5), pct(50), pct(95), pct(100)),
        stale_commands=sum(r.stale_commands for r in rows),
        switches=sum(r.switches for r in rows),
        runs=rows,
        noncompliant=len(judged),
        achieved_over_best_available=RatioQuantiles(bq(0), bq(5), bq(50), bq(95), bq(100)),
    )
