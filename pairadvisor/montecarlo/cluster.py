"""The seeds on Dask distributed: a ``LocalCluster`` of worker processes (``--workers N``) or an
existing scheduler (``--scheduler tcp://HOST:8786``, its workers started with ``dask worker``
where this package is installed). Tasks are batches of seeds; results stream back as they
finish (``as_completed``) and are merged by seed (``summary``), so the summary is the serial
run's."""

from __future__ import annotations

from collections.abc import Callable

from advisor import AdvisorError

from .encounters import Settings, run_batch

#: The line said when Dask is not installed.
NO_DASK = "eval --workers/--scheduler needs Dask: pip install 'pairadvisor[cluster]'"


def batches(seeds: list[int], size: int) -> list[list[int]]:
    """``seeds`` cut into consecutive batches of ``size`` (the last may be shorter).

    :param seeds: the seeds, in order.
    :param size: seeds per batch, ≥ 1.
    """
    return [seeds[i : i + size] for i in range(0, len(seeds), size)]


def run_on_dask(
    seeds: list[int],
    settings: Settings,
    *,
    workers: int | None,
    scheduler: str | None,
    batch: int | None = None,
    on_batch: Callable[[list[dict]], None] | None = None,
) -> list[dict]:
    """The rows of ``seeds`` flown on Dask.

    :param seeds: the encounters' seeds.
    :param settings: how each is flown.
    :param workers: worker processes of a local cluster (when ``scheduler`` is None).
    :param scheduler: an existing scheduler's address, or None.
    :param batch: seeds per task (None: about 8 tasks per worker, 1 to 50 seeds each).
    :param on_batch: given each finished task's rows (the progress bar, a rows file).
    :raises AdvisorError: without Dask, or when the scheduler cannot be reached.
    """
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise AdvisorError(NO_DASK) from None
    cluster = None
    try:
        if scheduler is None:
            cluster = LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                silence_logs=40,
            )
            client = Client(cluster)
        else:
            try:
                client = Client(scheduler, timeout=10)
            except (OSError, TimeoutError) as e:
                raise AdvisorError(f"--scheduler {scheduler}: cannot connect ({e})") from None
        with client:
            n_workers = max(1, len(client.scheduler_info().get("workers", {})) or (workers or 1))
            size = batch or max(1, min(50, len(seeds) // (8 * n_workers) or 1))
            futures = [
                client.submit(run_batch, b, settings, pure=False) for b in batches(seeds, size)
            ]
            rows: list[dict] = []
            for fut in as_completed(futures):
                got = fut.result()
                rows.extend(got)
                fut.release()
                if on_batch is not None:
                    on_batch(got)
            return rows
    finally:
        if cluster is not None:
            cluster.close()
