"""Validation of transport marginals."""

from __future__ import annotations

import numpy as np

WEIGHT_SUM_TOLERANCE = 1e-9


def check_weights(
    a: np.ndarray, b: np.ndarray, tolerance: float = WEIGHT_SUM_TOLERANCE
) -> tuple[np.ndarray, np.ndarray]:
    """Validate two marginals and return them as float64.

    Parameters
    ----------
    a : (n,) array_like
        Source masses, finite and non-negative.
    b : (m,) array_like
        Target masses, finite and non-negative, with the same total as ``a``.
    tolerance : float
        Largest accepted relative difference of the totals.

    Raises
    ------
    ValueError
        Naming the parameter, what was expected and what was found.
    """
    arrays = []
    for name, weights in (("a", a), ("b", b)):
        weights = np.asarray(weights, dtype=np.float64)
        if weights.ndim != 1 or len(weights) == 0:
            raise ValueError(
                f"{name}: expected a non-empty (n,) array, received shape {weights.shape}"
            )
        if not np.isfinite(weights).all():
            raise ValueError(
                f"{name}: weights must be finite; found "
                f"{int((~np.isfinite(weights)).sum())} non-finite values"
            )
        if (weights < 0).any():
            raise ValueError(
                f"{name}: weights must be non-negative; minimum is "
                f"{weights.min():.6g} at index {int(weights.argmin())}"
            )
        if weights.sum() <= 0:
            raise ValueError(f"{name}: weights must have a positive total, found {weights.sum()}")
        arrays.append(weights)
    total_a, total_b = arrays[0].sum(), arrays[1].sum()
    if abs(total_a - total_b) > tolerance * max(total_a, total_b):
        raise ValueError(
            f"a, b: totals must agree to {tolerance:g} relative; found {total_a!r} and {total_b!r}"
        )
    return arrays[0], arrays[1]
