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
from otmorph.voxels import cell_keys, voxel_centroids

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

    start = extent / np.sqrt(max_points)

    def cell_of(rung: int) -> float:
        return start * 1.25**rung

    def fits(rung: int) -> bool:
        cell = cell_of(rung)
        return all(_cell_count(points, origin, cell) <= max_points for points in (first, second))

    cell = cell_of(_finest_rung(fits, extent / max_points, cell_of))
    support_first, mass_first = _quantise(first, origin, cell)
    support_second, mass_second = _quantise(second, origin, cell)
    distance = _exact(support_first, mass_first, support_second, mass_second)
    return WassersteinResult(distance, False, float(cell), float(np.sqrt(3.0) * cell))


class GroupDistances:
    """W2 between many point groups of two fixed scans, each group quantised once per grid.

    The segment matching compares the same groups with many partners. Here
    every grid is one of a ladder shared by the whole scan pair (origin at
    the pair's minimum, cells (extent / √max_points) · 1.25^k), so a group's
    cell counts and quantised measure are computed once per rung and kept;
    the rung of a pair is the finest on which both groups fit, as in
    :func:`wasserstein2` (whose grids are the pair's own, so the two differ
    within the same error bound).

    Parameters
    ----------
    points : tuple of (n, 3), (m, 3) float64
        The two scans.
    max_points : int
        As in :func:`wasserstein2`.
    """

    def __init__(self, points, max_points: int = DEFAULT_MAX_POINTS):
        if max_points < 1:
            raise ValueError(f"max_points: expected ≥ 1, received {max_points}")
        self.points = tuple(checked_points(p, f"points[{i}]") for i, p in enumerate(points))
        both = np.concatenate(self.points)
        self.origin = both.min(axis=0)
        self.extent = float(np.max(both.max(axis=0) - self.origin)) or 1.0
        self.max_points = max_points
        self.start = self.extent / np.sqrt(max_points)
        self._counts: dict = {}
        self._measures: dict = {}

    def distance(self, groups, indices) -> WassersteinResult:
        """W2 between group ``groups[0]`` of scan P and ``groups[1]`` of scan Q.

        ``groups`` are hashable names of the groups (kept as cache keys),
        ``indices`` their (k,) point indices into each scan.
        """
        sets = [self.points[side][indices[side]] for side in (0, 1)]
        if all(len(points) <= self.max_points for points in sets):
            return WassersteinResult(_exact(sets[0], None, sets[1], None), True, 0.0, 0.0)

        def count(side, rung):
            key = (side, groups[side], rung)
            if key not in self._counts:
                self._counts[key] = _cell_count(sets[side], self.origin, self._cell(rung))
            return self._counts[key]

        def fits(rung) -> bool:
            return all(count(side, rung) <= self.max_points for side in (0, 1))

        rung = _finest_rung(fits, self.extent / self.max_points, self._cell)
        cell = self._cell(rung)
        measures = []
        for side in (0, 1):
            key = (side, groups[side], rung)
            if key not in self._measures:
                self._measures[key] = _quantise(sets[side], self.origin, cell)
            measures.append(self._measures[key])
        distance = _exact(measures[0][0], measures[0][1], measures[1][0], measures[1][1])
        return WassersteinResult(distance, False, float(cell), float(np.sqrt(3.0) * cell))

    def _cell(self, rung: int) -> float:
        return self.start * 1.25**rung


def _finest_rung(fits, smallest: float, cell_of) -> int:
    """The finest rung k of a ladder of cells ``cell_of(k)`` on which ``fits(k)``.

    The search starts at rung 0 (the size that suits a surface) and walks
    down (not below the cell ``smallest``) or up from there.
    """
    rung = 0
    if fits(0):
        while cell_of(rung) > smallest and fits(rung - 1):
            rung -= 1
    else:
        while not fits(rung):
            rung += 1
    return rung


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
