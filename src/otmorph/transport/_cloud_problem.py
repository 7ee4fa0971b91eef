"""Set-up shared by the point-cloud solvers: checked inputs, Z-order, a support known feasible."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from otmorph.arrays import checked_points
from otmorph.transport._coarse_guide import CoarseTransport, coarse_transport
from otmorph.transport._support import (
    Support,
    knn_support,
    morton_order,
    support_is_feasible,
    with_pairs,
)
from otmorph.transport._weights import check_weights

GUIDES = ("coarse", "none")


class InfeasibleSupportError(ValueError):
    """No plan on the given support can meet both marginals."""


@dataclass(frozen=True)
class CloudProblem:
    """A transport problem between two clouds on a sparse support, in Z-order.

    Attributes
    ----------
    support : Support
        Edges between the *sorted* points.
    a, b : (n,), (m,) float64
        Masses of the sorted points; b rescaled to a's total.
    order_x, order_y : (n,), (m,) int64
        Sorted position → input index (identity for a caller's support).
    x, y : (n, d), (m, d) float64
        The sorted points.
    coarse : CoarseTransport or None
        The coarse transport that guided the support (``guide="coarse"``).
    """

    support: Support
    a: np.ndarray
    b: np.ndarray
    order_x: np.ndarray
    order_y: np.ndarray
    x: np.ndarray
    y: np.ndarray
    coarse: CoarseTransport | None = None


def cloud_problem(
    x,
    y,
    a,
    b,
    k,
    make_feasible,
    cost,
    support=None,
    guide="coarse",
    coarse_clusters=1000,
    support_pairs=None,
) -> CloudProblem:
    """Check the inputs and build (or check) the support; see :func:`sparse_sinkhorn`.

    ``guide="coarse"`` takes the kNN graphs from P's positions moved by the
    coarse transport (:mod:`otmorph.transport._coarse_guide`, at most
    ``coarse_clusters`` clusters a cloud); ``"none"`` from P itself (the
    thesis' support). ``support_pairs``: (rows, columns) in input order that
    the built support holds besides (a warm start's plan).

    Raises
    ------
    ValueError
        Bad points or masses.
    InfeasibleSupportError
        A support that is not feasible by construction and fails the max-flow check,
        or a point without an edge.
    """
    x = checked_points(x, "x", dimensions=None)
    y = checked_points(y, "y", dimensions=None)
    if x.shape[1] != y.shape[1]:
        raise ValueError(f"y: expected {x.shape[1]} columns like x, received {y.shape[1]}")
    if guide not in GUIDES:
        raise ValueError(f"guide: expected one of {GUIDES}, received {guide!r}")
    n, m = len(x), len(y)
    a = np.full(n, 1.0 / n) if a is None else a
    b = np.full(m, 1.0 / m) if b is None else b
    a, b = check_weights(a, b)
    if (a == 0).any() or (b == 0).any():
        raise ValueError("a, b: every point needs a positive mass on the sparse support")
    b = b * (a.sum() / b.sum())
    if support is None and support_pairs is not None:  # checked before the support is built
        rows, columns = (np.asarray(indices, dtype=np.int64) for indices in support_pairs)
        if rows.shape != columns.shape or rows.ndim != 1:
            raise ValueError(
                "support_pairs: expected two index arrays of one shape, received "
                f"{rows.shape} and {columns.shape}"
            )
        if len(rows) and not (
            0 <= rows.min() and rows.max() < n and 0 <= columns.min() and columns.max() < m
        ):
            raise ValueError(f"support_pairs: expected rows in [0, {n}) and columns in [0, {m})")
    # Points sorted along one Z-order curve make the sparse reductions cache friendly
    # (measured 2.2× at 330k points); solvers map the plan back to the input order.
    order_x, order_y = np.arange(n), np.arange(m)
    coarse = positions = None
    if support is None:
        both = np.concatenate([x, y])
        order_x = morton_order(x, both.min(axis=0), both.max(axis=0))
        order_y = morton_order(y, both.min(axis=0), both.max(axis=0))
        a, b = a[order_x], b[order_y]
        x, y = x[order_x], y[order_y]
        if guide == "coarse":
            coarse = coarse_transport(x, y, a, b, coarse_clusters)
            positions = coarse.guided_positions(x)
        support = knn_support(
            x, y, k, a, b, make_feasible=make_feasible, cost=cost, guide=positions
        )
        if support_pairs is not None:
            # input order → the sorted points' positions
            where_x, where_y = np.empty(n, dtype=np.int64), np.empty(m, dtype=np.int64)
            where_x[order_x], where_y[order_y] = np.arange(n), np.arange(m)
            support = with_pairs(support, where_x[rows], where_y[columns], x, y, cost)
    elif support.shape != (n, m):
        raise ValueError(f"support: expected shape ({n}, {m}), received {support.shape}")
    if support.added_edges == 0:  # not feasible by construction (also a caller's support)
        if support_is_feasible(support, a, b) is False:
            raise InfeasibleSupportError(
                f"no plan on the {len(support.rows)}-edge kNN support (k = {k}) meets both "
                f"marginals ({n} × {m} points); use make_feasible=True or a larger k"
            )
    has_edge_p = np.zeros(n, dtype=bool)
    has_edge_q = np.zeros(m, dtype=bool)
    has_edge_p[support.rows] = True
    has_edge_q[support.columns] = True
    if not (has_edge_p.all() and has_edge_q.all()):
        raise InfeasibleSupportError(
            f"{int((~has_edge_p).sum())} points of P and {int((~has_edge_q).sum())} of Q "
            "have no edge in the support"
        )
    return CloudProblem(support, a, b, order_x, order_y, x, y, coarse)
