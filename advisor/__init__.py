"""pairadvisor's advisor: the paper's mathematics and the physical advisory built on it.

Two layers, each a subpackage: ``advisor.synthesis`` (the optimal-turn synthesis of
Tarnopolskaya & Fulton in the paper's non-dimensional units) and ``advisor.physical`` (airframes,
geodesy, roll-in and the alerting state machine, in SI units). The synthesis imports nothing of
the physical layer; neither touches sockets, files, MAVLink or a logger. This package re-exports
the synthesis's public surface:

    >>> from advisor import solve
    >>> solve(-0.5, 1.2, 2.0, 1.5).strategy
    <Strategy.LL: 'LL'>
"""

from .errors import (
    AdvisorError,
    ContinuationError,
    DivergingStartError,
    InvalidInputError,
    NoClosestApproachError,
)
from .synthesis.diagram import SynthesisDiagram, synthesis_diagram
from .synthesis.dispersal import (
    Curve,
    DispersalCurve,
    DispersalPoint,
    TriplePoint,
    dispersal_curve,
    dispersal_point,
    triple_point,
)
from .synthesis.optimal import (
    DEFAULT_TIE_TOL,
    BatchSolution,
    Candidate,
    Solution,
    solve,
    solve_batch,
)
from .synthesis.strategies import STRATEGIES, Strategy

__all__ = [
    "DEFAULT_TIE_TOL",
    "STRATEGIES",
    "AdvisorError",
    "BatchSolution",
    "Candidate",
    "ContinuationError",
    "Curve",
    "DispersalCurve",
    "DispersalPoint",
    "DivergingStartError",
    "InvalidInputError",
    "NoClosestApproachError",
    "Solution",
    "Strategy",
    "SynthesisDiagram",
    "TriplePoint",
    "dispersal_curve",
    "dispersal_point",
    "solve",
    "solve_batch",
    "synthesis_diagram",
    "triple_point",
]
