"""Where each point's mass goes, roughly: the coarse transport that guides the kNN support.

The kNN support of §4.3.4 links each point to its nearest points of the
other cloud. When the two clouds differ by more than a local jitter (a
segment that grew at one end, sampling denser in one part), the optimal plan
moves mass farther than any k nearest neighbours, and the exact plan *on the
support* is far from the optimum: measured on the 36 segment problems of the
synthetic ``large`` pair, the kNN-support plans cost 1.69× the global
optimum in total and up to 5× on single segments (certified by the dual
bound of :mod:`otmorph.transport._dual_bound`), because the mass that the
support cannot carry travels along the long feasibility edges.

Multiscale transport (Mérigot 2011; Schmitzer 2016) fixes this with a coarse
problem first: both clouds are clustered on a voxel grid (at most
``clusters`` occupied cells each, weighted centroids), the coarse problem is
solved exactly (POT's dense ``ot.emd``, a clusters × clusters matrix whatever
the point counts), and every point is moved by its cluster's barycentric
displacement. The kNN graphs are then taken between these *guided* positions
and the other cloud, while the costs stay the true ones. Measured on the same
36 problems: total cost within 0.3 % of the global optimum at k = 15.

Written by hand: POT and scipy offer the coarse solver and the trees, not
the guided support.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import sparse

from otmorph.transport._dual_bound import c_transform
from otmorph.voxels import cell_keys

_COARSE_ITERATIONS = 10**9  # POT's default 1e5 stops early from ~1k clusters
_GRID_TRIES = 12


@dataclass(frozen=True)
class CoarseTransport:
    """The exact transport between the two clouds' voxel clusters.

    Attributes
    ----------
    labels_x : (n,) int64
        Cluster of each point of P.
    centres_x : (c, d) float64
    centres_y : (c', d) float64
        Mass-weighted centroids of the clusters.
    potential_x : (c,) float64
        The coarse problem's optimal dual on P's clusters (u of u_I + v_J ≤
        |x_I − y_J|², tight on the plan); Q's side follows from it by a c-transform.
    barycentres : (c, d) float64
        Where each cluster of P sends its mass on average.
    spread : float
        Mean squared distance of the points to their clusters' centroids (both
        clouds): the scale below which the coarse duals say nothing.
    cost : float
        The coarse problem's optimum Σ F_IJ |x_I − y_J|²: an estimate of the
        points' optimum, not a bound either way (two clusters of one cloud
        against one of an identical cloud cost more than the points' 0). On
        tomato4d days 1 → 3 (1000 clusters) 173.18 against an optimum in
        [171.1, 173.3].
    """

    labels_x: np.ndarray
    centres_x: np.ndarray
    centres_y: np.ndarray
    potential_x: np.ndarray
    barycentres: np.ndarray
    spread: float
    cost: float

    def target_potential(self, y: np.ndarray) -> np.ndarray:
        """A potential on Q's points ``y`` (m, d): the c-transform of the coarse dual on P.

        With every cluster a single point it is the exact problem's optimal dual;
        otherwise it is right to about ``spread``, and a solver started from it
        has only the scales below that left to settle.
        """
        return c_transform(y, self.centres_x, self.potential_x)

    def guided_positions(self, x: np.ndarray) -> np.ndarray:
        """P's points ``x`` each shifted by its cluster's barycentric displacement."""
        return x + (self.barycentres - self.centres_x)[self.labels_x]


def coarse_transport(
    x: np.ndarray, y: np.ndarray, a: np.ndarray, b: np.ndarray, clusters: int = 1000
) -> CoarseTransport:
    """The coarse problem between at most ``clusters`` voxel clusters a cloud, solved exactly.

    Parameters
    ----------
    x : (n, d) float64
        Source points.
    y : (m, d) float64
        Target points.
    a, b : (n,), (m,) float64
        Positive masses with equal sums.
    clusters : int
        Occupied voxels per cloud at most; a cloud with no more points than this
        is its own clustering (then the coarse problem is the exact one).
    """
    import ot

    if clusters < 1:
        raise ValueError(f"clusters: expected ≥ 1, received {clusters}")
    labels_x, centres_x, weights_x = voxel_clusters(x, a, clusters)
    labels_y, centres_y, weights_y = voxel_clusters(y, b, clusters)
    weights_y = weights_y * (weights_x.sum() / weights_y.sum())
    # Squared distances axis by axis and the barycentres by a sparse product: BLAS splits
    # its sums over OPENBLAS_NUM_THREADS (Snakemake sets it to the rule's threads) and
    # rounds with their number; with the crossing price's 3 + G columns the plans moved.
    costs = sum(
        (centres_x[:, axis, None] - centres_y[None, :, axis]) ** 2
        for axis in range(centres_x.shape[1])
    )
    plan, log = ot.emd(weights_x, weights_y, costs, numItermax=_COARSE_ITERATIONS, log=True)
    if log["result_code"] != 1:
        raise RuntimeError(
            f"coarse transport ({len(centres_x)} × {len(centres_y)} clusters) did not reach "
            f"the optimum: {log['warning']}"
        )
    spread_x = np.sum(a * np.sum((x - centres_x[labels_x]) ** 2, axis=1)) / a.sum()
    spread_y = np.sum(b * np.sum((y - centres_y[labels_y]) ** 2, axis=1)) / b.sum()
    return CoarseTransport(
        labels_x,
        centres_x,
        centres_y,
        np.asarray(log["u"], dtype=np.float64),
        (sparse.csr_matrix(plan) @ centres_y) / weights_x[:, None],
        float(max(spread_x, spread_y)),
        float(log["cost"]),
    )


def guided_positions(
    x: np.ndarray, y: np.ndarray, a: np.ndarray, b: np.ndarray, clusters: int = 1000
) -> np.ndarray:
    """x moved by the barycentric map of the coarse (clustered) transport to y.

    Parameters
    ----------
    x : (n, d) float64
        Source points.
    y : (m, d) float64
        Target points.
    a, b : (n,), (m,) float64
        Positive masses with equal sums.
    clusters : int
        Occupied voxels per cloud at most (see :func:`coarse_transport`).

    Returns
    -------
    (n, d) float64
        The guided positions: each point shifted by its cluster's displacement.
    """
    return coarse_transport(x, y, a, b, clusters).guided_positions(x)


def voxel_clusters(
    points: np.ndarray, masses: np.ndarray, clusters: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The occupied cells of a grid with at most ``clusters`` of them, as weighted clusters.

    The cell size starts at the box's longest side / √clusters (scans are
    surfaces) and is adjusted until between half of ``clusters`` and
    ``clusters`` cells are occupied.

    Returns
    -------
    labels : (n,) int64
        Cluster of each point.
    centres : (c, d) float64
        Mass-weighted centroids.
    weights : (c,) float64
        Summed masses.
    """
    count = len(points)
    if count <= clusters:
        return np.arange(count), points.copy(), masses.copy()
    low = points.min(axis=0)
    side = float(np.ptp(points, axis=0).max())
    if side == 0:  # every point at one place
        return np.zeros(count, dtype=np.int64), points[:1].copy(), masses.sum(keepdims=True)
    cell = side / np.sqrt(clusters)
    for attempt in range(_GRID_TRIES):
        labels, occupied = _cell_labels(points, low, cell)
        if occupied <= clusters and (occupied >= clusters / 2 or attempt == _GRID_TRIES - 1):
            break
        # occupied cells of a surface scale like cell⁻²; aim a little below the cap
        cell *= np.sqrt(occupied / (0.8 * clusters))
    while occupied > clusters:  # only when the tries ran out above the cap
        cell *= 1.25
        labels, occupied = _cell_labels(points, low, cell)
    weights = np.bincount(labels, masses, occupied)
    sums = [np.bincount(labels, masses * coordinate, occupied) for coordinate in points.T]
    centres = np.stack(sums, axis=1) / weights[:, None]
    return labels, centres, weights


def _cell_labels(points, low, cell):
    """Dense labels 0..c−1 of the occupied cells, in the cells' lexicographic order."""
    # keys with the last axis fastest: cells sort lexicographically (the order the
    # coarse problem, and so the artifacts' last bits, were recorded with)
    _, labels = np.unique(cell_keys(points[:, ::-1], cell, low[::-1]), return_inverse=True)
    labels = labels.reshape(-1)
    return labels, int(labels.max()) + 1
