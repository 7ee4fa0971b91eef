"""The sparse support of point-cloud transport (thesis §4.3.4) and its feasibility.

The support holds, for every point of P, its k nearest points of Q and, for
every point of Q, its k nearest points of P — the union of both kNN graphs
(the coefficient-wise minimum of the two cost matrices; a pair in both has
one cost). Built by hand because ``scipy.sparse`` ``minimum`` keeps only the
intersection.

That support is often *infeasible*: no plan on it meets both marginals
(measured: two samplings of one shape at 10k points leave ~1 % of the mass
unplaceable). :func:`knn_support` therefore adds, by default, the edges of
the north-west-corner plan between P and Q both sorted along one shared
Morton (Z-order) curve: a monotone staircase of at most |P| + |Q| − 1 edges
between spatially near points that is itself a feasible plan, so the
augmented support is feasible by construction (+4–7 % edges).
:func:`support_is_feasible` checks any support exactly by maximum flow.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import gcd

import numpy as np
from scipy import sparse
from scipy.sparse.csgraph import maximum_flow
from scipy.spatial import cKDTree

_MORTON_BITS = 16


@dataclass(frozen=True)
class Support:
    """Edges (i, j) with their costs, sorted by (i, j).

    Attributes
    ----------
    rows, columns : (e,) int64
    costs : (e,) float64
    shape : (int, int)
    knn_edges : int
        Edges from the two kNN graphs.
    added_edges : int
        Edges added for feasibility (not already in the kNN graphs).
    """

    rows: np.ndarray
    columns: np.ndarray
    costs: np.ndarray
    shape: tuple[int, int]
    knn_edges: int
    added_edges: int


def knn_support(
    x: np.ndarray,
    y: np.ndarray,
    k: int = 15,
    a: np.ndarray | None = None,
    b: np.ndarray | None = None,
    make_feasible: bool = True,
    cost: str = "sqeuclidean",
    guide: np.ndarray | None = None,
) -> Support:
    """Union of the kNN graphs P→Q and Q→P, optionally made feasible.

    Parameters
    ----------
    x : (n, d) float64
    y : (m, d) float64
    k : int
        Neighbours in each direction (thesis default 15).
    a, b : (n,), (m,) float64, optional
        Marginals for the feasibility edges (uniform when omitted).
    make_feasible : bool
        Add the Morton-order north-west-corner edges.
    cost : {"sqeuclidean", "euclidean"}
    guide : (n, d) float64, optional
        Positions of P's points to take the neighbours (and the feasibility
        edges) from, e.g. :func:`~otmorph.transport._coarse_guide.guided_positions`;
        the costs stay those between ``x`` and ``y``.
    """
    n, m = len(x), len(y)
    if k < 1:
        raise ValueError(f"k: expected ≥ 1, received {k}")
    if cost not in ("sqeuclidean", "euclidean"):
        raise ValueError(f"cost: expected 'sqeuclidean' or 'euclidean', received {cost!r}")
    if guide is None:
        guide = x
    elif guide.shape != x.shape:
        raise ValueError(f"guide: expected shape {x.shape} like x, received {guide.shape}")
    k_q, k_p = min(k, m), min(k, n)
    _, to_q = cKDTree(y).query(guide, k=k_q, workers=-1)
    _, to_p = cKDTree(guide).query(y, k=k_p, workers=-1)
    rows = np.concatenate([np.repeat(np.arange(n), k_q), to_p.reshape(-1)])
    columns = np.concatenate([to_q.reshape(-1), np.repeat(np.arange(m), k_p)])
    keys = sorted_unique(rows.astype(np.int64) * m + columns)
    knn_edges = len(keys)
    added = 0
    if make_feasible:
        a = np.full(n, 1.0 / n) if a is None else a
        b = np.full(m, 1.0 / m) if b is None else b
        extra_rows, extra_columns, _ = morton_north_west_corner(guide, y, a, b)
        all_keys = sorted_unique(np.concatenate([keys, extra_rows * m + extra_columns]))
        added = len(all_keys) - knn_edges
        keys = all_keys
    rows, columns = keys // m, keys % m
    squared = np.sum((x[rows] - y[columns]) ** 2, axis=1)
    costs = squared if cost == "sqeuclidean" else np.sqrt(squared)
    return Support(rows, columns, costs, (n, m), knn_edges, added)


def morton_order(points: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """Indices sorting ``points`` along the Z-order curve of the box [low, high].

    16 bits an axis up to 4 axes; beyond, the 64-bit code's bits shared evenly
    (at least one an axis, the first 64 axes).
    """
    axes = min(points.shape[1], 64)
    bits = max(1, min(_MORTON_BITS, 64 // axes))
    span = np.where(high > low, high - low, 1.0)[:axes]
    cells = np.clip(
        ((points[:, :axes] - low[:axes]) / span * (2**bits - 1)).astype(np.uint64), 0, 2**bits - 1
    )
    code = np.zeros(len(points), dtype=np.uint64)
    for bit in range(bits):
        for axis in range(axes):
            code |= ((cells[:, axis] >> np.uint64(bit)) & np.uint64(1)) << np.uint64(
                bit * axes + axis
            )
    return np.argsort(code, kind="stable")


def morton_north_west_corner(x, y, a, b):
    """The north-west-corner plan between P and Q sorted on one Z-order curve.

    Returns
    -------
    rows, columns : (e,) int64
        Its edges, e ≤ n + m − 1.
    masses : (e,) float64
        Their masses, in units of a's total (Σ = Σ a; b is scaled to it).
    """
    both = np.concatenate([x, y])
    low, high = both.min(axis=0), both.max(axis=0)
    order_p, order_q = morton_order(x, low, high), morton_order(y, low, high)
    cumulative_p = np.cumsum(a[order_p]) / a.sum()
    cumulative_q = np.cumsum(b[order_q]) / b.sum()
    # Merging the two cumulative sums gives the staircase: each breakpoint is one edge.
    breaks = sorted_unique(np.concatenate([cumulative_p[:-1], cumulative_q[:-1]]))
    positions = np.concatenate([[0.0], breaks])
    i = np.minimum(np.searchsorted(cumulative_p, positions, side="right"), len(x) - 1)
    j = np.minimum(np.searchsorted(cumulative_q, positions, side="right"), len(y) - 1)
    masses = np.diff(np.append(positions, 1.0)) * a.sum()
    return order_p[i].astype(np.int64), order_q[j].astype(np.int64), masses


def sorted_unique(values: np.ndarray) -> np.ndarray:
    """``np.unique`` by sorting (numpy 2.4's hash-based unique took 2.6 of 3.9 s at 100k).

    Also behind ``union1d``, ``setdiff1d`` and ``unique(axis=0)``: measured in
    the pricing of a 50k × 180k tomato4d problem, those took 134 of 479 s.
    """
    values = np.sort(values)
    keep = np.ones(len(values), dtype=bool)
    keep[1:] = values[1:] != values[:-1]
    return values[keep]


def with_pairs(
    support: Support,
    rows: np.ndarray,
    columns: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    cost: str = "sqeuclidean",
) -> Support:
    """``support`` with those of the pairs (rows[e], columns[e]) it lacks, still sorted by (i, j).

    Parameters
    ----------
    support : Support
    rows, columns : (e,) int64
        Candidate pairs, in any order, repeats allowed.
    x : (n, d) float64
    y : (m, d) float64
        The points ``support`` joins, for the new edges' costs.
    cost : {"sqeuclidean", "euclidean"}

    Returns
    -------
    Support
        ``support`` itself when every pair is already in it; otherwise a new
        one whose old edges keep their costs.
    """
    m = support.shape[1]
    keys = support.rows * m + support.columns  # sorted: the support's own order
    candidates = sorted_unique(np.asarray(rows, dtype=np.int64) * m + columns)
    places = np.searchsorted(keys, candidates)
    present = places < len(keys)
    present[present] = keys[places[present]] == candidates[present]
    fresh, places = candidates[~present], places[~present]
    if len(fresh) == 0:
        return support
    fresh_rows, fresh_columns = fresh // m, fresh % m
    squared = np.sum((x[fresh_rows] - y[fresh_columns]) ** 2, axis=1)
    fresh_costs = squared if cost == "sqeuclidean" else np.sqrt(squared)
    # inserting at the sorted places keeps the (i, j) order without sorting again
    return Support(
        np.insert(support.rows, places, fresh_rows),
        np.insert(support.columns, places, fresh_columns),
        np.insert(support.costs, places, fresh_costs),
        support.shape,
        support.knn_edges,
        support.added_edges,
    )


def support_is_feasible(support: Support, a: np.ndarray, b: np.ndarray) -> bool | None:
    """Whether a plan on ``support`` can meet marginals ``a`` and ``b``, by maximum flow.

    Exact for marginals that are integer multiples of a common unit (uniform
    weights, say); returns None when they are not, or when the scaled
    capacities exceed 32 bits, so that no check is claimed that was not made.
    """
    n, m = support.shape
    units = _integer_units(a, b)
    if units is None:
        return None
    capacity_a, capacity_b = units
    total = int(capacity_a.sum())
    if total >= 2**31 - 1:
        return None
    source, sink = n + m, n + m + 1
    rows = np.concatenate([np.full(n, source), support.rows, n + np.arange(m)])
    columns = np.concatenate([np.arange(n), n + support.columns, np.full(m, sink)])
    capacities = np.concatenate([capacity_a, np.full(len(support.rows), total), capacity_b])
    graph = sparse.csr_matrix(
        (capacities.astype(np.int32), (rows, columns)), shape=(n + m + 2, n + m + 2)
    )
    return int(maximum_flow(graph, source, sink).flow_value) == total


def _integer_units(a, b):
    """Integer capacities proportional to a and b, if the weights are uniform on each side."""
    n, m = len(a), len(b)
    if not (np.allclose(a, a[0], rtol=1e-12, atol=0) and np.allclose(b, b[0], rtol=1e-12, atol=0)):
        return None
    common = gcd(n, m)
    return np.full(n, m // common, dtype=np.int64), np.full(m, n // common, dtype=np.int64)
