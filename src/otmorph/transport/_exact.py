"""Exact discrete optimal transport: POT's network simplex, or an LP through PuLP + CBC.

The network simplex is the default (fast, and its plan is a vertex of the
transport polytope: at most n + m − 1 non-zeros). CBC is the thesis' route
(chapter 3 set the paint problem up as an LP); it is kept as an alternative
and a cross-check. CBC's solution file carries about 8 significant digits,
so the two agree on the value to ~1e-8 relative; the CBC plan's marginals are
restored to full precision by re-solving the marginal equations on its own
support (the raw error is reported as ``marginal_error_raw``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from otmorph.transport._weights import check_weights

EXACT_SOLVERS = ("network_simplex", "cbc")
_NETWORK_SIMPLEX_ITERATIONS = 100_000_000  # POT's default (1e5) stops early from ~10k points


@dataclass(frozen=True)
class ExactResult:
    """An exact transport plan.

    Attributes
    ----------
    plan : (n, m) float64
        T with row sums a and column sums b.
    value : float
        Σ T_ij C_ij.
    solver : str
    marginal_error : float
        ‖T 1 − a‖₁ + ‖Tᵀ 1 − b‖₁ of the returned plan.
    diagnostics : dict
        Solver details (result code, iterations limit, raw marginal error, ...).
    potentials : ((n,), (m,)) float64 or None
        The network simplex's optimal duals (u, v): u_i + v_j ≤ C_ij, and
        Σ a_i u_i + Σ b_j v_j = ``value``; None from CBC.
    """

    plan: np.ndarray
    value: float
    solver: str
    marginal_error: float
    diagnostics: dict = field(default_factory=dict)
    potentials: tuple[np.ndarray, np.ndarray] | None = None


def solve_exact(
    a: np.ndarray, b: np.ndarray, cost: np.ndarray, solver: str = "network_simplex"
) -> ExactResult:
    """Solve min_T Σ T_ij C_ij subject to T 1 = a, Tᵀ 1 = b, T ≥ 0.

    Parameters
    ----------
    a : (n,) float64
        Source masses (non-negative, finite).
    b : (m,) float64
        Target masses with the same total.
    cost : (n, m) float64
        Finite costs.
    solver : {"network_simplex", "cbc"}

    Returns
    -------
    ExactResult

    Raises
    ------
    ValueError
        Bad weights or cost, or an unknown solver.
    RuntimeError
        When the solver reports anything but an optimal solution.

    Examples
    --------
    >>> import numpy as np
    >>> result = solve_exact(np.array([0.5, 0.5]), np.array([0.5, 0.5]),
    ...                      np.array([[0.0, 1.0], [1.0, 0.0]]))
    >>> float(result.value)
    0.0
    """
    if solver not in EXACT_SOLVERS:
        raise ValueError(f"solver: expected one of {EXACT_SOLVERS}, received {solver!r}")
    a, b = check_weights(a, b)
    cost = np.asarray(cost, dtype=np.float64)
    if cost.shape != (len(a), len(b)):
        raise ValueError(f"cost: expected shape ({len(a)}, {len(b)}), received {cost.shape}")
    if not np.isfinite(cost).all():
        raise ValueError("cost: entries must be finite")
    # Rescale b onto a's total so that the solvers see exactly balanced masses.
    b = b * (a.sum() / b.sum())
    potentials = None
    if solver == "network_simplex":
        plan, diagnostics, potentials = _network_simplex(a, b, cost)
    else:
        plan, diagnostics = _cbc(a, b, cost)
    error = _marginal_error(plan, a, b)
    return ExactResult(plan, float(np.sum(plan * cost)), solver, error, diagnostics, potentials)


def _network_simplex(a, b, cost):
    import ot

    plan, log = ot.emd(a, b, cost, numItermax=_NETWORK_SIMPLEX_ITERATIONS, log=True)
    if log["result_code"] != 1:
        raise RuntimeError(
            f"network simplex did not reach the optimum: result code {log['result_code']} "
            f"({log['warning']}); problem {cost.shape[0]} × {cost.shape[1]}"
        )
    diagnostics = {
        "result_code": int(log["result_code"]),
        "max_iterations": _NETWORK_SIMPLEX_ITERATIONS,
        "nonzeros": int(np.count_nonzero(plan)),
    }
    duals = (np.asarray(log["u"], dtype=np.float64), np.asarray(log["v"], dtype=np.float64))
    return np.asarray(plan, dtype=np.float64), diagnostics, duals


def _cbc(a, b, cost):
    import warnings

    import pulp

    n, m = cost.shape
    problem = pulp.LpProblem("transport", pulp.LpMinimize)
    variables = [
        [problem.add_variable(f"t_{i}_{j}", lowBound=0) for j in range(m)] for i in range(n)
    ]
    problem += pulp.lpSum(cost[i, j] * variables[i][j] for i in range(n) for j in range(m))
    for i in range(n):
        problem += pulp.lpSum(variables[i]) == a[i]
    for j in range(m):
        problem += pulp.lpSum(variables[i][j] for i in range(n)) == b[j]
    with warnings.catch_warnings():
        # PuLP 3.3 flags its bundled CBC for removal in 4.0; it is the one that runs offline.
        warnings.simplefilter("ignore", DeprecationWarning)
        status = problem.solve(pulp.PULP_CBC_CMD(msg=False))
    if pulp.LpStatus[status] != "Optimal":
        raise RuntimeError(
            f"CBC did not reach the optimum: status {pulp.LpStatus[status]}; problem {n} × {m}"
        )
    raw = np.array([[max(variables[i][j].value() or 0.0, 0.0) for j in range(m)] for i in range(n)])
    raw_error = _marginal_error(raw, a, b)
    plan = _restore_marginals(raw, a, b)
    return plan, {
        "status": pulp.LpStatus[status],
        "marginal_error_raw": raw_error,
        "nonzeros": int(np.count_nonzero(plan)),
    }


def _restore_marginals(plan, a, b):
    """Re-solve the marginal equations on the plan's own support (least squares).

    CBC prints ~8 significant digits; on its support (a vertex: a spanning
    forest of the bipartite graph) the equations T 1 = a, Tᵀ 1 = b determine
    the values, so solving them restores full precision without moving the
    solution. Values that come out negative (never for a true vertex) keep
    the raw plan.
    """
    rows, columns = np.nonzero(plan)
    n, m = plan.shape
    system = np.zeros((n + m, len(rows)))
    system[rows, np.arange(len(rows))] = 1.0
    system[n + columns, np.arange(len(rows))] = 1.0
    values, *_ = np.linalg.lstsq(system, np.concatenate([a, b]), rcond=None)
    if (values < 0).any():
        return plan
    restored = np.zeros_like(plan)
    restored[rows, columns] = values
    return restored


def _marginal_error(plan, a, b) -> float:
    return float(np.abs(plan.sum(axis=1) - a).sum() + np.abs(plan.sum(axis=0) - b).sum())
