"""``evaluate`` (the run): the seeds flown (serially here, or on Dask) and summarized."""

from __future__ import annotations

import time
from typing import TextIO

from ..results import EvalResult
from ..trust import Signing
from .encounters import Settings, run_seed
from .progress import Progress
from .resume import RowsFile, RowsWriter
from .summary import summarize

#: From this many encounters on, ``eval`` runs on a local Dask cluster unless told otherwise.
CLUSTER_FROM = 2000


def evaluate(
    n: int,
    *,
    seed: int = 0,
    faults: str | None = None,
    model_faults: bool = False,
    altitudes: bool = False,
    robust_engagement: bool = False,
    udp: bool = False,
    workers: int | None = None,
    scheduler: str | None = None,
    batch: int | None = None,
    signing: Signing | None = None,
    progress: TextIO | None = None,
    rows_out: TextIO | None = None,
    done: RowsFile | None = None,
) -> EvalResult:
    """Monte-Carlo over the ``n`` encounters ``random_SEED``, SEED from ``seed`` on.

    :param n: how many encounters (≥ 1).
    :param seed: the first seed.
    :param faults: simulated faults for every encounter (``sim.faults`` text), or None.
    :param model_faults: also each seed's own faults (``sim.encounter_model.draw_faults``).
    :param altitudes: each seed's altitude offset (``random3d_SEED``), else co-altitude.
    :param robust_engagement: the advisor's ``[alerting] robust_engagement`` on (engage while
        either vehicle alone could still make the required miss).
    :param udp: fly each over UDP with the simulator in its own process (else in process).
    :param workers: a local Dask cluster of this many worker processes (None: serial here).
    :param scheduler: an existing Dask scheduler's address (``tcp://HOST:8786``), or None.
    :param batch: seeds per Dask task (None: chosen from ``n`` and the workers).
    :param signing: both sides' MAVLink 2 key (``pairadvisor.trust``), or None.
    :param progress: where the progress bar goes (stderr), or None.
    :param rows_out: a text file each encounter's row is written to as it comes (JSON
        lines, in the order they finish, after a segment line and with a clock line after
        each batch: ``resume``; a long run that is stopped keeps what it did).
    :param done: the rows of earlier pieces of this run (``resume.read_rows``, checked with
        ``resume.check_compatible``): their seeds are not flown again, and the summary and its
        wall time cover them too.
    :returns: the summary.
    :raises FaultSpecError: for ``faults`` the simulator cannot parse (an ``AdvisorError``).
    """
    from sim.faults import parse_faults

    if faults:
        parse_faults(faults, [1, 2])  # bad --faults: one line (FaultSpecError), before any run
    settings = Settings(
        faults=faults,
        model_faults=model_faults,
        udp=udp,
        signing=signing,
        altitudes=altitudes,
        robust_engagement=robust_engagement,
    )
    done = done or RowsFile()
    wanted = range(seed, seed + n)
    earlier = [done.rows[s] for s in wanted if s in done.rows]
    seeds = [s for s in wanted if s not in done.rows]
    bar = Progress(progress, len(seeds))
    writer = None if rows_out is None else RowsWriter(rows_out, settings, seed, n)
    t0 = time.monotonic()

    def finished(got: list[dict]) -> None:
        if writer is not None:
            writer.batch(got)
        bar.add(len(got))

    rows = _fly_all(seeds, settings, workers, scheduler, batch, finished)
    bar.close()
    wall = time.monotonic() - t0 if seeds else 0.0
    return summarize(
        earlier + rows,
        faults=faults,
        wall_s=done.wall_s + wall,
        model_faults=model_faults,
        altitudes=altitudes,
        robust_engagement=robust_engagement,
        timed=done.timed_rows + len(rows),
        resumed=len(earlier),
    )


def _fly_all(seeds, settings: Settings, workers, scheduler, batch, finished) -> list[dict]:
    """The rows of ``seeds`` flown as ``settings`` say: here one by one, or on Dask (a local
    cluster of ``workers``, or the ``scheduler``'s) in batches of ``batch``; ``finished`` is
    called with each batch's rows as they come.

    :param seeds: the seeds to fly.
    :param settings: how every encounter is flown.
    :param workers: local Dask workers, or None.
    :param scheduler: an existing Dask scheduler's address, or None.
    :param batch: seeds per Dask task, or None.
    :param finished: called with each finished batch's rows.
    """
    if not seeds:
        return []
    if workers is None and scheduler is None:
        rows: list[dict] = []
        for s in seeds:
            rows.append(run_seed(s, settings))
            finished(rows[-1:])
        return rows
    from .cluster import run_on_dask

    return run_on_dask(
        seeds, settings, workers=workers, scheduler=scheduler, batch=batch, on_batch=finished
    )
