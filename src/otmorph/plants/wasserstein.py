"""2-Wasserstein distance between point sets with uniform masses (thesis Eq. 4.1).

Exact by POT's network simplex on the squared-Euclidean cost when both sets
have at most ``max_points`` points. Larger sets are *quantised* on one shared
voxel grid: each set becomes the weighted measure of its occupied cells'
centroids (mass = share of points), with the cell size grown until neither
set occupies more than ``max_points`` cells; the exact W2 between the two
quantised measures is returned. By the triangle inequality the error is at
most W2(P, P_q) + W2(Q, Q_q) ≤ 2 · (√3 / 2) · h for cell size h; the bound
is reported with every result, and the measured error against the exact
value is in ``tests/plants/test_wasserstein.py`` and the benchmarks.
Deterministic: no random subsampling.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import ot

from otmorph.arrays import checked_points
from otmorph.plants.voxels import cell_keys, voxel_centroids

DEFAULT_MAX_POINTS = 400


@dataclass(frozen=True)
class WassersteinResult:
    """W2 distance and how it was computed.

    Attributes
    ----------
    distance : float
        W2 in the points' units.
    exact : bool
        True when no quantisation was needed.
    cell_size : float
        Voxel size of the quantisation (0 when exact).
    error_bound : float
        Upper bound of |distance − exact W2| (0 when exact).
    """

    distance: float
    exact: bool
    cell_size: float
    error_bound: float


def wasserstein2(
    first: np.ndarray, second: np.ndarray, max_points: int = DEFAULT_MAX_POINTS
) -> WassersteinResult:
    """W2 distance between two point sets, each with uniform masses.

    Parameters
    ----------
    first : (n, 3) float64
    second : (m, 3) float64
    max_points : int
        Largest support solved exactly; larger sets are quantised to at most
        this many cells each.
    """
    first, second = checked_points(first, "first"), checked_points(second, "second")
    if max_points < 1:
        raise ValueError(f"max_points: expected ≥ 1, received {max_points}")
    if len(first) <= max_points and len(second) <= max_points:
        return WassersteinResult(_exact(first, None, second, None), True, 0.0, 0.0)
    both = np.concatenate([first, second])
    origin = both.min(axis=0)
    extent = float(np.max(both.max(axis=0) - origin)) or 1.0

    # The finest grid (steps of 1.25) on which neither set occupies more than max_points cells;
    # the search starts at the size that suits a surface and walks down or up from there.
    def occupied(cell):
        return max(_cell_count(first, origin, cell), _cell_count(second, origin, cell))

    cell = extent / np.sqrt(max_points)
    if occupied(cell) <= max_points:
        while cell > extent / max_points and occupied(cell / 1.25) <= max_points:
            cell /= 1.25
    else:
        while occupied(cell) > max_points:
            cell *= 1.25
    support_first, mass_first = _quantise(first, origin, cell)
    support_second, mass_second = _quantise(second, origin, cell)
    distance = _exact(support_first, mass_first, support_second, mass_second)
    return WassersteinResult(distance, False, float(cell), float(np.sqrt(3.0) * cell))


def _cell_count(points, origin, cell) -> int:
    return len(np.unique(cell_keys(points, cell, origin)))


def _quantise(points, origin, cell):
    centroids, _, counts = voxel_centroids(points, cell, origin)
    return centroids, counts / len(points)


def _exact(first, first_mass, second, second_mass) -> float:
    if first_mass is None:
        first_mass = np.full(len(first), 1.0 / len(first))
    if second_mass is None:
        second_mass = np.full(len(second), 1.0 / len(second))
    cost = ot.dist(first, second, metric="sqeuclidean")
    value = ot.emd2(first_mass, second_mass, cost, numItermax=10_000_000)
    return float(np.sqrt(max(value, 0.0)))
