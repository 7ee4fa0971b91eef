"""Quality measures: segmentation against known parts, reconstructions against scans."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree
from scipy.special import comb

from otmorph.arrays import checked_points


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


def nearest_neighbour_statistics(
    reconstruction: np.ndarray, reference: np.ndarray, scale: float = 1.0
) -> dict[str, dict[str, float]]:
    """Nearest-neighbour distances both ways between a reconstruction and a reference cloud.

    The thesis' verification measure (§4.4): for every reconstructed point the
    distance to the nearest reference point, and for every reference point the
    distance to the nearest reconstructed point, multiplied by ``scale`` (the
    factor that maps the sequence into the unit cube).

    Parameters
    ----------
    reconstruction : (k, 3) float64
    reference : (n, 3) float64
    scale : float
        > 0.

    Returns
    -------
    dict
        ``{"reconstruction_to_reference": {"mean", "std", "max"},
        "reference_to_reconstruction": {...}}``.
    """
    reconstruction = checked_points(reconstruction, "reconstruction")
    reference = checked_points(reference, "reference")
    return distance_statistics(
        nearest_distances(reconstruction, reference),
        nearest_distances(reference, reconstruction),
        scale,
    )


def distance_statistics(
    forward: np.ndarray, backward: np.ndarray, scale: float = 1.0
) -> dict[str, dict[str, float]]:
    """:func:`nearest_neighbour_statistics` from distances already measured.

    Parameters
    ----------
    forward : (k,) float64
        Reconstruction → reference distances.
    backward : (n,) float64
        Reference → reconstruction distances.
    scale : float
        > 0.
    """
    if not scale > 0:
        raise ValueError(f"scale: expected > 0, received {scale}")
    return {
        "reconstruction_to_reference": _summary(np.asarray(forward) * scale),
        "reference_to_reconstruction": _summary(np.asarray(backward) * scale),
    }


def nearest_distances(points: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """(k,) distance from each of ``points`` (k, 3) to its nearest point of ``reference``."""
    return cKDTree(reference).query(points, workers=-1)[0]


def _summary(distances: np.ndarray) -> dict[str, float]:
    return {
        "mean": float(distances.mean()),
        "std": float(distances.std()),
        "max": float(distances.max()),
    }
