"""Certified transport at scan sizes: sparse Sinkhorn whose support grows by pricing.

The exact network simplex on the kNN support is super-linear in the edges
(measured here on a 21,091 × 59,852-point tomato4d segment, 1.0M edges: 76 s,
and its plan still cost 1.9 % more than the optimum over all pairs, which the
support lacked). Pricing that support and solving again multiplies the time,
because POT's ``ot.emd`` cannot start from the last solution. Sinkhorn can:
its potentials carry over to a larger support unchanged.

So this route (multiscale Sinkhorn with Schmitzer's shielding):

1. the guided kNN support of :mod:`otmorph.transport._coarse_guide`;
2. a start from the coarse problem's dual: its c-transform to Q's points is
   right down to the clusters' spread, so of the ε-scaling stages only those
   below the spread remain (50k → 180k tomato4d points: 150 iterations to
   1e-2 instead of 1,190 through 9 stages);
3. sparse Sinkhorn (:mod:`otmorph.transport._sinkhorn`, its accelerated
   iterations: ω raised while the error's decay shows it low, carried from
   run to run, absorption without logarithms; the three largest problems
   of tomato4d days 3 → 5, 27k–71k × 60k–101k points, 49–72 s → 28–42 s)
   to the marginal error ``pricing_tol`` at the ε the gap asks for: the certified gap of a
   plan at ε is about d ε per unit mass on d-dimensional clouds, so ε =
   ``max_gap`` × the coarse optimum / (4 × the mass), kept between
   ``epsilon_factor`` × the median edge cost and a sixteenth of that
   (50k → 180k tomato4d points: ε 0.87 instead of 2.11, one ε level
   instead of two, 62 → 34 s);
4. local pricing: around each point's image under the current plan, its
   ``LOCAL_NEIGHBOURS`` nearest points of the other cloud are tried (plain
   k-d tree queries) and the pairs of negative reduced cost C_ij − f_i − g_j
   join the support; Sinkhorn goes on warm while a round adds more than 1 %
   of the edges, each run stopping at the marginal error ``SEARCH_TOL``
   (0.1: the next round's pairs throw the iterate back anyway), and once a
   round settles, on to ``pricing_tol`` and priced once more there;
5. settled locally, the certificate's lower bound (below), whose two
   c-transforms also give every point's globally least reduced-cost
   partner: those pricing below zero join the support (global pricing), and
   a global round adding more than 1 % of the edges goes back to 3. Settled,
   the lower bound is mostly set by ε and moves little in a polish, so where
   the plan's cost already misses ``max_gap`` against it, no polish: ε goes
   down at once, warm; else a run on to the marginal error ``tol`` (the plan
   handed on; it goes straight on with the last run's error checks, so ω is
   estimated as in one run: 16 problems of 32k-169k points, 31,420 -> 30,860
   iterations) gives the upper bound, and where that misses ``max_gap`` the
   polished potentials are certified again. Within ``max_gap`` the solve
   ends; else, settled, what is left is the entropic blur, about
   proportional to ε, and ε is halved as often as the gap seen asks for (at
   least once, not below the sixteenth).

The certificate. Lower bound: the double c-transform bound of g
(:func:`squared_euclidean_lower_bound`), valid over *all* pairs; the best
of all rounds is kept. Upper bound: the cost of a plan that meets both
marginals exactly, made from the Sinkhorn plan by scaling rows and columns
down to their marginals and sending the remaining mass along the Z-order
north-west corner of the deficits. The optimum lies in [lower_bound,
upper_bound]; the gap is (upper − lower) / upper.

Measured: see ``docs/benchmarks.md``. The plan handed on is the Sinkhorn plan
itself (marginal error ≤ ``tol``): its row and column maxima are what
:func:`round_plan` needs, and they are stable from 1e-3.

Written by hand: POT's Sinkhorn solvers are dense, and no library prices a
sparse entropic support.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import sparse
from scipy.spatial import cKDTree

from otmorph.transport._cloud_problem import cloud_problem
from otmorph.transport._dual_bound import (
    PRICING_TOLERANCE,
    certificate,
    query_threads,
    relative_gap,
)
from otmorph.transport._sinkhorn import _epsilon_stages, _Kernel, _run_stages
from otmorph.transport._support import Support, morton_north_west_corner, with_pairs
from otmorph.transport._thread_share import ThreadShare, check_threads, threads_now

MAX_PRICING_ROUNDS = 16
LOCAL_NEIGHBOURS = 8  # points of the other cloud tried around each point's image
# pricing stops when a round adds no more than this share of the support's edges
SETTLED_SHARE = 1e-2
# While local pricing still adds more than SETTLED_SHARE, the runs between its rounds stop at
# this marginal error: each round's new pairs throw the iterate back, so converging further
# first is wasted (16 problems of 32k-169k points: 45,020 -> 31,420 iterations).
SEARCH_TOL = 0.1
# ε is halved while the certified gap exceeds max_gap, down to the first ε / 2**this
MAX_HALVINGS = 4
# The certified gap of a plan at ε, per unit mass, is about d ε on d-dimensional clouds: the
# entropic plan spreads each point's mass by ε / 2 a direction, and the lower bound from its
# potentials falls short by as much. 4 leaves a margin above surfaces (2) and volumes (3).
GAP_PER_EPSILON = 4.0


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
        (Sinkhorn runs, pricing included), ``priced_edges``, ``refinement``
        (why the last ε level ended: ``within max_gap``, ``settled`` (pricing
        over all pairs added ≤ 1 % of the edges), ``no pair prices below
        zero``, ``stopped at max_rounds``, ``not refined`` (``max_rounds=0``)
        or ``not converged`` (``max_iter`` reached)), support sizes,
        ``epsilon``, and per run its edges, iterations and bounds.
    potential_x, potential_y : (n,), (m,) float64
        The certified dual pair (f, g) of ``lower_bound`` (input order): the
        double c-transform of the run's potential whose bound was the best,
        feasible over all pairs, Σ a_i f_i + Σ b_j g_j = ``lower_bound``.
    """

    plan: sparse.csr_matrix
    cost: float
    marginal_error: float
    iterations: int
    diagnostics: dict = field(default_factory=dict)
    potential_x: np.ndarray | None = None
    potential_y: np.ndarray | None = None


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
    threads: int | ThreadShare = 1,
    guide: str = "coarse",
    coarse_clusters: int = 1000,
    grouped_columns: int = 0,
    start: tuple[np.ndarray, np.ndarray] | None = None,
    support_pairs: tuple[np.ndarray, np.ndarray] | None = None,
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
        The largest ε as this multiple of the median edge cost of the starting
        support (squared length units). ε starts at what ``max_gap`` asks for
        (see above), at most this and at least a sixteenth of it, and is halved
        while the gap exceeds ``max_gap``, not below the sixteenth.
    tol : float
        Marginal L1 error of the returned plan.
    pricing_tol : float
        Marginal L1 error at which the potentials are certified and priced over
        all pairs (local pricing searches at ``SEARCH_TOL`` first, where that is
        larger).
    max_gap : float
        The certified gap asked for: it sets the first ε, and while the gap
        exceeds it ε is halved and the problem priced and solved again from
        the same potentials.
    max_rounds : int
        Pricing rounds per ε, at most; 0 solves on the starting support alone (its
        certificate then says what the support lacks).
    max_iter : int
        Sinkhorn iterations per run, at most.
    threads : int or ThreadShare
        Threads for the sparse products (the result does not depend on it); a
        share is asked before each run, so a problem that outlasts the others
        solved beside it takes their threads.
    guide : {"coarse", "none"}
        Starting support from P moved by the coarse transport, or from P itself.
    coarse_clusters : int
        Voxel clusters per cloud of the coarse transport, at most.
    grouped_columns : int
        The last this many columns are a group code (few distinct rows): the
        certificate's transforms query each group apart
        (:func:`otmorph.transport._dual_bound.c_transform`), with the same bound.
    start : ((n,), (m,)) float64, optional
        Potentials (f, g) to start from at the final ε, in input order, instead
        of the coarse problem's dual and its ε stages: a solve of nearly this
        problem (the crossing price's groups, each solved alone).
    support_pairs : ((e,), (e,)) int64, optional
        Pairs (i, j), input order, that the starting support holds besides its
        kNN edges: where the solve that gave ``start`` sends its mass, so that
        the start's tight pairs are there.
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
    if max_iter < 1:
        raise ValueError(f"max_iter: expected ≥ 1, received {max_iter}")
    check_threads(threads)
    problem = cloud_problem(
        x, y, a, b, k, True, "sqeuclidean", None, guide, coarse_clusters, support_pairs
    )
    support, a, b = problem.support, problem.a, problem.b
    n, m = support.shape
    positive = support.costs[support.costs > 0]
    epsilon = epsilon_factor * float(np.median(positive)) if len(positive) else 1.0
    smallest = epsilon / 2**MAX_HALVINGS
    if problem.coarse is not None:
        # ε from the gap asked for: the blur costs about GAP_PER_EPSILON ε of the gap per
        # unit mass, and the coarse optimum estimates the cost the gap is relative to
        wanted = max_gap * problem.coarse.cost / (GAP_PER_EPSILON * float(a.sum()))
        epsilon = min(epsilon, max(wanted, smallest))
    stages = _epsilon_stages(float(support.costs.max()), epsilon)
    f, g = np.zeros(n), np.zeros(m)
    if start is not None:
        start_f, start_g = (np.asarray(values, dtype=np.float64) for values in start)
        if start_f.shape != (n,) or start_g.shape != (m,):
            raise ValueError(
                f"start: expected shapes ({n},) and ({m},), received {start_f.shape} and "
                f"{start_g.shape}"
            )
        f, g, stages = start_f[problem.order_x], start_g[problem.order_y], [epsilon]
    elif problem.coarse is not None:
        # Multiscale: start from the coarse problem's dual, right down to the clusters'
        # spread, so only the ε stages below it remain (50k → 180k tomato4d points:
        # 150 iterations to 1e-2 instead of 1,190 through 9 stages)
        g = problem.coarse.target_potential(problem.y)
        stages = [stage for stage in stages if stage <= max(epsilon, problem.coarse.spread)]
    rounds, levels, iterations, lower = [], [], 0, -np.inf
    certified = None  # the certificate of the best bound so far
    refinement = "not refined"
    x, y = problem.x, problem.y

    def certify(potential_y):
        """The certificate of ``potential_y``, its queries on this solve's share of threads."""
        with query_threads(threads_now(threads)):
            return certificate(x, y, a, b, potential_y, True, grouped_columns)

    trees = None  # the clouds' k-d trees for local pricing, built when first needed
    relaxation = 1.0  # ω, carried from run to run
    while True:  # one ε level
        priced_rounds, level_upper, estimate = 0, None, None
        # local pricing searches at SEARCH_TOL until a round settles, then runs to pricing_tol
        searching = SEARCH_TOL > pricing_tol
        while True:  # pricing rounds at this ε
            run_tol = SEARCH_TOL if searching and priced_rounds < max_rounds else pricing_tol
            run, values = _logged_run(
                support, a, b, f, g, stages, run_tol, max_iter, threads, relaxation
            )
            f, g, iterations = run.f, run.g, iterations + run.iterations
            plan_support = support  # the support ``values`` lives on
            relaxation = run.record["relaxation"]  # the next run goes on from it
            rounds.append(run.record)
            stages = [epsilon]  # later runs start warm
            if run.error > run_tol:
                refinement = "not converged"
                upper = level_upper = feasible_plan_cost(x, y, a, b, support, values)
                break
            if priced_rounds < max_rounds:
                # local pricing first: the pairs near where each point's mass goes now
                slack = PRICING_TOLERANCE * float(np.sum(values * support.costs))
                trees = trees or (cKDTree(x), cKDTree(y))
                local = _local_violations(x, y, trees, f, g, support, values, slack)
                grown = with_pairs(support, *local, x, y)
                added = len(grown.rows) - len(support.rows)
                unsettled = added > SETTLED_SHARE * len(support.rows)
                # a search round that settles keeps its pairs too (16 problems of 32k-169k
                # points: 31,420 iterations with them, 34,720 without), then on to pricing_tol
                if unsettled or run_tol > pricing_tol:
                    rounds[-1]["priced"] = added
                    priced_rounds += 1
                    support, searching = grown, searching and unsettled
                    continue
            # Settled locally (or no rounds left). Certified here, at pricing_tol: settled,
            # the lower bound is mostly set by ε and moves little in the polish (a tomato4d
            # segment: 4.524 before, 4.522 after), and with the plan's cost it says whether
            # this ε can reach max_gap at all. Where it cannot, the polish to tol is skipped
            # and ε goes down (the three largest problems of tomato4d days 3 → 5 were
            # polished at 2 or 3 ε, 800–1,700 iterations each time, for one plan). Taken
            # after fewer iterations the bound can be far lower (whole clouds, first priced at
            # 10 × pricing_tol: 165.0 against 170.5 after the polish), so where the polished
            # plan misses max_gap, its potentials are certified once more.
            bound = certify(g)
            lower, certified = _best(bound, lower, certified)
            estimate = relative_gap(_normalised_cost(support, values, a), lower)
            rounds[-1].update(lower_bound=lower, estimated_gap=estimate)
            # the certificate's minimisers are the globally least reduced-cost pairs
            slack = PRICING_TOLERANCE * float(np.sum(values * support.costs))
            if estimate > max_gap and max_rounds:
                refinement = "stopped at max_rounds"
                if priced_rounds < max_rounds:
                    support, refinement = _global_round(x, y, f, g, bound, slack, support, rounds)
                    priced_rounds += 1
                    if refinement is None:
                        continue
                if epsilon > smallest:  # a later ε polishes; this one cannot reach max_gap
                    break
            # the plan handed on, and the upper bound: polished to tol, straight on from the
            # last run where the support is its own (ω estimated as in one run)
            checks = run.checks if plan_support is support else None
            run, values = _logged_run(
                support, a, b, f, g, stages, tol, max_iter, threads, relaxation, checks
            )
            f, g, iterations = run.f, run.g, iterations + run.iterations
            plan_support = support  # the support ``values`` lives on
            relaxation = run.record["relaxation"]  # the next run goes on from it
            rounds.append(run.record)
            upper = level_upper = feasible_plan_cost(x, y, a, b, support, values)
            if run.error > tol:
                refinement = "not converged"
                break
            if relative_gap(upper, lower) > max_gap:
                bound = certify(g)
                lower, certified = _best(bound, lower, certified)
            rounds[-1].update(lower_bound=lower, upper_bound=upper)
            if relative_gap(upper, lower) <= max_gap:
                refinement = "within max_gap"
                break
            if priced_rounds >= max_rounds:
                refinement = "stopped at max_rounds" if max_rounds else "not refined"
                break
            support, refinement = _global_round(x, y, f, g, bound, slack, support, rounds)
            priced_rounds += 1
            if refinement is None:
                continue
            break
        levels.append(
            {
                "epsilon": float(epsilon),
                "lower_bound": lower,
                "upper_bound": level_upper,  # None: no plan polished at this ε
                "estimated_gap": estimate,
            }
        )
        if refinement in ("within max_gap", "not converged", "not refined"):
            break
        if epsilon <= smallest:
            break
        # what the support lacked is priced in: the entropic blur is what remains, and it is
        # about proportional to ε, so halve ε as often as the gap seen here asks for (at least
        # once) and go on from the same potentials
        seen = estimate if level_upper is None else relative_gap(level_upper, lower)
        epsilon = max(epsilon / 2 ** _halvings(seen, max_gap), smallest)
        stages = [epsilon]
    if refinement == "not converged":  # every other end certified the last potentials
        bound = certify(g)
        lower, certified = _best(bound, lower, certified)
    gap = relative_gap(upper, lower)
    converged = run.error <= tol
    # Pairs priced after the last run (settled at the last ε) are left out: no plan uses them.
    rows, columns, costs = plan_support.rows, plan_support.columns, plan_support.costs
    row_error = np.abs(np.bincount(rows, values, n) - a).sum()
    column_error = np.abs(np.bincount(columns, values, m) - b).sum()
    plan = sparse.csr_matrix(
        (values, (problem.order_x[rows], problem.order_y[columns])), shape=(n, m)
    )
    potential_x, potential_y = np.empty(n), np.empty(m)
    potential_x[problem.order_x] = certified.potential_x
    potential_y[problem.order_y] = certified.potential_y
    return PricedSinkhornResult(
        plan,
        float(np.sum(values * costs)),  # no BLAS: see _sinkhorn
        float(row_error + column_error),
        iterations,
        {
            "support_edges": len(rows),
            "knn_edges": problem.support.knn_edges,
            "added_edges": problem.support.added_edges,
            "priced_edges": int(len(rows) - len(problem.support.rows)),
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
        potential_x,
        potential_y,
    )


def _best(bound, lower: float, certified):
    """The better of the certificate ``bound`` and the best so far (``lower``, ``certified``)."""
    if certified is None or bound.lower_bound > lower:
        return bound.lower_bound, bound
    return lower, certified


def _global_round(x, y, f, g, bound, slack, support: Support, rounds: list[dict]):
    """One round of global pricing: ``support`` with the pairs of ``bound``'s minimisers that
    price below −``slack``, and why the ε level ends (None: it goes on, the round added more
    than ``SETTLED_SHARE`` of the edges). The count added goes to the last run's record.
    """
    grown = with_pairs(support, *_below_zero(x, y, f, g, bound.rows, bound.columns, slack), x, y)
    added = len(grown.rows) - len(support.rows)
    rounds[-1]["priced"] = added
    if added > SETTLED_SHARE * len(grown.rows):
        return grown, None
    return grown, "settled" if added else "no pair prices below zero"


def _halvings(gap: float | None, max_gap: float) -> int:
    """How often to halve ε for a gap proportional to ε to fall from ``gap`` to ``max_gap``."""
    if gap is None or not max_gap > 0 or not gap > max_gap:
        return 1
    return max(1, int(np.ceil(np.log2(gap / max_gap))))


def _normalised_cost(support: Support, values: np.ndarray, a: np.ndarray) -> float:
    """The cost of the plan ``values`` scaled to the mass of ``a``: its cost, not yet a bound."""
    mass = float(np.sum(values))
    return float(np.sum(values * support.costs)) * float(a.sum()) / mass if mass > 0 else 0.0


def feasible_plan_cost(x, y, a, b, support: Support, values: np.ndarray) -> float:
    """The cost of a plan meeting a and b exactly, made from ``values`` on ``support``.

    Rows, then columns, are scaled down to at most their marginals (Altschuler
    et al. 2017); the mass still missing on each side (the deficits) is sent
    by the cheaper of two plans: the north-west corner of the deficits sorted
    on one Z-order curve, and the exact transport between the deficits'
    voxel clusters (:func:`_clustered_deficit_cost`). Sinkhorn's marginal
    error sits in its slowest, widest modes, so the deficits of one region
    must go to another: the clustered plan sends them there, where the
    Z-order corner went back and forth along the curve (measured on a
    9,196 × 12,237 synthetic segment at marginal error 1e-2: 1.23 against a
    lower bound of 0.54). An upper bound on the optimum over all pairs.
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
        x_short, y_short = x[short_p], y[short_q]
        mass_p, mass_q = deficit_a[short_p], deficit_b[short_q]
        corner_p, corner_q, masses = morton_north_west_corner(x_short, y_short, mass_p, mass_q)
        moved = np.sum((x_short[corner_p] - y_short[corner_q]) ** 2, axis=1)
        corner = float(np.sum(masses * moved))
        cost += min(corner, _clustered_deficit_cost(x_short, y_short, mass_p, mass_q))
    return cost


DEFICIT_CLUSTERS = 1000  # voxel clusters a side for the deficits' transport, at most


def _clustered_deficit_cost(x, y, mass_p, mass_q) -> float:
    """The cost of sending ``mass_p`` on x to ``mass_q`` on y by an exact plan between clusters.

    Between clusters I and J the mass F_IJ of the exact coarse plan is spread
    in proportion to the points' masses; the cost of such a product plan is
    exactly E|x − c|² + E|y − c|² − 2⟨E(x − c), E(y − c)⟩ (masses within I
    and J, any centre c), so the coarse problem's cost matrix is exact and
    its optimum is the plan's cost.
    """
    import ot

    from otmorph.transport._coarse_guide import voxel_clusters

    centre = (np.sum(mass_p[:, None] * x, axis=0) + np.sum(mass_q[:, None] * y, axis=0)) / (
        mass_p.sum() + mass_q.sum()
    )
    x, y = x - centre, y - centre
    sides = []
    for points, masses in ((x, mass_p), (y, mass_q)):
        labels, means, weights = voxel_clusters(points, masses, DEFICIT_CLUSTERS)
        spread = np.bincount(labels, masses * np.sum(points**2, axis=1), len(weights)) / weights
        sides.append((means, weights, spread))
    (means_p, weights_p, spread_p), (means_q, weights_q, spread_q) = sides
    cross = sum(np.outer(means_p[:, axis], means_q[:, axis]) for axis in range(x.shape[1]))
    costs = np.maximum(spread_p[:, None] + spread_q[None, :] - 2 * cross, 0.0)
    weights_q = weights_q * (weights_p.sum() / weights_q.sum())
    plan = ot.emd(weights_p, weights_q, costs, numItermax=10**9)
    return float(np.sum(plan * costs))


@dataclass(frozen=True)
class _LoggedRun:
    f: np.ndarray
    g: np.ndarray
    iterations: int
    error: float
    record: dict  # what the round log keeps of it
    checks: tuple  # its last stage's checked errors, for a run that goes straight on


def _logged_run(support, a, b, f, g, stages, tol, max_iter, threads, relaxation=1.0, checks=None):
    """Sinkhorn on ``support`` from (f, g) through ``stages`` to ``tol``; the run and its plan.

    ``relaxation``: the ω of the run before at the same ε, if any; ``checks``:
    that run's, where this one goes straight on from it on the same support.
    """
    with _Kernel.on_support(support, threads_now(threads)) as kernel:
        run = _run_stages(kernel, a, b, f, g, stages, tol, max_iter, True, relaxation, checks)
    epsilon = stages[-1]
    values = np.exp((run.f[support.rows] + run.g[support.columns] - support.costs) / epsilon)
    record = {
        "epsilon": float(epsilon),
        "tolerance": float(tol),
        "edges": len(support.rows),
        "iterations": run.iterations,
        "marginal_error": run.error,
        "relaxation": float(run.stages[-1]["relaxation"]),
    }
    return _LoggedRun(run.f, run.g, run.iterations, run.error, record, run.checks), values


def _local_violations(x, y, trees, f, g, support: Support, values, slack):
    """Pairs of reduced cost below −``slack`` among the near neighbours of each point's image.

    A point's image is where the plan ``values`` sends its mass on average;
    its ``LOCAL_NEIGHBOURS`` nearest points of the other cloud are tried, in
    ``trees`` (x's and y's, built once a solve). Plain
    3-d k-d tree queries: a fraction of the lifted query over all pairs, which
    only the certificate needs.
    """
    n, m = support.shape
    rows, columns = support.rows, support.columns
    row_mass = np.maximum(np.bincount(rows, values, n), 1e-300)
    column_mass = np.maximum(np.bincount(columns, values, m), 1e-300)
    images_x = (
        np.column_stack(
            [np.bincount(rows, values * y[columns, axis], n) for axis in range(y.shape[1])]
        )
        / row_mass[:, None]
    )
    images_y = (
        np.column_stack(
            [np.bincount(columns, values * x[rows, axis], m) for axis in range(x.shape[1])]
        )
        / column_mass[:, None]
    )
    count_q, count_p = min(LOCAL_NEIGHBOURS, m), min(LOCAL_NEIGHBOURS, n)
    tree_x, tree_y = trees
    _, near_q = tree_y.query(images_x, k=count_q, workers=-1)
    _, near_p = tree_x.query(images_y, k=count_p, workers=-1)
    pair_rows = np.concatenate([np.repeat(np.arange(n), count_q), np.reshape(near_p, -1)])
    pair_columns = np.concatenate([np.reshape(near_q, -1), np.repeat(np.arange(m), count_p)])
    return _below_zero(x, y, f, g, pair_rows, pair_columns, slack)


def _below_zero(x, y, f, g, rows, columns, slack):
    """The candidate pairs (``rows``, ``columns``) whose |x_i − y_j|² − f_i − g_j < −``slack``."""
    reduced = np.sum((x[rows] - y[columns]) ** 2, axis=1) - f[rows] - g[columns]
    below = reduced < -slack
    return rows[below], columns[below]
