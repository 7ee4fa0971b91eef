"""Rounding a transport plan to point pairs (thesis §4.3.4).

T′ holds a 1 at each row's maximum of T, T″ a 1 at each column's maximum;
T̂ = ½ (T′ + T″). Every source and every target point is used at least once,
and there are at most |P| + |Q| pairs. Ties go to the lowest index, so the
result is deterministic.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import sparse


@dataclass(frozen=True)
class RoundedPairs:
    """Point pairs of T̂.

    Attributes
    ----------
    source, target : (k,) int64
        Indices into P and Q, sorted by (source, target).
    weight : (k,) float64
        ½ for a pair that is a row maximum or a column maximum, 1 for both.
    """

    source: np.ndarray
    target: np.ndarray
    weight: np.ndarray


def round_plan(plan) -> RoundedPairs:
    """Round a dense or ``scipy.sparse`` plan (n, m) to T̂ = ½ (T′ + T″).

    Raises
    ------
    ValueError
        When a row or a column of the plan holds no positive entry (that point
        would be dropped), naming how many and the first.
    """
    matrix = sparse.csr_matrix(plan, dtype=np.float64)
    if matrix.ndim != 2 or 0 in matrix.shape:
        raise ValueError(f"plan: expected a non-empty (n, m) matrix, received {matrix.shape}")
    if matrix.nnz and matrix.data.min() < 0:
        raise ValueError("plan: entries must be non-negative")
    rows = _argmax_per_row(matrix)
    columns = _argmax_per_row(matrix.T.tocsr())
    for name, best in (("rows", rows), ("columns", columns)):
        empty = np.flatnonzero(best < 0)
        if len(empty):
            raise ValueError(
                f"plan: {len(empty)} {name} hold no mass (first: {empty[0]}); "
                "every point must be transported"
            )
    source = np.concatenate([np.arange(matrix.shape[0]), columns])
    target = np.concatenate([rows, np.arange(matrix.shape[1])])
    pairs, counts = np.unique(np.stack([source, target], axis=1), axis=0, return_counts=True)
    return RoundedPairs(
        pairs[:, 0].astype(np.int64), pairs[:, 1].astype(np.int64), 0.5 * counts.astype(np.float64)
    )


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
