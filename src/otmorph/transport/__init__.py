"""Optimal transport core shared by the plant and paint branches.

Public API::

    solve_exact(a, b, cost, solver="network_simplex")  -> ExactResult
    round_plan(plan)                                    -> RoundedPairs

Implementations live in private modules and are re-exported here.
"""

from otmorph.transport._exact import EXACT_SOLVERS, ExactResult, solve_exact
from otmorph.transport._rounding import RoundedPairs, round_plan
from otmorph.transport._weights import check_weights

__all__ = [
    "EXACT_SOLVERS",
    "ExactResult",
    "RoundedPairs",
    "check_weights",
    "round_plan",
    "solve_exact",
]
