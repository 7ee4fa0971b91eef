"""Entropic OT on a sparse kNN support, stabilised in the log domain (thesis §4.3.4).

The plan lives only on the support's edges (memory linear in the points):
T_ij = exp((f_i + g_j − C_ij) / ε). Each iteration updates the potentials by
sparse log-sum-exp reductions,

    f_i = ε log a_i − ε log Σ_j∈N(i) exp((g_j − C_ij) / ε)
    g_j = ε log b_j − ε log Σ_i∈N(j) exp((f_i − C_ij) / ε),

which never underflow however small ε is. Between these exact updates the
iterations run on scalings u, v with the Gibbs kernel K = exp((f ⊕ g − C) / ε)
fixed on the support (two sparse matrix–vector products per iteration, 5.8×
cheaper than the log-sum-exp form at 10k points); the potentials absorb the
scalings whenever these leave [1e-30, 1e30] (absorption, Schmitzer 2019).
ε-scaling starts at a large ε (fast, blurry) and halves it down to the
target, warm-starting each stage from the last. Convergence is on the
marginal L1 error ‖T 1 − a‖₁ + ‖Tᵀ 1 − b‖₁, checked every 10 iterations.

Default ε = 0.1 × the median cost of the support's edges. Default tolerance
1e-3: the row maxima that :func:`round_plan` uses stop changing there
(99.6–99.7 % of rows agree with those at 1e-6). Every stage is
over-relaxed (u ← u^(1−ω) (a / K v)^ω) with ω estimated from the observed
contraction rate. Measured here (2 cores): a 10k-point helix against a
resampling, 250k edges, 0.64 ms per iteration, 9.1k iterations to 1e-3
(5.9 s; the log-domain form took 3.3 ms per iteration and 15.5k iterations);
at 30k points 26k iterations (45 s).

Feasibility: by default the support is augmented so that it is feasible by
construction (see :mod:`otmorph.transport._support`). With
``make_feasible=False`` the support is checked by maximum flow and an
infeasible one raises :class:`InfeasibleSupportError` instead of returning a
plan that misses its marginals.
"""

from __future__ import annotations

import itertools
import warnings
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np
from scipy import sparse

from otmorph.errors import NumericalWarning
from otmorph.transport._cloud_problem import cloud_problem
from otmorph.transport._support import Support
from otmorph.transport._thread_share import ThreadShare, check_threads, threads_now

CHECK_EVERY = 10
MAX_RELAXATION = 1.99
# The accelerated iterations' ω may come nearer 2: at the priced route's ε the optimum ω is
# often above 1.99 (tomato4d and synthetic segments ≥ 32k points: estimated up to 1.997), and
# the ω those iterations re-estimate (:func:`_raised_relaxation`) is checked by the decay
# it gives. 16 problems of 32k–169k points: 53,240 → 45,020 iterations, every one within
# max_gap (``docs/benchmarks.md``).
MAX_ACCELERATED_RELAXATION = 1.999
PARALLEL_EDGES = 1_000_000


class SinkhornNotConvergedWarning(NumericalWarning):
    """Sinkhorn stopped at ``max_iter`` above its tolerance; the message gives the figures."""


@dataclass(frozen=True)
class SinkhornResult:
    """Entropic transport plan on a sparse support.

    Attributes
    ----------
    plan : scipy.sparse.csr_matrix (n, m)
    cost : float
        Σ T_ij C_ij.
    iterations : int
        Sinkhorn iterations over all ε stages.
    marginal_error : float
        ‖T 1 − a‖₁ + ‖Tᵀ 1 − b‖₁ at the end.
    converged : bool
    epsilon : float
        The target ε.
    diagnostics : dict
        Support sizes, ε stages, potentials' range, ``epsilon_reached`` (the
        plan's ε: the target unless ``max_iter`` stopped an earlier stage) and,
        when not converged, ``message``.
    """

    plan: sparse.csr_matrix
    cost: float
    iterations: int
    marginal_error: float
    converged: bool
    epsilon: float
    diagnostics: dict = field(default_factory=dict)


def sparse_sinkhorn(
    x: np.ndarray,
    y: np.ndarray,
    a: np.ndarray | None = None,
    b: np.ndarray | None = None,
    k: int = 15,
    epsilon: float | None = None,
    tol: float = 1e-3,
    max_iter: int = 50000,
    make_feasible: bool = True,
    cost: str = "sqeuclidean",
    support: Support | None = None,
    epsilon_factor: float = 0.1,
    threads: int | ThreadShare = 1,
    warn: bool = True,
    guide: str = "coarse",
    coarse_clusters: int = 1000,
) -> SinkhornResult:
    """Entropic OT between two point clouds on the kNN support.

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
    epsilon : float, optional
        Regularisation ε in cost units; default ``epsilon_factor`` × the median
        cost of the support's edges.
    tol : float
        Marginal L1 error to stop at.
    max_iter : int
        Iterations over all ε stages.
    make_feasible : bool
        Augment the support so a plan exists (default); else check it and raise.
    cost : {"sqeuclidean", "euclidean"}
    support : Support, optional
        A prebuilt support (then ``k``, ``make_feasible``, ``cost``, ``guide`` and
        ``coarse_clusters`` are unused).
    epsilon_factor : float
        ε relative to the median edge cost when ``epsilon`` is not given.
    threads : int or ThreadShare
        Threads for the sparse products of supports with ≥ 1M edges (the
        result does not depend on it); a share is asked once, at the start.
    warn : bool
        Warn when not converged (callers on threads pass False and read
        ``converged`` and ``message``: warning capture is not thread-safe).
    guide : {"coarse", "none"}
        Take the kNN graphs from P moved by the coarse transport (default) or
        from P itself (the thesis' support); see :mod:`otmorph.transport._coarse_guide`.
    coarse_clusters : int
        Voxel clusters per cloud of the coarse transport, at most.

    Raises
    ------
    InfeasibleSupportError
        ``make_feasible=False`` and the support cannot carry the marginals.

    Warns
    -----
    SinkhornNotConvergedWarning
        When ``max_iter`` is reached above ``tol``.
    """
    if tol <= 0 or max_iter < 1:
        raise ValueError(f"tol, max_iter: expected > 0 and ≥ 1, received {tol}, {max_iter}")
    problem = cloud_problem(x, y, a, b, k, make_feasible, cost, support, guide, coarse_clusters)
    support, a, b, order_x, order_y = (
        problem.support,
        problem.a,
        problem.b,
        problem.order_x,
        problem.order_y,
    )
    n, m = support.shape
    costs = support.costs
    if epsilon is None:
        positive = costs[costs > 0]
        epsilon = epsilon_factor * float(np.median(positive)) if len(positive) else 1.0
    if not epsilon > 0:
        raise ValueError(f"epsilon: expected > 0, received {epsilon}")
    check_threads(threads)
    f, g = np.zeros(n), np.zeros(m)
    stages = _epsilon_stages(float(costs.max()), epsilon)
    with _Kernel.on_support(support, threads_now(threads)) as kernel:
        run = _run_stages(kernel, a, b, f, g, stages, tol, max_iter)
    f, g, iterations, stage_log = run.f, run.g, run.iterations, run.stages
    rows, columns = support.rows, support.columns
    by_column, row_starts, column_starts = kernel.by_column, kernel.row_starts, kernel.column_starts
    # Stopped before the last ε stage, the potentials belong to the stage reached: the
    # plan is that stage's (at the target ε it would underflow and drop whole rows).
    reached = stage_log[-1]["epsilon"]
    values = np.exp((f[rows] + g[columns] - costs) / reached)
    plan = sparse.csr_matrix((values, (order_x[rows], order_y[columns])), shape=(n, m))
    marginal_error = _marginal_error(values, by_column, row_starts, column_starts, a, b)
    converged = marginal_error <= tol and reached == epsilon
    diagnostics = {
        "support_edges": len(rows),
        "knn_edges": support.knn_edges,
        "added_edges": support.added_edges,
        "stages": stage_log,
        "absorptions": run.absorptions,
        "potential_range": [float(min(f.min(), g.min())), float(max(f.max(), g.max()))],
        "max_edge_cost": float(costs.max()),
        "epsilon_reached": float(reached),
    }
    if not converged:
        diagnostics["message"] = (
            f"sparse Sinkhorn did not converge: marginal error {marginal_error:.3g} > tol "
            f"{tol:g} after {iterations} iterations (ε = {epsilon:.3g}, reached "
            f"{reached:.3g}; {n} × {m} points, "
            f"{len(rows)} edges); potentials span {diagnostics['potential_range']}"
        )
        if warn:
            warnings.warn(diagnostics["message"], SinkhornNotConvergedWarning, stacklevel=2)
    return SinkhornResult(
        plan,
        # np.sum (pairwise, no BLAS): a BLAS dot splits over the job's threads and rounds
        # with their number, and Snakemake sets OPENBLAS_NUM_THREADS to the rule's threads
        float(np.sum(values * costs)),
        iterations,
        marginal_error,
        converged,
        float(epsilon),
        diagnostics,
    )


@dataclass(frozen=True)
class _StagesRun:
    """Potentials and counts after :func:`_run_stages`."""

    f: np.ndarray
    g: np.ndarray
    iterations: int
    absorptions: int
    stages: list
    error: float
    checks: tuple = ((), 0)  # the last stage's checked errors, and the check ω was set at


def _run_stages(
    kernel, a, b, f, g, stages, tol, max_iter, accelerated=False, relaxation=1.0, checks=None
) -> _StagesRun:
    """Scaling iterations from potentials (f, g) through the ε ``stages``, each warm-started.

    The last stage runs to the marginal error ``tol``, the earlier ones to
    max(tol, 1e-2); ``max_iter`` bounds the iterations of all stages together.
    ``accelerated`` (the priced route; off for :func:`sparse_sinkhorn`, whose
    recorded plans would change in the last bits): over-relax by the power's
    Taylor series where the update is small (:func:`_scaling_update`), raise ω
    while the error's decay shows it too low (:func:`_raised_relaxation`), and
    absorb scalings that leave the safe range without logarithms
    (:meth:`_Kernel.rescale`, then :func:`_plain_update`). ``relaxation``:
    the ω the last stage starts from, where a run goes on from an earlier
    one's potentials at its ε (its ω holds for the slowest modes, which a few
    added edges hardly change). ``checks``: the ``checks`` of a run this one
    goes straight on from (the same support and ε, from its potentials), so
    ω is estimated as in one long run instead of after 200 more iterations at
    ω = 1.
    """
    n, m = len(a), len(b)
    log_a, log_b = np.log(a), np.log(b)
    epsilon = stages[-1]
    iterations, absorptions, stage_log = 0, 0, []
    error = np.inf
    cap = MAX_ACCELERATED_RELAXATION if accelerated else MAX_RELAXATION
    for stage_epsilon in stages:
        final = stage_epsilon == epsilon
        stage_tol = tol if final else max(tol, 1e-2)
        omega = relaxation if final else 1.0
        history, since = [], 0  # since: checks when ω was last set
        if final and checks is not None:
            history, since = list(checks[0]), checks[1]
        f, g = kernel.absorb(f, g, stage_epsilon, log_a, log_b)
        absorptions += 1
        u, v = np.ones(n), np.ones(m)
        product_u, column_error = kernel.times(kernel.matrix, v), None
        while iterations < max_iter:
            if column_error is not None:
                # The error of the last iteration's (u, v), from the K v this iteration
                # needs anyway and the Kᵀ u of the last v update: no extra products.
                error = float(np.abs(u * product_u - a).sum() + column_error)
                column_error = None
                if error <= stage_tol:
                    break
                history.append(error)
                relaxed = _relaxation(history, omega, cap)
                if accelerated and relaxed == omega > 1.0:
                    relaxed = _raised_relaxation(history[since:], omega)
                if relaxed != omega:
                    omega, since = relaxed, len(history)
            iterations += 1
            u_next = _scaling_update(u, a, product_u, omega, accelerated)
            v_next = product_v = None
            if u_next is not None:
                product_v = kernel.times(kernel.transpose, u_next)
                v_next = _scaling_update(v, b, product_v, omega, accelerated)
            if v_next is None or _too_large(u_next) or _too_large(v_next):
                # Scalings left the safe range (or K v has a zero): move them into the
                # potentials and restart with one plain update, exact in the log domain.
                # Accelerated, from scalings that are finite, the same update is taken
                # on the kernel of the moved potentials, without logarithms (rows or
                # columns it leaves without mass fall back to the log domain).
                if v_next is not None:
                    u, v = u_next, v_next
                f, g = f + stage_epsilon * np.log(u), g + stage_epsilon * np.log(v)
                plain = None
                if accelerated and v_next is not None and _finite(u, v):
                    kernel.rescale(f, g, stage_epsilon)
                    plain = _plain_update(kernel, a, b)
                if plain is None:
                    f, g = kernel.absorb(f, g, stage_epsilon, log_a, log_b)
                    plain = np.ones(n), np.ones(m)
                absorptions += 1
                u, v = plain
                product_u = kernel.times(kernel.matrix, v)
                continue
            u, v = u_next, v_next
            if iterations % CHECK_EVERY == 0:
                column_error = float(np.abs(v * product_v - b).sum())
            product_u = kernel.times(kernel.matrix, v)
        f, g = f + stage_epsilon * np.log(u), g + stage_epsilon * np.log(v)
        stage_log.append(
            {
                "epsilon": stage_epsilon,
                "iterations_total": iterations,
                "marginal_error": error,
                "relaxation": omega,
            }
        )
        if iterations >= max_iter:
            break
    return _StagesRun(f, g, iterations, absorptions, stage_log, error, (tuple(history), since))


class _Kernel:
    """The Gibbs kernel K_ij = exp((f_i + g_j − C_ij) / ε) on the support, as CSR row blocks.

    Iterating on scalings u, v with K fixed costs two sparse matrix–vector
    products per iteration instead of two log-sum-exp reductions (about 6×
    cheaper); the potentials absorb the scalings whenever these leave a safe
    range, so a small ε never underflows. K and Kᵀ are cut into one block of
    rows per thread: scipy's product releases the GIL, and each row's sum is
    the same whatever the blocks (byte-identical results; 2 threads: 8.3 → 5.8
    ms per product at 330k points).
    """

    def __init__(self, costs, rows, columns, by_column, row_starts, column_starts, n, m, pool):
        self.costs, self.rows, self.columns, self.by_column = costs, rows, columns, by_column
        self.row_starts, self.column_starts = row_starts, column_starts
        self.rows_by_column = rows[by_column]
        self.columns_by_column = columns[by_column]
        self.pool = pool
        threads = 1 if pool is None else pool._max_workers
        # 32-bit indices where they fit: 12 instead of 16 bytes per edge and product
        index = np.int32 if len(rows) < 2**31 and max(n, m) < 2**31 else np.int64
        self.matrix = _row_blocks(
            columns.astype(index), np.append(row_starts, len(rows)), m, threads
        )
        self.transpose = _row_blocks(
            self.rows_by_column.astype(index), np.append(column_starts, len(rows)), n, threads
        )

    @classmethod
    @contextmanager
    def on_support(cls, support: Support, threads: int):
        """The kernel of ``support``'s edges, its thread pool shut on leaving."""
        n, m = support.shape
        rows, columns = support.rows, support.columns
        by_column = np.lexsort((rows, columns))
        row_starts = np.searchsorted(rows, np.arange(n))
        column_starts = np.searchsorted(columns[by_column], np.arange(m))
        # Below ~1M edges a product takes well under a millisecond and handing it to
        # threads costs more than it saves (10k points, 200k edges: 5.9 s alone, 8.9 s on
        # 2 threads).
        threaded = threads > 1 and len(rows) >= PARALLEL_EDGES
        pool = ThreadPoolExecutor(max_workers=threads) if threaded else None
        try:
            yield cls(
                support.costs, rows, columns, by_column, row_starts, column_starts, n, m, pool
            )
        finally:
            if pool is not None:
                pool.shutdown()

    def times(self, blocks, vector) -> np.ndarray:
        """The product of a row-blocked matrix with ``vector``."""
        if len(blocks) == 1:
            return blocks[0] @ vector
        return np.concatenate(list(self.pool.map(lambda block: block @ vector, blocks)))

    def absorb(self, f, g, epsilon, log_a, log_b):
        """One exact log-domain update of f and g, then K for the new potentials.

        After it every row and column of K has mass, so the scaling updates that
        follow never divide by zero.
        """
        scaled = self.costs / epsilon
        u = log_a - _segment_logsumexp(
            g[self.columns] / epsilon - scaled, self.row_starts, self.rows
        )
        f = u * epsilon
        v = log_b - _segment_logsumexp(
            f[self.rows_by_column] / epsilon - scaled[self.by_column],
            self.column_starts,
            self.columns_by_column,
        )
        g = v * epsilon
        self.rescale(f, g, epsilon)
        return f, g

    def rescale(self, f, g, epsilon) -> None:
        """K for the potentials (f, g) as they are: one exponential per edge.

        With the plain update that follows it (:func:`_plain_update`) a quarter
        of :meth:`absorb`'s cost (60k × 101k tomato4d points, 2M edges: 0.035
        against 0.14 s). At small ε scalings leave the safe range every few
        dozen iterations, and the log-domain updates took half the time (71k ×
        60k points at ε = 0.008 of the median edge cost: 97 in 2,760 iterations,
        8.7 of 18.5 s).
        """
        values = np.exp((f[self.rows] + g[self.columns] - self.costs) / epsilon)
        _set_values(self.matrix, values)
        _set_values(self.transpose, values[self.by_column])


def _row_blocks(indices, pointer, width, threads) -> list[sparse.csr_matrix]:
    """CSR matrices of about equal edge counts over consecutive rows (values set later)."""
    rows = len(pointer) - 1
    cuts = np.searchsorted(pointer, np.linspace(0, pointer[-1], threads + 1)[1:-1])
    bounds = [0, *sorted({int(c) for c in cuts if 0 < c < rows}), rows]
    blocks = []
    for first, last in itertools.pairwise(bounds):
        begin, end = int(pointer[first]), int(pointer[last])
        block_pointer = (pointer[first : last + 1] - begin).astype(indices.dtype)
        blocks.append(
            sparse.csr_matrix(
                (np.zeros(end - begin), indices[begin:end], block_pointer),
                shape=(last - first, width),
            )
        )
    return blocks


def _set_values(blocks, values) -> None:
    """Write the edge values, in row order, into consecutive row blocks."""
    begin = 0
    for block in blocks:
        block.data[:] = values[begin : begin + block.nnz]
        begin += block.nnz


SAFE_SCALING = 1e30


# where a scaling's update changes it by at most this share, the power is its Taylor series
TAYLOR_STEP = 0.1


def _scaling_update(scaling, marginal, product, omega, taylor=False):
    """u ← u^(1−ω) (a / K v)^ω; ``None`` when K v has a zero (absorb then).

    With ``taylor``, u (1 + ω δ + ω (ω − 1) δ² / 2) where δ = a / (K v u) − 1
    lies within ±``TAYLOR_STEP`` (the power's series to second order, off by
    less than 1e-4 of u there for 1 < ω < 2) and the power elsewhere: the same fixed point and
    the same contraction near it, without a power per point near convergence,
    which on a machine without AVX-512 costs as much as the two sparse products
    (50k × 180k tomato4d points, 3.1M edges: 9.2 → 5.9 s for 980 iterations).
    Kept off for :func:`sparse_sinkhorn`, whose recorded plans would change in
    the last bits. (The first-order series alone, clipped to stay positive, stalls.)
    """
    if not np.all(product > 0):
        return None
    updated = marginal / product
    if omega == 1.0:
        return updated
    if not taylor:
        return scaling * (updated / scaling) ** omega
    step = updated / scaling - 1.0
    relaxed = scaling * (1.0 + omega * step * (1.0 + 0.5 * (omega - 1.0) * step))
    far = np.flatnonzero(np.abs(step) > TAYLOR_STEP)
    relaxed[far] = scaling[far] * (updated[far] / scaling[far]) ** omega
    return relaxed


def _plain_update(kernel, a, b):
    """u = a / K 1, then v = b / Kᵀ u: :meth:`_Kernel.absorb`'s update, with scalings.

    ``None`` where K 1 or Kᵀ u has a zero.
    """
    u, v = np.ones(len(a)), np.ones(len(b))
    u = _scaling_update(u, a, kernel.times(kernel.matrix, v), 1.0)
    if u is None:
        return None
    v = _scaling_update(v, b, kernel.times(kernel.transpose, u), 1.0)
    return None if v is None else (u, v)


def _finite(u, v) -> bool:
    """Whether both scalings are finite and positive (their logarithms finite)."""
    return bool(np.all(np.isfinite(u) & (u > 0)) and np.all(np.isfinite(v) & (v > 0)))


def _too_large(scaling) -> bool:
    return not (scaling.max() < SAFE_SCALING and scaling.min() > 1.0 / SAFE_SCALING)


def _marginal_error(values, by_column, row_starts, column_starts, a, b) -> float:
    """‖T 1 − a‖₁ + ‖Tᵀ 1 − b‖₁ of the plan ``values`` on the row-sorted edges."""
    row_error = np.abs(np.add.reduceat(values, row_starts) - a).sum()
    column_error = np.abs(np.add.reduceat(values[by_column], column_starts) - b).sum()
    return float(row_error + column_error)


def _relaxation(history: list[float], omega: float, cap: float = MAX_RELAXATION) -> float:
    """Over-relaxation factor from the observed contraction of the marginal error.

    At ω = 1 the per-iteration rate θ is estimated over the last 10 checks
    (100 iterations) once 20 checks exist, and ω = 2 / (1 + sqrt(1 − θ))
    (at most ``cap``) is used for the rest of the ε stage; an earlier estimate
    misses the slowest modes (10k helix: 12.4k iterations after 50, 9.1k after
    100, 10.3k after 200). Over-relaxed iterations are not
    monotone, so only an error 1000 times above its minimum (divergence)
    sends ω back to 1 and starts the estimate again.
    """
    if omega > 1.0 and history[-1] > 1000 * min(history):
        history.clear()
        return 1.0
    if omega == 1.0 and len(history) >= 20:
        rate = (history[-1] / history[-11]) ** (1.0 / (10 * CHECK_EVERY))
        if 0 < rate < 1:
            return _optimal_relaxation(rate, cap)
    return omega


def _optimal_relaxation(plain_rate: float, cap: float = MAX_RELAXATION) -> float:
    """ω = 2 / (1 + √(1 − θ)) for the plain iteration's rate θ, at most ``cap``."""
    return float(min(cap, 2.0 / (1.0 + np.sqrt(1.0 - plain_rate))))


# checks (of CHECK_EVERY iterations) of monotone decay that re-estimate ω
RAISE_WINDOW = 10


def _raised_relaxation(history: list[float], omega: float) -> float:
    """ω re-estimated from the decay of the error at ω; never lower than ``omega``.

    ``history`` holds the errors checked since ω was set (``omega`` is
    returned while there are fewer than ``RAISE_WINDOW``). Sinkhorn's slowest
    modes set in late: ω from the first 200 iterations (:func:`_relaxation`)
    can be far below the optimum at small ε (71k × 60k tomato4d points: ω =
    1.93, 5,700 iterations from marginal error 1e-2 to 1e-3; re-estimated,
    1.99 and 2,760). Near a fixed point the relaxed iteration's eigenvalues λ
    follow from the plain one's θ by Young's relation (λ + ω − 1)² = λ ω² θ.
    Below the optimal ω the slowest λ is real and the error decays
    monotonically, so λ measured over the last ``RAISE_WINDOW`` checks gives θ
    and the optimal ω = 2 / (1 + √(1 − θ)) (at most ``MAX_ACCELERATED_RELAXATION``). Above it λ is
    complex, of modulus ω − 1, and the error oscillates: no raise. Far from
    the fixed point the relation can promise too much: on a 50k × 180k
    tomato4d problem a raise at marginal error 0.015 diverged, and
    :func:`_relaxation` started again from ω = 1 (1,570 iterations to 1e-2
    instead of 290). Three rules that judge a raise by the decay after it
    were tried and lost more elsewhere than they saved there
    (``docs/benchmarks.md``).
    """
    if len(history) < RAISE_WINDOW:
        return omega
    window = history[-RAISE_WINDOW:]
    if any(later > earlier for earlier, later in itertools.pairwise(window)):
        return omega
    rate = (window[-1] / window[0]) ** (1.0 / ((RAISE_WINDOW - 1) * CHECK_EVERY))
    if not 0 < rate < 1:
        return omega
    plain = (rate + omega - 1.0) ** 2 / (rate * omega**2)
    if not plain < 1:
        return omega
    return max(omega, _optimal_relaxation(plain, MAX_ACCELERATED_RELAXATION))


def _epsilon_stages(largest_cost: float, epsilon: float) -> list[float]:
    """ε-scaling: from about the largest edge cost down to ε by halving."""
    stages = [epsilon]
    while stages[-1] * 2 < largest_cost:
        stages.append(stages[-1] * 2)
    return stages[::-1]


def _segment_logsumexp(
    values: np.ndarray, starts: np.ndarray, segment_of: np.ndarray
) -> np.ndarray:
    """log Σ exp over consecutive segments of ``values``; edge e lies in ``segment_of[e]``."""
    maxima = np.maximum.reduceat(values, starts)
    sums = np.add.reduceat(np.exp(values - maxima[segment_of]), starts)
    return maxima + np.log(sums)
