"""pairadvisor's pure mathematics: the optimal-turn synthesis of Tarnopolskaya & Fulton.

No sockets, no logging, no MAVLink here: states in, strategies and arrays out.

    >>> from advisor import solve
    >>> solve(-0.5, 1.2, 2.0, 1.5).strategy
    <Strategy.LL: 'LL'>
"""

from .diagram import SynthesisDiagram, synthesis_diagram
from .dispersal import (
    Curve,
    DispersalCurve,
    DispersalPoint,
    TriplePoint,
    dispersal_curve,
    dispersal_point,
    triple_point,
)
from .errors import (
    AdvisorError,
    ContinuationError,
    DivergingStartError,
    InvalidInputError,
    NoClosestApproachError,
)
from .optimal import DEFAULT_TIE_TOL, BatchSolution, Candidate, Solution, solve, solve_batch
from .strategies import STRATEGIES, Strategy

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
