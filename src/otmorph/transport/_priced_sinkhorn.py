"""Certified transport at scan sizes: sparse Sinkhorn whose support grows by pricing.

The exact network simplex on the kNN support is super-linear in the edges
(measured here on a 21,091 × 59,852-point tomato4d segment, 1.0M edges: 76 s,
and its plan still cost 1.9 % more than the optimum over all pairs, which the
support lacked). Pricing that support and solving again multiplies the time,
because POT's ``ot.emd`` cannot start from the last solution. Sinkhorn can:
its potentials carry over to a larger support unchanged.

So this route (Schmitzer's shielding with an entropic solver):

1. the guided kNN support of :mod:`otmorph.transport._coarse_guide`;
2. ε-scaled sparse Sinkhorn (:mod:`otmorph.transport._sinkhorn`) to the
   marginal error ``pricing_tol`` at ε = ``epsilon_factor`` × the median edge
   cost;
3. pricing: the pairs whose reduced cost C_ij − f_i − g_j the potentials
   price below zero are added (:func:`violated_edges`, a lifted k-NN query
   from each side) and Sinkhorn goes on from the same potentials; repeated
   until no pair prices below zero, a round adds at most 1 % of the
   support's edges (``settled``), or after ``max_rounds`` rounds;
4. a last run to the marginal error ``tol``;
5. the certificate (below); while its gap exceeds ``max_gap`` the entropic
   blur is what remains, so ε is halved and steps 3–5 repeat from the same
   potentials (at most 4 times). ε is not chosen from the cost's scale
   up front: the certificate decides.

The certificate. Lower bound: the c-transform bound of the potentials
(:func:`squared_euclidean_lower_bound`), valid over *all* pairs. Upper
bound: the cost of a plan that meets both marginals exactly, made from the
Sinkhorn plan by scaling rows and columns down to their marginals and
sending the remaining mass along the Z-order north-west corner of the
deficits. The optimum lies in [lower_bound, upper_bound]; the gap is
(upper − lower) / upper.

Measured (2 cores, ``benchmarks/transport_solvers.py``): on that tomato
segment certified within 1.37 % in 38 s, where one network-simplex solve
takes 70 s and certifies 4.9 %; on a 24,949 × 103,167 one 1.96 % in 87 s
against 103 s and 41.6 %. It is not faster everywhere: on the synthetic
``large`` pair's 88,324-point stem problem it takes 170 s against 92 s, and
stops at 5.6 % after four halvings of ε. Hence opt-in. The plan handed on is
the Sinkhorn plan itself (marginal error ≤ ``tol``): its row and column
maxima are what :func:`round_plan` needs, and they are stable from 1e-3.

Written by hand: POT's Sinkhorn solvers are dense, and no library prices a
sparse entropic support.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import sparse

from otmorph.transport._cloud_problem import cloud_problem
from otmorph.transport._dual_bound import squared_euclidean_lower_bound, violated_edges
from otmorph.transport._sinkhorn import _epsilon_stages, _Kernel, _run_stages
from otmorph.transport._support import Support, morton_north_west_corner

MAX_PRICING_ROUNDS = 16
PRICED_PER_POINT = 2  # least reduced-cost pairs tried from every point, each side
# pricing stops when a round adds no more than this share of the support's edges
SETTLED_SHARE = 1e-2
MAX_HALVINGS = 4  # ε is halved at most this often while the certified gap exceeds max_gap


@dataclass(frozen=True)
class PricedSinkhornResult:
    """Entropic plan on a priced support, with a certificate of its optimality.

    Attributes
    ----------
    plan : scipy.sparse.csr_matrix (n, m)
        The Sinkhorn plan (marginal error ``marginal_error``).
    cost : float
        Σ T_ij C_ij of ``plan``.
    marginal_error : float
        ‖T 1 − a‖₁ + ‖Tᵀ 1 − b‖₁.
    iterations : int
        Sinkhorn iterations over all stages and rounds.
    diagnostics : dict
        ``lower_bound`` and ``upper_bound`` (the optimum over all pairs lies
        between), ``optimality_gap`` = (upper − lower) / upper, ``rounds``
        (Sinkhorn runs, pricing included), ``priced_edges``, ``refinement``,
        support sizes, ``epsilon``, and per round its edges and iterations.
    """

    plan: sparse.csr_matrix
    cost: float
    marginal_error: float
    iterations: int
    diagnostics: dict = field(default_factory=dict)


def priced_sinkhorn(
    x: np.ndarray,
    y: np.ndarray,
    a: np.ndarray | None = None,
    b: np.ndarray | None = None,
    k: int = 15,
    epsilon_factor: float = 0.04,
    tol: float = 1e-3,
    pricing_tol: float = 1e-2,
    max_gap: float = 0.02,
    max_rounds: int = MAX_PRICING_ROUNDS,
    max_iter: int = 50000,
    threads: int = 1,
    guide: str = "coarse",
    coarse_clusters: int = 1000,
) -> PricedSinkhornResult:
    """Squared Euclidean OT between two clouds, priced until the potentials are dual feasible.

    Parameters
    ----------
    x : (n, d) float64
        Source points P.
    y : (m, d) float64
        Target points Q.
    a, b : (n,), (m,) float64, optional
        Masses; uniform when omitted.
    k : int
        Neighbours in each direction of the starting support.
    epsilon_factor : float
        The starting ε as this multiple of the median edge cost of the starting
        support (squared length units); halved while the gap exceeds ``max_gap``.
    tol : float
        Marginal L1 error of the returned plan.
    pricing_tol : float
        Marginal L1 error at which each pricing round looks for missing pairs.
    max_gap : float
        While the certified gap exceeds it, ε is halved (at most 4 times) and
        the problem priced and solved again from the same potentials.
    max_rounds : int
        Pricing rounds per ε, at most; 0 solves on the starting support alone (its
        certificate then says what the support lacks).
    max_iter : int
        Sinkhorn iterations per run, at most.
    threads : int
        Threads for the sparse products (the result does not depend on it).
    guide : {"coarse", "none"}
        Starting support from P moved by the coarse transport, or from P itself.
    coarse_clusters : int
        Voxel clusters per cloud of the coarse transport, at most.
    """
    if not (tol > 0 and pricing_tol > 0 and epsilon_factor > 0):
        raise ValueError(
            "tol, pricing_tol, epsilon_factor: expected > 0, received "
            f"{tol}, {pricing_tol}, {epsilon_factor}"
        )
    if not max_gap >= 0:
        raise ValueError(f"max_gap: expected ≥ 0, received {max_gap}")
    if max_rounds < 0:
        raise ValueError(f"max_rounds: expected ≥ 0, received {max_rounds}")
    if max_iter < 1 or threads < 1:
        raise ValueError(f"max_iter, threads: expected ≥ 1, received {max_iter}, {threads}")
    problem = cloud_problem(x, y, a, b, k, True, "sqeuclidean", None, guide, coarse_clusters)
    support, a, b = problem.support, problem.a, problem.b
    n, m = support.shape
    positive = support.costs[support.costs > 0]
    epsilon = epsilon_factor * float(np.median(positive)) if len(positive) else 1.0
    stages = _epsilon_stages(float(support.costs.max()), epsilon)
    f, g = np.zeros(n), np.zeros(m)
    rounds, levels, iterations = [], [], 0
    while True:
        refinement = "stopped at max_rounds" if max_rounds else "not refined"
        priced_rounds = 0
        while True:
            final = refinement != "stopped at max_rounds" or priced_rounds == max_rounds
            with _Kernel.on_support(support, threads) as kernel:
                run = _run_stages(
                    kernel, a, b, f, g, stages, tol if final else pricing_tol, max_iter
                )
            f, g, iterations = run.f, run.g, iterations + run.iterations
            rounds.append(
                {
                    "epsilon": float(epsilon),
                    "edges": len(support.rows),
                    "iterations": run.iterations,
                    "marginal_error": run.error,
                }
            )
            stages = [epsilon]  # later runs start warm
            if final:
                break
            priced = violated_edges(problem.x, problem.y, f, g, per_point=PRICED_PER_POINT)
            grown = _with_edges(support, priced, problem.x, problem.y)
            rounds[-1]["priced"] = len(grown.rows) - len(support.rows)
            priced_rounds += 1
            if len(grown.rows) == len(support.rows):
                refinement = "no pair prices below zero"
            elif len(grown.rows) - len(support.rows) <= SETTLED_SHARE * len(support.rows):
                # the last rounds add few pairs and cost a pricing query each (4 s at 128k
                # points); 1 % rather than 0.1 % took a 25k × 103k tomato segment 114 → 81 s
                refinement = "settled"
            support = grown
        values = np.exp((f[support.rows] + g[support.columns] - support.costs) / epsilon)
        upper = feasible_plan_cost(problem.x, problem.y, a, b, support, values)
        lower = squared_euclidean_lower_bound(problem.x, problem.y, a, b, g)
        gap = max(0.0, (upper - lower) / upper) if upper > 0 else 0.0
        levels.append({"epsilon": float(epsilon), "lower_bound": lower, "upper_bound": upper})
        converged = run.error <= tol
        if gap <= max_gap or not converged or len(levels) > MAX_HALVINGS:
            break
        # the entropic blur dominates the gap: halve ε, warm from the same potentials
        epsilon /= 2
        stages = [epsilon]
    row_error = np.abs(np.bincount(support.rows, values, n) - a).sum()
    column_error = np.abs(np.bincount(support.columns, values, m) - b).sum()
    plan = sparse.csr_matrix(
        (values, (problem.order_x[support.rows], problem.order_y[support.columns])), shape=(n, m)
    )
    return PricedSinkhornResult(
        plan,
        float(np.sum(values * support.costs)),  # no BLAS: see _sinkhorn
        float(row_error + column_error),
        iterations,
        {
            "support_edges": len(support.rows),
            "knn_edges": problem.support.knn_edges,
            "added_edges": problem.support.added_edges,
            "priced_edges": int(len(support.rows) - len(problem.support.rows)),
            "epsilon": float(epsilon),
            "iterations": iterations,
            "rounds": len(rounds),
            "round_log": rounds,
            "epsilon_levels": levels,
            "max_gap": float(max_gap),
            "refinement": refinement,
            "converged": bool(converged),
            # certified: the optimum over *all* pairs lies in [lower_bound, upper_bound]
            "lower_bound": lower,
            "upper_bound": upper,
            "optimality_gap": gap,
        },
    )


def feasible_plan_cost(x, y, a, b, support: Support, values: np.ndarray) -> float:
    """The cost of a plan meeting a and b exactly, made from ``values`` on ``support``.

    Rows, then columns, are scaled down to at most their marginals (Altschuler
    et al. 2017); the mass still missing on each side is sent along the
    north-west corner of the deficits sorted on one Z-order curve, whose edges
    join near points (a rank-one correction would send it across the cloud).
    An upper bound on the optimum over all pairs.
    """
    n, m = support.shape
    rows, columns = support.rows, support.columns
    row_sums = np.bincount(rows, values, n)
    scaled = values * np.minimum(1.0, a / np.maximum(row_sums, 1e-300))[rows]
    column_sums = np.bincount(columns, scaled, m)
    scaled = scaled * np.minimum(1.0, b / np.maximum(column_sums, 1e-300))[columns]
    deficit_a = np.maximum(a - np.bincount(rows, scaled, n), 0.0)
    deficit_b = np.maximum(b - np.bincount(columns, scaled, m), 0.0)
    cost = float(np.sum(scaled * support.costs))
    short_p, short_q = np.flatnonzero(deficit_a > 0), np.flatnonzero(deficit_b > 0)
    if len(short_p) and len(short_q):
        corner_p, corner_q, masses = morton_north_west_corner(
            x[short_p], y[short_q], deficit_a[short_p], deficit_b[short_q]
        )
        moved = np.sum((x[short_p[corner_p]] - y[short_q[corner_q]]) ** 2, axis=1)
        cost += float(np.sum(masses * moved))
    return cost


def _with_edges(support: Support, pairs: np.ndarray, x, y) -> Support:
    """``support`` with the (i, j) ``pairs`` it lacks, still sorted by (i, j)."""
    m = support.shape[1]
    keys = support.rows * m + support.columns
    fresh = np.setdiff1d(pairs[:, 0] * m + pairs[:, 1], keys)
    if len(fresh) == 0:
        return support
    keys = np.union1d(keys, fresh)
    rows, columns = keys // m, keys % m
    costs = np.sum((x[rows] - y[columns]) ** 2, axis=1)
    return Support(rows, columns, costs, support.shape, support.knn_edges, support.added_edges)
