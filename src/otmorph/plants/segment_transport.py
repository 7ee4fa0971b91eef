"""Transport restricted to matched segments: the point pairs of one scan interval (§4.3.4).

Every segment match of :mod:`otmorph.plants.match` becomes an independent
transport problem between its P points (or the duplicated points of a
virtual growth source) and its Q points, solved on the sparse kNN support.
Its point pairs are the plan's own entries where the plan is basic (an exact
solver's, at most |P| + |Q| − 1 of them), and T̂ = ½ (T′ + T″) where it is
entropic (:func:`otmorph.transport.plan_pairs`). A lost segment needs no
transport: each of its points moves to its own virtual target (on the floor,
or in place to fade). Problems run on a thread pool; results are assembled
in match order, so the output does not depend on the thread count.

Pre-alignment (ours, ``prealign="gaussian"``, the default): before the kNN
support is built, P's points are moved by the closed-form OT map between the
two segments' Gaussian approximations (the Bures–Wasserstein map
x ↦ μ_Q + A (x − μ_P), POT's ``bures_wasserstein_mapping``), so that a
segment that grew, stretched or turned is compared by relative position. A
kNN support on the raw points cannot carry a 20 % stretch of a 1,000-point
stem: only its long feasibility edges can, the exact plan on it cost 128 mm²
against 0.80 after the map, and Sinkhorn stalled at marginal error 6e-3
after 50k iterations against 3.5k iterations to 1e-3 (synthetic shedding,
scans 0 → 1). The pairs keep the original positions.

Coarse guide (``guide="coarse"``, the default; see
:mod:`otmorph.transport._coarse_guide`): the kNN support is taken from P's
points moved by a clustered transport, so mass that must travel farther than
k neighbours still finds its edges; each network-simplex record carries the
certified ``lower_bound`` and ``optimality_gap`` against the optimum over all
pairs.
"""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from otmorph.arrays import product_without_blas
from otmorph.plants.interpolate import PointPairs
from otmorph.transport import (
    GUIDES,
    ThreadShare,
    plan_pairs,
    priced_sinkhorn,
    sparse_network_simplex,
    sparse_sinkhorn,
)

SOLVERS = ("auto", "network_simplex", "sinkhorn", "priced_sinkhorn")
# solver auto: problems with at least this many points (both sides together) go to
# priced_sinkhorn, smaller ones to the network simplex (see resolved_solver)
AUTO_POINTS = 32_000
PREALIGNMENTS = ("gaussian", "none")
# Covariances get this share of their mean variance on the diagonal, so that flat
# leaves and thin stems (rank-deficient covariances) still have a map.
COVARIANCE_REGULARISATION = 1e-3


@dataclass(frozen=True)
class TransportSettings:
    """Solver choice and parameters (config ``plants.<sequence>.transport``)."""

    solver: str = "auto"
    k: int = 15
    epsilon_factor: float = 0.1
    tolerance: float = 1e-3
    max_iterations: int = 50000
    prealign: str = "gaussian"
    guide: str = "coarse"
    coarse_clusters: int = 1000
    pricing_epsilon_factor: float = 0.04
    max_gap: float | None = 0.02
    auto_points: int = AUTO_POINTS

    def __post_init__(self):
        if self.solver not in SOLVERS:
            raise ValueError(f"solver: expected one of {SOLVERS}, received {self.solver!r}")
        if self.auto_points < 1:
            raise ValueError(f"auto_points: expected ≥ 1, received {self.auto_points}")
        if self.prealign not in PREALIGNMENTS:
            raise ValueError(
                f"prealign: expected one of {PREALIGNMENTS}, received {self.prealign!r}"
            )
        if self.guide not in GUIDES:
            raise ValueError(f"guide: expected one of {GUIDES}, received {self.guide!r}")
        if self.coarse_clusters < 1:
            raise ValueError(f"coarse_clusters: expected ≥ 1, received {self.coarse_clusters}")
        if not self.pricing_epsilon_factor > 0:
            raise ValueError(
                f"pricing_epsilon_factor: expected > 0, received {self.pricing_epsilon_factor}"
            )
        if self.max_gap is not None and not self.max_gap >= 0:
            raise ValueError(f"max_gap: expected ≥ 0 or None, received {self.max_gap}")


@dataclass(frozen=True)
class MatchProblem:
    """One segment match as a transport problem.

    Attributes
    ----------
    source_points : (n,) int64
        Indices into P (repeated for a growth source's duplicates).
    target_points : (m,) int64
        Indices into Q; empty for decay.
    decay_target : (n, 3) float64 or None
        The end positions of a lost segment's points.
    fade : bool
    """

    source_points: np.ndarray
    target_points: np.ndarray
    decay_target: np.ndarray | None = None
    fade: bool = False


def transport_matches(
    points_p: np.ndarray,
    points_q: np.ndarray,
    problems: list[MatchProblem],
    settings: TransportSettings,
    threads: int = 1,
    on_done=None,
) -> tuple[PointPairs, list[dict]]:
    """Solve every match's transport and concatenate its point pairs (:func:`plan_pairs`).

    Parameters
    ----------
    points_p, points_q : (n, 3), (m, 3) float64
        The two scans in one frame.
    problems : list of MatchProblem
        In match order; pairs carry their position in this list as ``match``.
    settings : TransportSettings
    threads : int
        Problems solved at once.
    on_done : callable, optional
        Called as ``on_done(match, diagnostics)`` when a problem finishes (progress).

    Returns
    -------
    pairs : PointPairs
    diagnostics : list of dict
        Per match: sizes, solver, cost, pairs, seconds (not in artifacts), and for
        Sinkhorn iterations, marginal error, converged.
    """
    if threads < 1:
        raise ValueError(f"threads: expected ≥ 1, received {threads}")

    # The problems running share the threads: one alone (the evaluation's whole-cloud
    # baseline, or the last of a pair) gets them all from its next Sinkhorn run on.
    share = ThreadShare(threads)

    def solve(number: int):
        started = time.perf_counter()
        with share.solving():
            pairs, record = _solve_one(
                points_p, points_q, problems[number], settings, number, share
            )
        record["seconds"] = time.perf_counter() - started
        if on_done is not None:
            on_done(number, record)
        return pairs, record

    # Largest first (the longest job would otherwise start last and run alone); the
    # results are put back in match order.
    sizes = [len(problem.source_points) + len(problem.target_points) for problem in problems]
    order = sorted(range(len(problems)), key=lambda number: (-sizes[number], number))
    with ThreadPoolExecutor(max_workers=threads) as pool:
        futures = {number: pool.submit(solve, number) for number in order}
        results = [futures[number].result() for number in range(len(problems))]
    return PointPairs.concatenate([pairs for pairs, _ in results]), [r for _, r in results]


def _solve_one(points_p, points_q, problem: MatchProblem, settings, number, threads):
    source = np.asarray(problem.source_points, dtype=np.int64)
    target = np.asarray(problem.target_points, dtype=np.int64)
    if len(source) == 0:
        raise ValueError(f"match {number}: the source side holds no points")
    if problem.decay_target is not None:
        end = np.asarray(problem.decay_target, dtype=np.float64)
        if end.shape != (len(source), 3):
            raise ValueError(
                f"match {number}: decay target expected shape ({len(source)}, 3), "
                f"received {end.shape}"
            )
        pairs = PointPairs(
            points_p[source].copy(),
            end.copy(),
            np.full(len(source), number, dtype=np.int64),
            source,
            np.full(len(source), -1, dtype=np.int64),
            np.full(len(source), problem.fade),
        )
        return pairs, {"match": number, "kind": "decay", "sizes": [len(source), len(source)]}
    if len(target) == 0:
        raise ValueError(f"match {number}: the target side holds no points")
    x, y = points_p[source], points_q[target]
    solver = resolved_solver(settings, len(x), len(y))
    record = {"match": number, "sizes": [len(source), len(target)], "solver": solver}
    moved = gaussian_prealignment(x, y) if settings.prealign == "gaussian" else x
    # the starting support, the same for every solver
    support = {
        "k": settings.k,
        "guide": settings.guide,
        "coarse_clusters": settings.coarse_clusters,
    }
    # and the same Sinkhorn iterations for both entropic solvers
    entropic = {"tol": settings.tolerance, "max_iter": settings.max_iterations, "threads": threads}
    if solver == "network_simplex":
        result = sparse_network_simplex(moved, y, max_gap=settings.max_gap, **support)
        record.update(result.diagnostics)
        record.update(cost=result.cost, marginal_error=result.marginal_error)
        if result.diagnostics["refinement"] == "stopped at max_rounds":
            record["warning"] = (
                f"certified gap to the optimum {result.diagnostics['optimality_gap']:.2%} is "
                "above max_gap "
                f"{settings.max_gap:.2%} after {result.diagnostics['rounds']} solves "
                f"({len(x)} × {len(y)} points, {result.diagnostics['support_edges']} edges)"
            )
    elif solver == "priced_sinkhorn":
        result = priced_sinkhorn(
            moved,
            y,
            epsilon_factor=settings.pricing_epsilon_factor,
            **entropic,
            **support,
            # null: the solver's own target (2 %); it always prices
            **({} if settings.max_gap is None else {"max_gap": settings.max_gap}),
        )
        record.update(result.diagnostics)
        record.update(cost=result.cost, marginal_error=result.marginal_error)
        gap, allowed = result.diagnostics["optimality_gap"], result.diagnostics["max_gap"]
        if not result.diagnostics["converged"]:
            record["warning"] = (
                f"priced Sinkhorn stopped at marginal error {result.marginal_error:.3g} above "
                f"tolerance {settings.tolerance:g} ({len(x)} × {len(y)} points, "
                f"{result.iterations} iterations)"
            )
        elif gap > allowed:
            record["warning"] = (
                f"certified gap to the optimum {gap:.2%} is above max_gap {allowed:.2%} "
                f"after {len(result.diagnostics['epsilon_levels'])} ε levels ({len(x)} × "
                f"{len(y)} points, ε = {result.diagnostics['epsilon']:.3g})"
            )
    else:
        result = sparse_sinkhorn(
            moved,
            y,
            epsilon_factor=settings.epsilon_factor,
            warn=False,  # problems run on threads; the stage logs the message
            **entropic,
            **support,
        )
        record.update(
            cost=result.cost,
            marginal_error=result.marginal_error,
            iterations=result.iterations,
            converged=result.converged,
            epsilon=result.epsilon,
            support_edges=result.diagnostics["support_edges"],
            added_edges=result.diagnostics["added_edges"],
            warning=result.diagnostics.get("message"),
        )
    rounded = plan_pairs(result.plan)
    record["pairs"] = len(rounded.source)
    pairs = PointPairs(
        x[rounded.source],
        y[rounded.target],
        np.full(len(rounded.source), number, dtype=np.int64),
        source[rounded.source],
        target[rounded.target],
        np.zeros(len(rounded.source), dtype=bool),
    )
    return pairs, record


def resolved_solver(settings: TransportSettings, source_points: int, target_points: int) -> str:
    """The solver that takes a problem of these sizes: ``settings.solver``, unless it is auto.

    auto: priced_sinkhorn from ``settings.auto_points`` points (both sides
    together), the network simplex below. The network simplex's pivoting grows
    much faster than linearly with the points and with how far mass moves, and
    with ``max_gap`` (default 2 %) it prices its support and solves again; the
    priced route's Sinkhorn passes grow about linearly with the edges, but its
    certificates and start cost seconds even on small problems. Measured side
    by side at the default ``max_gap`` (2 cores, one thread each;
    ``benchmarks/transport_crossover.py``, ``docs/benchmarks.md``), network
    simplex against priced_sinkhorn on the 18 segment problems of up to 36k
    points of tomato4d's five pairs and the synthetic ``large`` pair:

    - from 32k points (5 problems, 32k–36k) the priced route faster on all
      five, by 2.0–12× (tomato4d days 0 → 1, 8,900 × 24,949 points: 21.1
      against 1.8 s);
    - below (13 problems, 9k–31k) the priced route faster on 7 (by up to
      5.5×), the network simplex on 5 (by up to 10×, three of them where one
      side holds 6–11 times the other's points: 2,636 × 15,812 points, 2.4
      against 23.3 s), one a tie; two of the priced plans there missed 2 %
      (3.1 and 5.4 %).

    Before ``max_gap`` was the default (one network-simplex solve, no pricing),
    the crossover lay above 34k points, at 50k (``docs/benchmarks.md``).
    With ``guide: none`` auto keeps the
    network simplex whatever the size: the priced route's start and its ε
    come from the coarse transport, and without them it prices the raw
    support round after round (tomato4d days 0 → 3 as whole clouds on the raw
    support, the evaluation's baseline: not done after 16 minutes).
    """
    if settings.solver != "auto":
        return settings.solver
    large = source_points + target_points >= settings.auto_points
    return "priced_sinkhorn" if large and settings.guide == "coarse" else "network_simplex"


def solvers_used(records: list[dict], setting: str) -> str:
    """The solvers that ran for ``records`` (per-match records), joined by " + "; ``setting``
    when none ran (every match a decay)."""
    names = sorted({record["solver"] for record in records if "solver" in record})
    return " + ".join(names) if names else setting


def gaussian_prealignment(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """x (n, 3) moved by the Bures–Wasserstein map onto y's Gaussian (mean and covariance).

    A segment of one point, or two point sets without spread, are only translated.
    """
    from ot.gaussian import bures_wasserstein_mapping

    mean_x, mean_y = x.mean(axis=0), y.mean(axis=0)
    covariance_x, covariance_y = _covariance(x - mean_x), _covariance(y - mean_y)
    spread = max(np.trace(covariance_x), np.trace(covariance_y)) / 3
    if len(x) < 2 or len(y) < 2 or not spread > 0:
        return x - mean_x + mean_y
    diagonal = COVARIANCE_REGULARISATION * spread * np.eye(3)
    linear, bias = bures_wasserstein_mapping(
        mean_x, mean_y, covariance_x + diagonal, covariance_y + diagonal
    )
    return product_without_blas(x, np.asarray(linear)) + np.asarray(bias).reshape(3)


def _covariance(centred: np.ndarray) -> np.ndarray:
    """(3, 3) population covariance of centred points, by numpy's pairwise sums (no BLAS)."""
    return (centred[:, :, None] * centred[:, None, :]).mean(axis=0)
