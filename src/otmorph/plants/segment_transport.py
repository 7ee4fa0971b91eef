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
from scipy import sparse

from otmorph.arrays import product_without_blas
from otmorph.plants.interpolate import PointPairs
from otmorph.transport import (
    GUIDES,
    ThreadShare,
    c_transform,
    plan_pairs,
    priced_sinkhorn,
    query_threads,
    relative_gap,
    solve_exact,
    sparse_network_simplex,
    sparse_sinkhorn,
    threads_now,
)

SOLVERS = ("auto", "network_simplex", "sinkhorn", "priced_sinkhorn")
# solver auto: problems with at least this many points (both sides together) go to
# priced_sinkhorn, smaller ones to the network simplex (see resolved_solver)
AUTO_POINTS = 32_000
PREALIGNMENTS = ("gaussian", "none")
# Covariances get this share of their mean variance on the diagonal, so that flat
# leaves and thin stems (rank-deficient covariances) still have a map.
COVARIANCE_REGULARISATION = 1e-3
# μ / λ: the price of a unit of mass crossing between matched groups, as a share of the
# criterion's creation price λ (see transport_matches)
CROSSING_PRICE = 0.5
# group shifts that improve by no more than this share of the largest D_gh have converged
# (rounding, not a cycle)
SHIFT_TOLERANCE = 1e-12
# points of P the best group shifts are found on, where a crossing pays (_best_group_shifts)
SHIFT_SAMPLE = 10_000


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
    crossing_price: float | None = CROSSING_PRICE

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
        if self.crossing_price is not None and not self.crossing_price >= 0:
            raise ValueError(
                f"crossing_price: expected ≥ 0 or None, received {self.crossing_price}"
            )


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
    crossable : bool
        A matched pair of segment groups whose mass may cross to other crossable
        groups at ``crossing_price`` (:func:`transport_matches`).
    """

    source_points: np.ndarray
    target_points: np.ndarray
    decay_target: np.ndarray | None = None
    fade: bool = False
    crossable: bool = False


def transport_matches(
    points_p: np.ndarray,
    points_q: np.ndarray,
    problems: list[MatchProblem],
    settings: TransportSettings,
    threads: int = 1,
    on_done=None,
    crossing_price: float | None = None,
) -> tuple[PointPairs, list[dict]]:
    """Solve every match's transport and concatenate its point pairs (:func:`plan_pairs`).

    With ``crossing_price`` μ, the crossable problems (two or more) form one
    transport problem instead of one each: matched group g gets the mass
    ½ (p_g + q_g) on both sides (p_g, q_g: its shares of the crossable points
    of P and of Q), spread evenly over its points, and mass may move between
    groups at the cost |x − y|² + μ. One wrong pairing then costs μ a unit of
    mass to undo, where alone it cannot be undone at all; μ = ∞ is the
    segment-wise transport. These pairs keep their positions (no
    pre-alignment) and carry their source's match.

    Most matchings need no crossing, and that is decided from the groups
    alone: each is solved by itself first, and its certified dual pair,
    shifted by one constant per group, is a dual of the joint problem
    (:func:`_group_duals`). Where shifts keep it feasible, no crossing pays
    and the groups' plans are the joint problem's solution, certified by
    their own bounds (the shifts cancel, every group holding the same mass
    on both sides). Only otherwise is the joint problem solved, from the
    best shifts (:func:`_best_group_shifts`): the groups enter as extra
    coordinates, the group's one-hot vector times √(μ / 2), which add exactly
    μ to every crossing pair's squared distance, so the solvers and their
    certificates run unchanged (the certificate queries each group apart:
    ``grouped_columns``); the priced route starts from the groups' best
    shifted potentials, on a support holding the pairs the groups' plans use
    besides its kNN edges; the better of its bound and theirs is kept; and
    where its plan costs no less than the groups' own (its ε, its support),
    those are kept, under that bound. Solved whole it
    costs many times the groups' time at scan sizes (tomato4d days 3 → 5,
    180k × 261k points: 715 s against 43 s, and it kept every group's mass).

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
    crossing_price : float, optional
        μ in scan units²; None: every problem alone.

    Returns
    -------
    pairs : PointPairs
    diagnostics : list of dict
        Per match: sizes, solver, cost, pairs, seconds (not in artifacts), and for
        Sinkhorn iterations, marginal error, converged. A crossable match solved
        with the others gets its sizes, solver, pairs and share of the cost
        (the mass it sends, crossings at |x − y|² + μ), and ``crossing``: its mass
        (``mass``), the share of it that stays in its group (``kept``) and its
        transport alone (``alone``, per unit of its mass, as a problem alone
        has it); the first of them also the joint problem's record
        (``transport``: its ``route``, ``"groups alone"`` or ``"one
        transport"``, matches, price, cost, ``cost_alone``, certificate and
        ``groups_lower_bound``, the bound from the groups' potentials,
        the solver figures on the second route, and ``joint``, the joint
        solve's, where it ran and was not kept).
    """
    if threads < 1:
        raise ValueError(f"threads: expected ≥ 1, received {threads}")
    if crossing_price is not None and not crossing_price >= 0:
        raise ValueError(f"crossing_price: expected ≥ 0 or None, received {crossing_price}")
    joint = (
        [number for number, problem in enumerate(problems) if problem.crossable]
        if crossing_price is not None
        else []
    )
    if len(joint) < 2:  # nothing to cross to
        joint = []
    crossing = set(joint)

    # The problems running share the threads: one alone (the evaluation's whole-cloud
    # baseline, or the last of a pair) gets them all from its next Sinkhorn run on.
    share = ThreadShare(threads)

    def solve(number: int):
        started = time.perf_counter()
        with share.solving():
            # a crossable group alone is the joint problem's restriction: raw positions
            prealign = settings.prealign == "gaussian" and number not in crossing
            solved = _solve_one(
                points_p, points_q, problems[number], settings, number, share, prealign
            )
        solved[1]["seconds"] = time.perf_counter() - started
        if on_done is not None and number not in crossing:
            on_done(number, solved[1])
        return solved

    # Largest first (the longest problem would otherwise start last and run alone); the
    # results are put back in match order.
    sizes = [len(problem.source_points) + len(problem.target_points) for problem in problems]
    order = sorted(range(len(problems)), key=lambda number: (-sizes[number], number))
    with ThreadPoolExecutor(max_workers=threads) as pool:
        futures = {number: pool.submit(solve, number) for number in order}
        results = [futures[number].result() for number in range(len(problems))]
    pieces = [pairs for pairs, _, _ in results]
    records = [record for _, record, _ in results]
    if joint:
        started = time.perf_counter()
        alone = {number: results[number] for number in joint}
        with share.solving():
            found_pieces, found_records = _solve_crossing(
                points_p, points_q, problems, alone, crossing_price, settings, share
            )
        spent = time.perf_counter() - started
        for number in joint:
            pieces[number], records[number] = found_pieces[number], found_records[number]
            records[number]["seconds"] = results[number][1]["seconds"] + spent
            if on_done is not None:
                on_done(number, records[number])
    return PointPairs.concatenate(pieces), records


def _solve_crossing(points_p, points_q, problems, alone, price, settings, threads):
    """The crossable problems as one transport at ``price`` a unit of crossing mass.

    ``alone``: each one's (pairs, record, certified dual pair) solved by itself on
    the raw positions, keyed by match number. Returns the pairs and records
    of each of them, keyed by match number.
    """
    joint = sorted(alone)
    sources = [np.asarray(problems[n].source_points, dtype=np.int64) for n in joint]
    targets = [np.asarray(problems[n].target_points, dtype=np.int64) for n in joint]
    sizes_p = np.array([len(source) for source in sources])
    sizes_q = np.array([len(target) for target in targets])
    group_mass = 0.5 * (sizes_p / sizes_p.sum() + sizes_q / sizes_q.sum())
    alone_records = {  # without their seconds: records go into artifacts
        number: {key: value for key, value in alone[number][1].items() if key != "seconds"}
        for number in joint
    }
    own_costs = np.array([alone_records[number]["cost"] for number in joint])
    cost_alone = float(np.sum(group_mass * own_costs))
    summary = {
        "crossing": {"price": float(price), "matches": [int(n) for n in joint]},
        "cost_alone": cost_alone,
    }
    potentials = [alone[number][2] for number in joint]
    upper = [alone_records[n].get("upper_bound", alone_records[n]["cost"]) for n in joint]
    upper_alone = float(np.sum(group_mass * np.array(upper)))
    duals = None
    if all(potential is not None for potential in potentials):
        with query_threads(threads_now(threads)):
            duals = _group_duals(
                [points_p[source] for source in sources],
                [points_q[target] for target in targets],
                potentials,
                group_mass,
                price,
            )
        summary["groups_lower_bound"] = duals.lower_bound
        if not duals.crossing_pays:
            # the groups' plans solve the joint problem, certified by their own bounds
            record = {
                "route": "groups alone",
                "cost": cost_alone,
                "lower_bound": duals.lower_bound,
                "upper_bound": upper_alone,
                **summary,
            }
            return _groups_alone(alone, alone_records, joint, group_mass, record)

    group_p = np.repeat(np.arange(len(joint)), sizes_p)
    group_q = np.repeat(np.arange(len(joint)), sizes_q)
    a = (group_mass / sizes_p)[group_p]
    b = (group_mass / sizes_q)[group_q]
    lift = np.sqrt(price / 2) * np.eye(len(joint))
    source, target = np.concatenate(sources), np.concatenate(targets)
    x = np.hstack([points_p[source], lift[group_p]])
    y = np.hstack([points_q[target], lift[group_q]])
    start = None if duals is None else duals.start  # the groups' best joint dual
    # and the pairs the groups' plans use: the start's tight pairs, which the joint kNN
    # support (guided by a coarse plan that may cross) need not hold
    places_p = np.full(len(points_p), -1, dtype=np.int64)
    places_q = np.full(len(points_q), -1, dtype=np.int64)
    places_p[source], places_q[target] = np.arange(len(source)), np.arange(len(target))
    used = [alone[number][0] for number in joint]
    pairs = (
        np.concatenate([places_p[piece.source_point] for piece in used]),
        np.concatenate([places_q[piece.target_point] for piece in used]),
    )
    record, plan, _ = _solve_cloud(x, y, a, b, settings, threads, len(joint), start, pairs)
    # the better of the joint solve's bound and the groups'
    lower = record.get("lower_bound")
    if duals is not None and (lower is None or duals.lower_bound > lower):
        lower = duals.lower_bound
    record = {"route": "one transport", **record, **summary}
    if record.get("upper_bound", record["cost"]) >= upper_alone:
        # the joint solve found no cheaper plan than the groups' own (its ε, its support):
        # they are kept, under the better bound
        kept_record = {
            "route": "groups alone",
            "cost": cost_alone,
            "lower_bound": lower,
            "upper_bound": upper_alone,
            **summary,
            "joint": {key: value for key, value in record.items() if key not in summary},
        }
        return _groups_alone(alone, alone_records, joint, group_mass, kept_record)
    if lower is not None:
        record["lower_bound"] = lower
        record["optimality_gap"] = relative_gap(record.get("upper_bound", record["cost"]), lower)
    rounded = plan_pairs(plan)
    record["pairs"] = len(rounded.source)
    entries = sparse.coo_matrix(plan)
    sender = group_p[entries.row]
    # each group's share of the cost: the mass it sends, at |x − y|² (+ μ where it crosses)
    costs = np.sum((x[entries.row] - y[entries.col]) ** 2, axis=1) * entries.data
    cost = np.bincount(sender, costs, len(joint))
    kept = np.bincount(sender, entries.data * (sender == group_q[entries.col]), len(joint))
    sent = np.bincount(sender, entries.data, len(joint))
    rows_group = group_p[rounded.source]
    pieces, records = {}, {}
    for index, number in enumerate(joint):
        chosen = np.flatnonzero(rows_group == index)
        senders, receivers = source[rounded.source[chosen]], target[rounded.target[chosen]]
        pieces[number] = _transported_pairs(points_p, points_q, senders, receivers, number)
        records[number] = {
            "match": number,
            "sizes": [int(sizes_p[index]), int(sizes_q[index])],
            "solver": record["solver"],
            "cost": float(cost[index]),
            "pairs": len(chosen),
            "crossing": {
                "mass": float(group_mass[index]),
                "kept": float(kept[index] / sent[index]) if sent[index] > 0 else 1.0,
                "alone": alone_records[number],
            },
        }
    records[joint[0]]["crossing"]["transport"] = record
    return pieces, records


def _groups_alone(alone, alone_records, joint, group_mass, record):
    """The crossable matches' own pairs and records, under the joint ``record``."""
    lower = record["lower_bound"]
    record["optimality_gap"] = None if lower is None else relative_gap(record["upper_bound"], lower)
    pieces, records = {}, {}
    for index, number in enumerate(joint):
        own = alone_records[number]
        pieces[number] = alone[number][0]
        records[number] = {
            "match": number,
            "sizes": own["sizes"],
            "solver": own["solver"],
            "cost": float(group_mass[index] * own["cost"]),
            "pairs": own["pairs"],
            **({"converged": own["converged"]} if "converged" in own else {}),
            "crossing": {"mass": float(group_mass[index]), "kept": 1.0, "alone": own},
        }
    records[joint[0]]["crossing"]["transport"] = record
    return pieces, records


@dataclass(frozen=True)
class _GroupDuals:
    """The joint problem's dual made of the groups' own certified pairs.

    Attributes
    ----------
    lower_bound : float
        A lower bound on the joint optimum: the dual value of ``start``.
    crossing_pays : bool
        Whether the groups' potentials, shifted, cannot be feasible across groups.
    start : ((n,), (m,)) float64
        Joint potentials (F, G), the groups' points concatenated in order, feasible
        for the joint problem.
    """

    lower_bound: float
    crossing_pays: bool
    start: tuple[np.ndarray, np.ndarray]


def _group_duals(clouds_p, clouds_q, potentials, group_mass, price) -> _GroupDuals:
    """The joint dual made of the groups' potentials, each group's shifted by a constant.

    Group g's certified pair (f_g, g_g) is dual feasible within it; with α_ig
    = f_i in i's own group and α_ik = μ + min over j in Q_k of |x_i − y_j|²
    − g_j across (one c-transform each), the shifted pair (F, G) = (min over
    groups k of α_ik + c_k, g_g − c_g) is feasible for the joint problem, of
    value Σ_i a_i min_k (α_ik + c_k) − Σ_k m_k c_k + Σ_k m_k mean g_k.

    Shifts that keep every point in its own group exist iff c_g − c_h ≤
    D_gh = min over i in g of α_ih − f_i for all g, h: difference
    constraints, met by shortest paths unless D closes a negative cycle
    (Bellman–Ford on the G groups). Then no crossing pays, and the value is
    the groups' own bounds. Otherwise the best shifts maximise the value, a
    concave function of the G shifts (:func:`_best_group_shifts`); any
    shifts give a feasible pair, so the value is a bound whatever they are.
    """
    count = len(clouds_p)
    sizes = np.array([len(x) for x in clouds_p])
    costs = np.empty((int(sizes.sum()), count))
    offsets = np.concatenate([[0], np.cumsum(sizes)])
    least = np.zeros((count, count))
    for source, (x, (f, _)) in enumerate(zip(clouds_p, potentials, strict=True)):
        rows = slice(offsets[source], offsets[source + 1])
        for target in range(count):
            if target == source:
                costs[rows, target] = f
                continue
            costs[rows, target] = price + c_transform(
                x, clouds_q[target], potentials[target][1], True
            )
            least[source, target] = np.min(costs[rows, target] - f)
    masses = np.repeat(group_mass / sizes, sizes)
    sizes_q = np.array([len(g) for _, g in potentials])
    masses_q = np.repeat(group_mass / sizes_q, sizes_q)
    shifts = _feasible_shifts(least)
    if shifts is not None:  # F = f + c: the shifts cancel in the value
        inner = np.concatenate(
            [f + shift for (f, _), shift in zip(potentials, shifts, strict=True)]
        )
        crossing = False
    else:
        shifts = _best_group_shifts(costs, masses, group_mass)
        inner = np.min(costs + shifts, axis=1)
        crossing = True
    outer = np.concatenate([g - shift for (_, g), shift in zip(potentials, shifts, strict=True)])
    # the value of (F, G) itself, summed without BLAS like the solvers' bounds
    bound = float(np.sum(masses * inner) + np.sum(masses_q * outer))
    return _GroupDuals(bound, crossing, (inner, outer))


def _best_group_shifts(costs: np.ndarray, masses: np.ndarray, group_mass: np.ndarray):
    """Shifts c (G,) near the maximum of Σ_i a_i min_k (α_ik + c_k) − Σ_k m_k c_k.

    The maximum is the transport from the points of P (masses a) to the groups
    (masses m) at cost α, by LP duality c = −v (v its dual on the groups).
    Solved exactly over all of P (POT's network simplex on |P| × G) it took
    17–24 s on tomato4d's 50k-point scans (3 groups) and 390 s on 180k points
    and 5 groups, so it is solved on an even stride of at most
    ``SHIFT_SAMPLE`` points (masses renormalised): 0.3–0.5 s there, the
    shifted duals' value within 7e-6 of the exact one
    (``benchmarks/group_shifts.py``).

    Parameters
    ----------
    costs : (n, G) float64
        α.
    masses : (n,) float64
        a, summing to 1.
    group_mass : (G,) float64
        m, summing to 1.

    Returns
    -------
    (G,) float64
        c, in the units of α.
    """
    stride = max(1, -(-len(costs) // SHIFT_SAMPLE))
    rows = np.arange(0, len(costs), stride)
    sampled = masses[rows] / np.sum(masses[rows])
    _, on_groups = solve_exact(sampled, group_mass, costs[rows]).potentials
    return -on_groups


def _feasible_shifts(least: np.ndarray) -> np.ndarray | None:
    """Shifts c with c_g − c_h ≤ least[g, h] for every g ≠ h, or None where D closes a
    negative cycle (Bellman–Ford from a virtual source: the constraint is the edge h → g)."""
    count = len(least)
    shifts = np.zeros(count)
    slack = SHIFT_TOLERANCE * max(float(np.max(np.abs(least))), 1e-300)
    for _ in range(count + 1):
        relaxed = np.minimum(shifts, np.min(shifts[:, None] + least.T, axis=0))
        if not np.any(relaxed < shifts - slack):
            return shifts
        shifts = relaxed
    return None


def _solve_one(points_p, points_q, problem: MatchProblem, settings, number, threads, prealign):
    """One match's pairs, record and the certified dual pair (f, g) of its bound (or None)."""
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
        record = {"match": number, "kind": "decay", "sizes": [len(source), len(source)]}
        return pairs, record, None
    if len(target) == 0:
        raise ValueError(f"match {number}: the target side holds no points")
    x, y = points_p[source], points_q[target]
    moved = gaussian_prealignment(x, y) if prealign else x
    record, plan, potential = _solve_cloud(moved, y, None, None, settings, threads)
    rounded = plan_pairs(plan)
    record = {"match": number, "sizes": [len(source), len(target)], **record}
    record["pairs"] = len(rounded.source)
    pairs = _transported_pairs(
        points_p, points_q, source[rounded.source], target[rounded.target], number
    )
    return pairs, record, potential if not prealign else None


def _transported_pairs(points_p, points_q, sources, targets, number) -> PointPairs:
    """The pairs (P point ``sources[k]`` → Q point ``targets[k]``) of match ``number``."""
    return PointPairs(
        points_p[sources],
        points_q[targets],
        np.full(len(sources), number, dtype=np.int64),
        sources,
        targets,
        np.zeros(len(sources), dtype=bool),
    )


def _solve_cloud(x, y, a, b, settings, threads, grouped_columns=0, start=None, pairs=None):
    """One transport between clouds x and y (masses a, b; None: even) by the settings' solver.

    Returns its record (solver, cost and the solver's figures, a warning where
    the solve fell short), its plan, (n, m) in units of a's total, and the
    certified dual pair (f, g) of its bound (None for plain Sinkhorn).
    ``grouped_columns``: the last columns' group code, ``start``: potentials
    (f, g) for the priced route to start from, ``pairs``: (rows, columns) the
    starting support holds (see :func:`otmorph.transport.priced_sinkhorn`).
    """
    solver = resolved_solver(settings, len(x), len(y))
    record = {"solver": solver}
    # the starting support, the same for every solver
    support = {
        "k": settings.k,
        "guide": settings.guide,
        "coarse_clusters": settings.coarse_clusters,
    }
    # and the same Sinkhorn iterations for both entropic solvers
    entropic = {"tol": settings.tolerance, "max_iter": settings.max_iterations, "threads": threads}
    sizes = f"{len(x)} × {len(y)} points"
    if solver == "network_simplex":
        result = sparse_network_simplex(
            x,
            y,
            a,
            b,
            max_gap=settings.max_gap,
            grouped_columns=grouped_columns,
            support_pairs=pairs,
            **support,
        )
        record.update(result.diagnostics)
        record.update(cost=result.cost, marginal_error=result.marginal_error)
        if result.diagnostics["refinement"] == "stopped at max_rounds":
            record["warning"] = (
                f"certified gap to the optimum {result.diagnostics['optimality_gap']:.2%} is "
                "above max_gap "
                f"{settings.max_gap:.2%} after {result.diagnostics['rounds']} solves "
                f"({sizes}, {result.diagnostics['support_edges']} edges)"
            )
    elif solver == "priced_sinkhorn":
        result = priced_sinkhorn(
            x,
            y,
            a,
            b,
            epsilon_factor=settings.pricing_epsilon_factor,
            grouped_columns=grouped_columns,
            start=start,
            support_pairs=pairs,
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
                f"tolerance {settings.tolerance:g} ({sizes}, {result.iterations} iterations)"
            )
        elif gap > allowed:
            record["warning"] = (
                f"certified gap to the optimum {gap:.2%} is above max_gap {allowed:.2%} "
                f"after {len(result.diagnostics['epsilon_levels'])} ε levels ({sizes}, "
                f"ε = {result.diagnostics['epsilon']:.3g})"
            )
    else:
        result = sparse_sinkhorn(
            x,
            y,
            a,
            b,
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
    potentials = (getattr(result, "potential_x", None), getattr(result, "potential_y", None))
    return record, result.plan, None if potentials[0] is None else potentials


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
