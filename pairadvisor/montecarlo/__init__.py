"""``pairadvisor eval``: Monte-Carlo over the encounter model (``sim.encounter_model``).

- ``encounters``: one seed's encounter flown (in process by default, ``pairadvisor.inprocess``;
  or over UDP with the simulator in its own process, ``runs.simulate``), reduced to a row;
- ``safety``: NMAC, the risk ratio and its confidence interval;
- ``summary``: the rows merged into an ``EvalResult`` (sorted by seed: the same seeds give
  the same summary however they were run);
- ``cluster``: the seeds in batches on Dask (``--workers``, ``--scheduler``).
"""

from .evaluate import evaluate

__all__ = ["evaluate"]
