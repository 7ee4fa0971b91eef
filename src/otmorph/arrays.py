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
