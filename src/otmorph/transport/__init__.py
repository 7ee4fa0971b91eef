"""Optimal transport core shared by the plant and paint branches.

Public API::

    solve_exact(a, b, cost, solver="network_simplex")  -> ExactResult
    sparse_sinkhorn(x, y, a=None, b=None, k=15, ...)    -> SinkhornResult
    sparse_network_simplex(x, y, a=None, b=None, k=15)  -> SparseExactResult
    priced_sinkhorn(x, y, a=None, b=None, k=15, ...)    -> PricedSinkhornResult (certified)
    knn_support(x, y, k=15, ...) / support_is_feasible  -> Support / bool
    guided_positions(x, y, a, b, clusters=1000)         -> (n, d) coarse-guided P
    squared_euclidean_lower_bound(x, y, a, b, g)        -> float (dual bound)
    c_transform(x, y, g) / relative_gap(upper, lower)   -> (n,) min_j |x_i − y_j|² − g_j / gap
    round_plan(plan)                                    -> RoundedPairs (T̂)
    plan_pairs(plan)                                    -> RoundedPairs (a basic plan's own)
    ThreadShare(total)                                  -> threads shared by concurrent solves
    query_threads(count)                                -> context: threads of c-transform queries

Implementations live in private modules and are re-exported here.
"""

from otmorph.transport._cloud_problem import GUIDES, InfeasibleSupportError
from otmorph.transport._coarse_guide import guided_positions
from otmorph.transport._dual_bound import (
    c_transform,
    query_threads,
    relative_gap,
    squared_euclidean_lower_bound,
)
from otmorph.transport._exact import EXACT_SOLVERS, ExactResult, solve_exact
from otmorph.transport._priced_sinkhorn import PricedSinkhornResult, priced_sinkhorn
from otmorph.transport._rounding import RoundedPairs, plan_pairs, round_plan
from otmorph.transport._sinkhorn import (
    SinkhornNotConvergedWarning,
    SinkhornResult,
    sparse_sinkhorn,
)
from otmorph.transport._sparse_exact import SparseExactResult, sparse_network_simplex
from otmorph.transport._support import Support, knn_support, support_is_feasible
from otmorph.transport._thread_share import ThreadShare, threads_now
from otmorph.transport._weights import check_weights

__all__ = [
    "EXACT_SOLVERS",
    "GUIDES",
    "ExactResult",
    "InfeasibleSupportError",
    "PricedSinkhornResult",
    "RoundedPairs",
    "SinkhornNotConvergedWarning",
    "SinkhornResult",
    "SparseExactResult",
    "Support",
    "ThreadShare",
    "c_transform",
    "check_weights",
    "guided_positions",
    "knn_support",
    "plan_pairs",
    "priced_sinkhorn",
    "query_threads",
    "relative_gap",
    "round_plan",
    "solve_exact",
    "sparse_network_simplex",
    "sparse_sinkhorn",
    "squared_euclidean_lower_bound",
    "support_is_feasible",
    "threads_now",
]
