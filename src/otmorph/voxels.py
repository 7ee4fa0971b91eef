"""Voxel grids over point sets: cell keys and cell centroids (plants and transport)."""

from __future__ import annotations

import numpy as np


def cell_keys(points: np.ndarray, cell: float, origin: np.ndarray | None = None) -> np.ndarray:
    """(n,) int64: the grid cell of every point as one flat index (cheap to sort and compare).

    Parameters
    ----------
    points : (n, d) float64
    cell : float
        Edge length of a cell, in the points' units.
    origin : (d,) float64, optional
        Corner of the grid; defaults to the points' minimum.
    """
    if not cell > 0:
        raise ValueError(f"cell: expected a positive size, received {cell}")
    origin = points.min(axis=0) if origin is None else origin
    indices = np.floor((points - origin) / cell).astype(np.int64)
    dims = indices.max(axis=0) + 1
    if np.prod(dims.astype(np.float64)) >= 2.0**62:  # more cells than one int64 can number
        _, ranks = np.unique(indices, axis=0, return_inverse=True)
        return ranks.reshape(-1)
    # i_0 + dims_0 (i_1 + dims_1 (i_2 + …)): the first axis varies fastest
    keys = indices[:, -1]
    for axis in range(indices.shape[1] - 2, -1, -1):
        keys = indices[:, axis] + dims[axis] * keys
    return keys


def voxel_centroids(
    points: np.ndarray, cell: float, origin: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Centroids of the occupied cells, in order of their keys.

    Returns
    -------
    centroids : (c, 3) float64
    cell_of_point : (n,) int64
        Index into ``centroids`` of every point's cell.
    counts : (c,) int64
        Points per cell.
    """
    _, cell_of_point, counts = np.unique(
        cell_keys(points, cell, origin), return_inverse=True, return_counts=True
    )
    cell_of_point = cell_of_point.ravel()
    centroids = np.stack(
        [np.bincount(cell_of_point, points[:, axis]) / counts for axis in range(3)], axis=1
    )
    return centroids, cell_of_point, counts
