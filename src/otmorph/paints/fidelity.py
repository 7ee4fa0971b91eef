"""How close a reconstructed flake slice is to the original: colour distributions in CIELAB."""

from __future__ import annotations

import numpy as np

from otmorph.paints.color import linear_rgb_to_lab

PROJECTIONS = 64
LIGHTNESS_PERCENTILES = (5, 50, 95, 99)


def sliced_wasserstein(first: np.ndarray, second: np.ndarray, seed: int = 0) -> float:
    """Sliced W2 between two colour samples (k, 3) in CIELAB units (POT, fixed projections)."""
    import ot

    return float(
        ot.sliced_wasserstein_distance(
            np.asarray(first, dtype=np.float64),
            np.asarray(second, dtype=np.float64),
            n_projections=PROJECTIONS,
            seed=seed,
        )
    )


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
