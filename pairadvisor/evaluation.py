"""``pairadvisor eval``: see ``pairadvisor.montecarlo`` (kept for ``from pairadvisor import
evaluation``)."""

from .montecarlo import evaluate

__all__ = ["evaluate"]
