"""``evaluate`` (the run): the seeds flown (serially here, or on Dask) and summarized."""

from __future__ import annotations

import json
import time
from typing import TextIO

from ..results import EvalResult
from ..trust import Signing
from .encounters import Settings, run_seed
from .progress import Progress
from .summary import summarize

#: From this many encounters on, ``eval`` runs on a local Dask cluster unless told otherwise.
CLUSTER_FROM = 2000


def evaluate(
    n: int,
    *,
    seed: int = 0,
    faults: str | None = None,
    model_faults: bool = False,
    udp: bool = False,
    workers: int | None = None,
    scheduler: str | None = None,
    batch: int | None = None,
    signing: Signing | None = None,
    progress: TextIO | None = None,
    rows_out: TextIO | None = None,
) -> EvalResult:
    """Monte-Carlo over the ``n`` encounters ``random_SEED``, SEED from ``seed`` on.

    :param n: how many encounters (≥ 1).
    :param seed: the first seed.
    :param faults: simulated faults for every encounter (``sim.faults`` text), or None.
    :param model_faults: also each seed's own faults (``sim.encounter_model.draw_faults``).
    :param udp: fly each over UDP with the simulator in its own process (else in process).
    :param workers: a local Dask cluster of this many worker processes (None: serial here).
    :param scheduler: an existing Dask scheduler's address (``tcp://HOST:8786``), or None.
    :param batch: seeds per Dask task (None: chosen from ``n`` and the workers).
    :param signing: both sides' MAVLink 2 key (``pairadvisor.trust``), or None.
    :param progress: where the progress bar goes (stderr), or None.
    :param rows_out: a text file each encounter's row is written to as it comes (JSON
        lines, in the order they finish: a long run that is stopped keeps what it did).
    :returns: the summary.
    :raises FaultSpecError: for ``faults`` the simulator cannot parse (an ``AdvisorError``).
    """
    from sim.faults import parse_faults

    if faults:
        parse_faults(faults, [1, 2])  # bad --faults: one line (FaultSpecError), before any run
    settings = Settings(faults=faults, model_faults=model_faults, udp=udp, signing=signing)
    seeds = list(range(seed, seed + n))
    bar = Progress(progress, n)
    t0 = time.monotonic()

    def done(got: list[dict]) -> None:
        if rows_out is not None:
            for r in got:
                rows_out.write(json.dumps(r) + "\n")
            rows_out.flush()
        bar.add(len(got))

    if workers is None and scheduler is None:
        rows = []
        for s in seeds:
            rows.append(run_seed(s, settings))
            done(rows[-1:])
    else:
        from .cluster import run_on_dask

        rows = run_on_dask(
            seeds, settings, workers=workers, scheduler=scheduler, batch=batch, on_batch=done
        )
    bar.close()
    return summarize(rows, faults=faults, wall_s=time.monotonic() - t0, model_faults=model_faults)
