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

Certification and refinement (squared Euclidean cost). The duals of the
solve give a lower bound on the optimum over *all* pairs
(:func:`squared_euclidean_lower_bound`). Where the gap to it exceeds
``max_gap``, the kNN support lacked pairs an optimal plan uses: the pairs
whose reduced cost C_ij − f_i − g_j the duals price below zero are added
(:func:`violated_edges`, a lifted k-NN query from each side) and the problem
is solved again. Measured on the three largest problems of the synthetic
``large`` pair (5k–12k × 9k–15k points): the kNN plans cost 3.1–5.9 % more
than the exact optimum (POT's dense ``ot.emd2`` on one of them), with gaps
6.0–9.9 %; the second solve is within 0.4–1.1 % and 4–6 solves reach the
optimum itself (gap 0). On real scans it costs more: tomato4d days 1 → 3
(three problems up to 25k × 103k points, first gaps 4.9–41.6 %) took 705 s
priced to 2 % against 93 s for one solve each, when the network simplex took
every problem. Since the priced route takes the large ones, pricing is the
default (``max_gap=0.02``): on tomato4d the kNN plans of its small problems
were up to 11 % above the optimum (3,960 × 26,633 points: 9.94 against
8.92), and priced the synthetic large pair takes 1.1× the time.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import sparse

from otmorph.transport._cloud_problem import InfeasibleSupportError, cloud_problem
from otmorph.transport._dual_bound import (
    PRICING_TOLERANCE,
    certificate,
    relative_gap,
    violated_edges,
)
from otmorph.transport._support import Support, with_pairs

_ITERATION_LIMIT = 10**12  # POT's default (1e5) silently stops early from ~10k points
MAX_ROUNDS = 16  # solves per problem at most, pricing rounds included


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
    potential_x, potential_y : (n,), (m,) float64 or None
        The certified dual pair (f, g) of ``lower_bound`` (input order): the
        double c-transform of the last solve's potential on Q, feasible over
        all pairs, Σ a_i f_i + Σ b_j g_j = ``lower_bound``; None for other costs.
    """

    plan: sparse.csr_matrix
    cost: float
    marginal_error: float
    diagnostics: dict = field(default_factory=dict)
    potential_x: np.ndarray | None = None
    potential_y: np.ndarray | None = None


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
    max_gap: float | None = 0.02,
    max_rounds: int = MAX_ROUNDS,
    grouped_columns: int = 0,
    support_pairs: tuple[np.ndarray, np.ndarray] | None = None,
) -> SparseExactResult:
    """Exact OT between two point clouds restricted to the kNN support, refined until certified.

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
        A prebuilt support (then ``k``, ``make_feasible``, ``cost``, ``guide``,
        ``coarse_clusters`` and ``support_pairs`` are unused).
    guide : {"coarse", "none"}
        Take the kNN graphs from P moved by the coarse transport (default) or
        from P itself (the thesis' support); see :mod:`otmorph.transport._coarse_guide`.
    coarse_clusters : int
        Voxel clusters per cloud of the coarse transport, at most.
    max_gap : float or None
        Squared Euclidean cost: while the certified gap (cost − lower bound) / cost
        exceeds it, the support gains the pairs the duals price below zero and
        the problem is solved again (at most ``max_rounds`` solves in all); None
        solves once on the kNN support and only records the gap.
    max_rounds : int
    grouped_columns : int
        The last this many columns are a group code (few distinct rows): the
        bound's transforms and the pricing query each group apart
        (:func:`otmorph.transport._dual_bound.c_transform`), with the same result.
    support_pairs : ((e,), (e,)) int64, optional
        Pairs (i, j), input order, that the built support holds besides its kNN
        edges (a related solve's plan).

    Raises
    ------
    InfeasibleSupportError
        The support cannot carry the marginals.
    RuntimeError
        The network simplex reports anything but an optimum.
    """
    if max_gap is not None and not max_gap >= 0:
        raise ValueError(f"max_gap: expected ≥ 0 or None, received {max_gap}")
    if max_rounds < 1:
        raise ValueError(f"max_rounds: expected ≥ 1, received {max_rounds}")
    problem = cloud_problem(
        x, y, a, b, k, make_feasible, cost, support, guide, coarse_clusters, support_pairs
    )
    support, a, b = problem.support, problem.a, problem.b
    n, m = support.shape
    rounds = []
    while True:
        solved = _solve_on_support(support.rows, support.columns, support.costs, a, b, n, m)
        value, bound = solved.value, None
        if cost == "sqeuclidean":
            certified = certificate(
                problem.x, problem.y, a, b, solved.potential_y, grouped_columns=grouped_columns
            )
            bound = certified.lower_bound
        gap = None if bound is None else relative_gap(value, bound)
        rounds.append({"edges": len(support.rows), "cost": value, "lower_bound": bound, "gap": gap})
        if gap is None or max_gap is None:
            refinement = "not refined"
            break
        if gap <= max_gap:
            refinement = "within max_gap"
            break
        if len(rounds) >= max_rounds:
            refinement = "stopped at max_rounds"
            break
        priced = violated_edges(
            problem.x, problem.y, solved.potential_x, solved.potential_y,
            tolerance=PRICING_TOLERANCE * max(value, 1e-300), grouped_columns=grouped_columns,
        )  # fmt: skip
        grown = with_pairs(support, priced[:, 0], priced[:, 1], problem.x, problem.y, cost)
        if grown is support:
            # no pair prices below zero: the plan is optimal over all pairs, the gap rounding
            refinement = "optimal over all pairs"
            break
        support = grown
    plan_rows, plan_columns, values = solved.rows, solved.columns, solved.values
    row_error = np.abs(np.bincount(plan_rows, values, n) - a).sum()
    column_error = np.abs(np.bincount(plan_columns, values, m) - b).sum()
    result = sparse.csr_matrix(
        (values, (problem.order_x[plan_rows], problem.order_y[plan_columns])), shape=(n, m)
    )
    potential_x = potential_y = None
    if cost == "sqeuclidean":
        potential_x, potential_y = np.empty(n), np.empty(m)
        potential_x[problem.order_x] = certified.potential_x
        potential_y[problem.order_y] = certified.potential_y
    return SparseExactResult(
        result,
        value,
        float(row_error + column_error),
        {
            "support_edges": len(support.rows),
            "knn_edges": support.knn_edges,
            "added_edges": support.added_edges,
            "priced_edges": int(len(support.rows) - len(problem.support.rows)),
            "nonzeros": len(values),
            "result_code": solved.result_code,
            # certified: the optimum over *all* pairs lies in [lower_bound, cost]
            "lower_bound": bound,
            "optimality_gap": gap,
            "rounds": len(rounds),
            "first_round_gap": rounds[0]["gap"],
            "refinement": refinement,
        },
        potential_x,
        potential_y,
    )


@dataclass(frozen=True)
class _SupportSolution:
    rows: np.ndarray
    columns: np.ndarray
    values: np.ndarray
    value: float
    potential_x: np.ndarray  # f, g with f_i + g_j ≤ C_ij on the support's edges
    potential_y: np.ndarray
    result_code: int


def _solve_on_support(rows, columns, costs, a, b, n, m) -> _SupportSolution:
    """POT's network simplex on the edges (rows, columns) with costs ``costs``."""
    import ot

    offset = float(costs.mean()) + 1.0
    matrix = sparse.coo_matrix((costs + offset, (rows, columns)), shape=(n, m))
    plan, log = ot.emd(a, b, matrix, numItermax=_ITERATION_LIMIT, log=True)
    if log["result_code"] == 0:
        raise InfeasibleSupportError(
            f"network simplex: no plan on the {len(rows)}-edge support meets both "
            f"marginals ({n} × {m} points)"
        )
    if log["result_code"] != 1:
        raise RuntimeError(
            f"network simplex did not reach the optimum: result code {log['result_code']} "
            f"({log['warning']}); problem {n} × {m} points, {len(rows)} edges"
        )
    plan = sparse.coo_matrix(plan)
    keep = plan.data > 0
    plan_rows, plan_columns, values = plan.row[keep], plan.col[keep], plan.data[keep]
    edge_keys = rows.astype(np.int64) * m + columns  # look the true costs up by edge
    positions = np.searchsorted(edge_keys, plan_rows.astype(np.int64) * m + plan_columns)
    value = float(np.sum(values * costs[positions]))  # no BLAS: see _sinkhorn
    # the duals of the shifted costs: u_i + v_j ≤ C_ij + offset, so (u − offset, v) fit C
    return _SupportSolution(
        plan_rows.astype(np.int64),
        plan_columns.astype(np.int64),
        values,
        value,
        np.asarray(log["u"], dtype=np.float64) - offset,
        np.asarray(log["v"], dtype=np.float64),
        int(log["result_code"]),
    )
