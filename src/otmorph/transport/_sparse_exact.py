"""Exact transport between point clouds on the sparse kNN support (POT's network simplex).

The same problem as :func:`sparse_sinkhorn` without the entropy: min Σ T_ij C_ij
over plans supported on the kNN edges (made feasible by construction). POT's
``ot.emd`` takes the support as a ``scipy.sparse`` cost and keeps memory
linear in the edges. Its plan is a vertex (at most n + m − 1 non-zeros), so
rounding it is unambiguous.

Measured here (2 cores, 10k-point helix against a resampling, 250k edges):
0.14 s against 5.9 s for sparse Sinkhorn to tol 1e-3; 100k points 9 s.
Hence the plant stage's default; Sinkhorn (the thesis' choice) stays
selectable.

A constant is added to every edge cost before solving: POT's sparse input
would drop zero-cost edges (duplicate points), and a constant on every edge
leaves the optimal plan unchanged because every plan carries the same mass.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import sparse

from otmorph.transport._cloud_problem import InfeasibleSupportError, cloud_problem
from otmorph.transport._dual_bound import squared_euclidean_lower_bound
from otmorph.transport._support import Support

_ITERATION_LIMIT = 10**12  # POT's default (1e5) silently stops early from ~10k points


@dataclass(frozen=True)
class SparseExactResult:
    """Exact transport plan on a sparse support.

    Attributes
    ----------
    plan : scipy.sparse.csr_matrix (n, m)
    cost : float
        Σ T_ij C_ij.
    marginal_error : float
        ‖T 1 − a‖₁ + ‖Tᵀ 1 − b‖₁.
    diagnostics : dict
        Support sizes, non-zeros, POT's result code, and for the squared
        Euclidean cost ``lower_bound`` (the dual bound on the optimum over all
        pairs) and ``optimality_gap`` = (cost − lower_bound) / cost.
    """

    plan: sparse.csr_matrix
    cost: float
    marginal_error: float
    diagnostics: dict = field(default_factory=dict)


def sparse_network_simplex(
    x: np.ndarray,
    y: np.ndarray,
    a: np.ndarray | None = None,
    b: np.ndarray | None = None,
    k: int = 15,
    make_feasible: bool = True,
    cost: str = "sqeuclidean",
    support: Support | None = None,
    guide: str = "coarse",
    coarse_clusters: int = 1000,
) -> SparseExactResult:
    """Exact OT between two point clouds restricted to the kNN support.

    Parameters
    ----------
    x : (n, d) float64
        Source points P.
    y : (m, d) float64
        Target points Q.
    a, b : (n,), (m,) float64, optional
        Masses; uniform when omitted.
    k : int
        Neighbours in each direction.
    make_feasible : bool
        Augment the support so a plan exists (default); else check it and raise.
    cost : {"sqeuclidean", "euclidean"}
    support : Support, optional
        A prebuilt support (then ``k``, ``make_feasible``, ``cost``, ``guide`` and
        ``coarse_clusters`` are unused).
    guide : {"coarse", "none"}
        Take the kNN graphs from P moved by the coarse transport (default) or
        from P itself (the thesis' support); see :mod:`otmorph.transport._coarse_guide`.
    coarse_clusters : int
        Voxel clusters per cloud of the coarse transport, at most.

    Raises
    ------
    InfeasibleSupportError
        The support cannot carry the marginals.
    RuntimeError
        The network simplex reports anything but an optimum.
    """
    import ot

    problem = cloud_problem(x, y, a, b, k, make_feasible, cost, support, guide, coarse_clusters)
    support, a, b = problem.support, problem.a, problem.b
    n, m = support.shape
    offset = float(support.costs.mean()) + 1.0
    costs = sparse.coo_matrix(
        (support.costs + offset, (support.rows, support.columns)), shape=(n, m)
    )
    plan, log = ot.emd(a, b, costs, numItermax=_ITERATION_LIMIT, log=True)
    if log["result_code"] == 0:
        raise InfeasibleSupportError(
            f"network simplex: no plan on the {len(support.rows)}-edge support meets both "
            f"marginals ({n} × {m} points)"
        )
    if log["result_code"] != 1:
        raise RuntimeError(
            f"network simplex did not reach the optimum: result code {log['result_code']} "
            f"({log['warning']}); problem {n} × {m} points, {len(support.rows)} edges"
        )
    plan = sparse.coo_matrix(plan)
    keep = plan.data > 0
    rows, columns, values = plan.row[keep], plan.col[keep], plan.data[keep]
    squared = support.costs  # look the true costs up by edge
    edge_keys = support.rows.astype(np.int64) * m + support.columns
    positions = np.searchsorted(edge_keys, rows.astype(np.int64) * m + columns)
    value = float(np.sum(values * squared[positions]))  # no BLAS: see _sinkhorn
    row_error = np.abs(np.bincount(rows, values, n) - a).sum()
    column_error = np.abs(np.bincount(columns, values, m) - b).sum()
    bound = None
    if cost == "sqeuclidean":
        bound = squared_euclidean_lower_bound(problem.x, problem.y, a, b, np.asarray(log["v"]))
    result = sparse.csr_matrix(
        (values, (problem.order_x[rows], problem.order_y[columns])), shape=(n, m)
    )
    return SparseExactResult(
        result,
        value,
        float(row_error + column_error),
        {
            "support_edges": len(support.rows),
            "knn_edges": support.knn_edges,
            "added_edges": support.added_edges,
            "nonzeros": int(keep.sum()),
            "result_code": int(log["result_code"]),
            # certified: the optimum over *all* pairs lies in [lower_bound, cost]
            "lower_bound": bound,
            "optimality_gap": None if bound is None else _relative_gap(value, bound),
        },
    )


def _relative_gap(value: float, bound: float) -> float:
    """(value − bound) / value, 0 for a zero-cost plan; ≥ 0 up to rounding."""
    return max(0.0, (value - bound) / value) if value > 0 else 0.0
