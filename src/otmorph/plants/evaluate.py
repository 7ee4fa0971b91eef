"""Measures of segmentation and matching quality against known truth."""

from __future__ import annotations

import numpy as np
from scipy.special import comb


def adjusted_rand_index(truth: np.ndarray, predicted: np.ndarray) -> float:
    """Adjusted Rand index (Hubert & Arabie) between two labelings of the same points.

    1 for identical partitions (up to renaming), about 0 for random ones.

    Parameters
    ----------
    truth, predicted : (n,) int
    """
    truth, predicted = np.asarray(truth), np.asarray(predicted)
    if truth.shape != predicted.shape or truth.ndim != 1:
        raise ValueError(
            f"truth, predicted: expected two (n,) arrays, received {truth.shape} and "
            f"{predicted.shape}"
        )
    _, truth_index = np.unique(truth, return_inverse=True)
    _, predicted_index = np.unique(predicted, return_inverse=True)
    table = np.zeros((truth_index.max() + 1, predicted_index.max() + 1), dtype=np.int64)
    np.add.at(table, (truth_index, predicted_index), 1)
    pairs = comb(table, 2).sum()
    rows, columns = comb(table.sum(axis=1), 2).sum(), comb(table.sum(axis=0), 2).sum()
    expected = rows * columns / comb(len(truth), 2)
    maximum = 0.5 * (rows + columns)
    if maximum == expected:
        return 1.0
    return float((pairs - expected) / (maximum - expected))
