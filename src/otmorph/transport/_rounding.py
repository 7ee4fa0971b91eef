"""A transport plan's point pairs: its own entries when it is basic, else T̂ (thesis §4.3.4).

T′ holds a 1 at each row's maximum of T, T″ a 1 at each column's maximum;
T̂ = ½ (T′ + T″). Every source and every target point is used at least once,
and there are at most |P| + |Q| pairs. Ties go to the lowest index, so the
result is deterministic.

The thesis rounds because an entropic plan is positive on its whole support,
up to k (|P| + |Q|) entries. A basic plan (what an exact solver returns: at
most |P| + |Q| − 1 positive entries) needs no rounding, and T̂ would drop
entries that carry mass: where |Q| = 1.5 |P|, 40 % of them (a point split
between two partners keeps one path). :func:`plan_pairs` keeps every entry of
a basic plan, the displacement interpolation of the plan itself, and rounds
only denser plans.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import sparse


@dataclass(frozen=True)
class RoundedPairs:
    """Point pairs of a plan (:func:`plan_pairs`) or of T̂ (:func:`round_plan`).

    Attributes
    ----------
    source, target : (k,) int64
        Indices into P and Q, sorted by (source, target).
    weight : (k,) float64
        The pair's entry in the matrix the pairs come from: T̂'s ½ for a row
        maximum or a column maximum, 1 for both; the plan's own mass for the
        entries of a basic plan.
    """

    source: np.ndarray
    target: np.ndarray
    weight: np.ndarray


def plan_pairs(plan) -> RoundedPairs:
    """Every positive entry of a basic plan (≤ n + m − 1 of them); T̂ of a denser one.

    Parameters
    ----------
    plan : (n, m) array or ``scipy.sparse`` matrix, non-negative

    Returns
    -------
    RoundedPairs
        For a basic plan each entry's mass is its weight, so the weights sum to
        the plan's marginals; otherwise :func:`round_plan`'s pairs.

    Raises
    ------
    ValueError
        As :func:`round_plan`: negative entries, or a row or column without mass.
    """
    matrix = _checked_plan(plan)
    if np.count_nonzero(matrix.data > 0) > matrix.shape[0] + matrix.shape[1] - 1:
        return _t_hat(matrix)
    _used_rows_and_columns(matrix)
    entries = matrix.tocoo()
    positive = entries.data > 0
    rows, columns = entries.row[positive], entries.col[positive]
    order = np.lexsort((columns, rows))
    return RoundedPairs(
        rows[order].astype(np.int64),
        columns[order].astype(np.int64),
        entries.data[positive][order].astype(np.float64),
    )


def round_plan(plan) -> RoundedPairs:
    """Round a dense or ``scipy.sparse`` plan (n, m) to T̂ = ½ (T′ + T″).

    Raises
    ------
    ValueError
        When a row or a column of the plan holds no positive entry (that point
        would be dropped), naming how many and the first.
    """
    return _t_hat(_checked_plan(plan))


def _t_hat(matrix: sparse.csr_matrix) -> RoundedPairs:
    """T̂ of a plan that :func:`_checked_plan` has made."""
    rows, columns = _used_rows_and_columns(matrix)
    source = np.concatenate([np.arange(matrix.shape[0]), columns])
    target = np.concatenate([rows, np.arange(matrix.shape[1])])
    pairs, counts = np.unique(np.stack([source, target], axis=1), axis=0, return_counts=True)
    return RoundedPairs(
        pairs[:, 0].astype(np.int64), pairs[:, 1].astype(np.int64), 0.5 * counts.astype(np.float64)
    )


def _checked_plan(plan) -> sparse.csr_matrix:
    matrix = sparse.csr_matrix(plan, dtype=np.float64, copy=True)
    matrix.sum_duplicates()  # an entry given twice is one pair
    if matrix.ndim != 2 or 0 in matrix.shape:
        raise ValueError(f"plan: expected a non-empty (n, m) matrix, received {matrix.shape}")
    if matrix.nnz and matrix.data.min() < 0:
        raise ValueError("plan: entries must be non-negative")
    return matrix


def _used_rows_and_columns(matrix: sparse.csr_matrix) -> tuple[np.ndarray, np.ndarray]:
    """Each row's and each column's largest entry; ValueError naming any that holds no mass."""
    rows = _argmax_per_row(matrix)
    columns = _argmax_per_row(matrix.T.tocsr())
    for name, best in (("rows", rows), ("columns", columns)):
        empty = np.flatnonzero(best < 0)
        if len(empty):
            raise ValueError(
                f"plan: {len(empty)} {name} hold no mass (first: {empty[0]}); "
                "every point must be transported"
            )
    return rows, columns


def _argmax_per_row(matrix: sparse.csr_matrix) -> np.ndarray:
    """Column of each row's largest positive entry (lowest column on ties); -1 if none."""
    n = matrix.shape[0]
    row_of = np.repeat(np.arange(n), np.diff(matrix.indptr))
    row_max = np.full(n, -np.inf)
    np.maximum.at(row_max, row_of, matrix.data)
    is_best = (matrix.data == row_max[row_of]) & (matrix.data > 0)
    best = np.full(n, np.iinfo(np.int64).max)
    np.minimum.at(best, row_of[is_best], matrix.indices[is_best].astype(np.int64))
    best[best == np.iinfo(np.int64).max] = -1
    return best
