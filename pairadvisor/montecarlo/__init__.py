"""``pairadvisor eval``: Monte-Carlo over the encounter model (``sim.encounter_model``).

- ``encounters``: one seed's encounter flown (in process by default, ``pairadvisor.inprocess``;
  or over UDP with the simulator in its own process, ``runs.simulate``), reduced to a row;
- ``safety``: NMAC, the risk ratio and its confidence interval;
- ``runner``: ``evaluate``, the seeds flown serially or on Dask, with a progress bar;
- ``summary``: the rows merged into an ``EvalResult`` (sorted by seed: the same seeds give
  the same summary however they were run);
- ``cluster``: the seeds in batches on Dask (``--workers``, ``--scheduler``).
"""

from __future__ import annotations

__all__ = ["evaluate"]


def __getattr__(name: str):
    """``evaluate`` imported on first use (so ``python -m pairadvisor.montecarlo.summary`` and
    ``.plots`` run their module once).

    :param name: the attribute asked for.
    """
    if name == "evaluate":
        from .runner import evaluate

        return evaluate
    raise AttributeError(name)
