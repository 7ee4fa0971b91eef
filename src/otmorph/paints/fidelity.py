"""How close a reconstructed flake slice is to the original: colour distributions in CIELAB."""

from __future__ import annotations

import numpy as np

from otmorph.arrays import product_without_blas
from otmorph.paints.color import linear_rgb_to_lab

PROJECTIONS = 64
LIGHTNESS_PERCENTILES = (5, 50, 95, 99)


def sliced_wasserstein(first: np.ndarray, second: np.ndarray, seed: int = 0) -> float:
    """Sliced W2 between two equal-size colour samples (k, 3), in CIELAB units.

    SW2² = mean over 64 seeded random directions θ of W2² of the projections,
    and W2² between two equal-size 1-D samples is the mean squared difference
    of their sorted values. Written out for equal sizes because POT's general
    ``sliced_wasserstein_distance`` took 7.7 s at 115k points (this: ~0.5 s).
    """
    first, second = np.asarray(first, dtype=np.float64), np.asarray(second, dtype=np.float64)
    if first.shape != second.shape or first.ndim != 2 or len(first) == 0:
        raise ValueError(
            f"first, second: expected two non-empty (k, d) samples of one size, received "
            f"{first.shape} and {second.shape}"
        )
    directions = np.random.default_rng([seed, 11]).normal(size=(PROJECTIONS, first.shape[1]))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    total = 0.0
    for direction in directions:
        projected = [np.sort(product_without_blas(sample, direction)) for sample in (first, second)]
        total += float(np.mean((projected[0] - projected[1]) ** 2))
    return float(np.sqrt(total / PROJECTIONS))


def slice_fidelity(original: np.ndarray, reconstructed: np.ndarray, seed: int = 0) -> dict:
    """Distribution distance of a reconstruction beside the noise floor of the original.

    The original's pixels are split at random (seeded) into halves A and B:
    ``distance`` is SW(A, half of the reconstruction), ``noise_floor`` is
    SW(A, B), so both compare samples of one size. Lightness L* statistics of
    both images are given too.

    Parameters
    ----------
    original, reconstructed : (h, w, 3) linear RGB
    """
    lab_original = linear_rgb_to_lab(np.asarray(original).reshape(-1, 3))
    lab_reconstructed = linear_rgb_to_lab(np.asarray(reconstructed).reshape(-1, 3))
    rng = np.random.default_rng([seed, 7])
    order = rng.permutation(len(lab_original))
    half = len(order) // 2
    first, second = lab_original[order[:half]], lab_original[order[half : 2 * half]]
    picked = lab_reconstructed[rng.permutation(len(lab_reconstructed))[:half]]
    return {
        "distance": sliced_wasserstein(first, picked, seed),
        "noise_floor": sliced_wasserstein(first, second, seed),
        "lightness_original": _lightness(lab_original[:, 0]),
        "lightness_reconstructed": _lightness(lab_reconstructed[:, 0]),
    }


def _lightness(values: np.ndarray) -> dict:
    summary = {"mean": float(values.mean())}
    for percentile, value in zip(
        LIGHTNESS_PERCENTILES, np.percentile(values, LIGHTNESS_PERCENTILES), strict=True
    ):
        summary[f"p{percentile}"] = float(value)
    return summary
