"""Boundary checks of array arguments shared by the algorithm modules."""

from __future__ import annotations

import numpy as np


def checked_points(points, name: str, minimum: int = 1, dimensions: int | None = 3) -> np.ndarray:
    """``points`` as a float64 (n, d) array, or a ValueError naming ``name``.

    Parameters
    ----------
    points : array_like
    name : str
        The parameter's name, for the message.
    minimum : int
        Fewest points accepted.
    dimensions : int or None
        Required number of columns (None accepts any).
    """
    points = np.asarray(points, dtype=np.float64)
    columns = "d" if dimensions is None else str(dimensions)
    if (
        points.ndim != 2
        or len(points) < max(minimum, 1)
        or (dimensions is not None and points.shape[1] != dimensions)
    ):
        raise ValueError(
            f"{name}: expected a non-empty (n ≥ {max(minimum, 1)}, {columns}) "
            f"array, received shape {points.shape}"
        )
    if not np.isfinite(points).all():
        raise ValueError(f"{name}: coordinates must be finite")
    return points


def random_subsample(points: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
    """At most ``count`` rows of ``points``, drawn without replacement, in their order.

    Parameters
    ----------
    points : (n, d) array
    count : int
    rng : numpy.random.Generator
        Seeded by the caller; not drawn from when ``n ≤ count``.
    """
    if len(points) <= count:
        return points
    return points[np.sort(rng.choice(len(points), count, replace=False))]


def product_without_blas(values: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """``values @ matrix`` for a small inner dimension, written out term by term.

    BLAS splits sums over threads and rounds differently with their number, so
    artifacts computed through it would depend on the machine; the inner
    dimension here is 3, where this costs nothing.

    Parameters
    ----------
    values : (..., k) array
    matrix : (k, j) or (k,) array
    """
    values, matrix = np.asarray(values, dtype=np.float64), np.asarray(matrix, dtype=np.float64)
    if values.shape[-1:] != matrix.shape[:1]:
        raise ValueError(
            f"values: expected a last axis of {matrix.shape[0]} like matrix, received shape "
            f"{values.shape}"
        )
    if matrix.ndim == 1:
        terms = [values[..., k] * matrix[k] for k in range(len(matrix))]
    else:
        terms = [values[..., k : k + 1] * matrix[k] for k in range(len(matrix))]
    result = terms[0]
    for term in terms[1:]:
        result = result + term
    return result
