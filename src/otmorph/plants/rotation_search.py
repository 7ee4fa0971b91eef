"""Global registration of two scans in unrelated frames: a multi-start search over SO(3).

Scans of one plant from separate sessions may be turned any way about any
axis (the plant carried to the scanner and back, each cloud centred and
oriented on its own). ICP converges only from a start within a few tens of
degrees, so the search starts it from many rotations and keeps the one whose
result overlaps the other scan best:

* rotations taking each principal axis of the later scan onto each principal
  axis of the earlier one, either way round, then turned about that axis in
  ``turns`` equal steps (growth may reorder the axes' lengths, so every
  pairing is tried);
* ``extra`` rotations drawn uniformly from SO(3) with the seed, for plants
  whose principal axes are ill defined (a round rosette).

Each start moves the later scan's centroid onto the earlier one's, runs ICP
(open3d, point to point) on seeded subsamples, and is scored by its
*overlap*: the mean of the share of the later scan's points with a
neighbour of the earlier scan within the correspondence distance and the
share of the earlier scan's points with a neighbour of the later one. Under
growth the first share falls (new organs have no counterpart) and the second
stays high; under decay the reverse: neither rewards a transform for pushing
one plant inside the other, which a rigid motion cannot do anyway.

Overlap cannot tell a plant from the same plant upside down when its organs
moved between the scans, so where the up direction is given, a start whose
result stands upside down against the earlier scan
(:func:`otmorph.plants.height_profile.upright_test`) loses to every upright
one, whatever its overlap.

Written by hand: open3d offers ICP and feature-based RANSAC, not a
growth-tolerant multi-start. FPFH features change as organs grow, while the
principal axes and the overlap stay meaningful.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from otmorph.arrays import random_subsample
from otmorph.plants.height_profile import height_profile, upright_test

SEARCH_POINTS = 1000
TURNS = 8
EXTRA_ROTATIONS = 48
SEARCH_ITERATIONS = 20


@dataclass(frozen=True)
class SearchResult:
    """The best start of the rotation search.

    Attributes
    ----------
    transform : (4, 4) float64
        Later scan → earlier scan, after ICP from the best start.
    overlap : float
        Its score (see the module docstring), in [0, 1].
    candidates : int
        Starts tried.
    """

    transform: np.ndarray
    overlap: float
    candidates: int


def near_share(points: np.ndarray, others: cKDTree, distance: float) -> float:
    """Share of ``points`` with a point of ``others`` within ``distance``.

    Parameters
    ----------
    points : (n, 3) float64
    others : scipy.spatial.cKDTree
        A tree over the other cloud (built once by callers that score many
        transforms against it).
    distance : float
        Largest distance of a neighbour that counts.
    """
    nearest, _ = others.query(points, distance_upper_bound=distance)
    return float(np.isfinite(nearest).mean())


def candidate_rotations(
    source: np.ndarray, target: np.ndarray, turns: int = TURNS, extra: int = EXTRA_ROTATIONS, seed=0
) -> np.ndarray:
    """(r, 3, 3) start rotations for ``source`` onto ``target`` (see the module docstring)."""
    source_axes, target_axes = _principal_axes(source), _principal_axes(target)
    rotations = []
    for i in range(3):
        for j in range(3):
            for sign in (1.0, -1.0):
                onto = sign * target_axes[:, j]
                aligned, _ = Rotation.align_vectors([onto], [source_axes[:, i]])
                for step in range(turns):
                    turn = Rotation.from_rotvec(onto * (2 * np.pi * step / turns))
                    rotations.append((turn * aligned).as_matrix())
    if extra:
        rotations.extend(Rotation.random(extra, random_state=seed).as_matrix())
    return np.asarray(rotations)


def search_rotation(
    source: np.ndarray,
    target: np.ndarray,
    max_distance: float,
    seed: int = 0,
    points: int = SEARCH_POINTS,
    up: np.ndarray | None = None,
) -> SearchResult:
    """The transform of ``source`` onto ``target`` from the best of many ICP starts.

    Parameters
    ----------
    source : (n, 3) float64
        The later scan, in any frame.
    target : (m, 3) float64
        The earlier scan.
    max_distance : float
        The correspondence distance that scores a start; ICP searches twice as far.
    seed : int
        Seeds the subsamples and the uniform rotations.
    points : int
        Subsample size of each cloud for the search.
    up : (3,) float64, optional
        The earlier scan's up direction: results standing upside down against
        it lose to upright ones (None: overlap alone).
    """
    import open3d as o3d

    rng = np.random.default_rng(seed)
    source_sample = random_subsample(source, points, rng)
    target_sample = random_subsample(target, points, rng)
    source_cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(source_sample))
    target_cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(target_sample))
    rotations = candidate_rotations(source_sample, target_sample, seed=seed)
    source_centre, target_centre = source_sample.mean(axis=0), target_sample.mean(axis=0)
    target_tree = cKDTree(target_sample)
    target_profile = None if up is None else height_profile(target_sample, up)
    best = None
    for rotation in rotations:
        start = np.eye(4)
        start[:3, :3] = rotation
        start[:3, 3] = target_centre - rotation @ source_centre
        result = o3d.pipelines.registration.registration_icp(
            source_cloud,
            target_cloud,
            2 * max_distance,
            start,
            o3d.pipelines.registration.TransformationEstimationPointToPoint(),
            o3d.pipelines.registration.ICPConvergenceCriteria(max_iteration=SEARCH_ITERATIONS),
        )
        transform = np.array(result.transformation)
        moved = source_sample @ transform[:3, :3].T + transform[:3, 3]
        overlap = 0.5 * (
            near_share(moved, target_tree, max_distance)
            + near_share(target_sample, cKDTree(moved), max_distance)
        )
        upright = target_profile is None or upright_test(moved, target_profile, up).upright
        # rounded: open3d's threads may change the last bits, not the winner
        key = (upright, round(overlap, 6))
        if best is None or key > best[0]:
            best = (key, overlap, transform)
    return SearchResult(best[2], best[1], len(rotations))


def _principal_axes(points: np.ndarray) -> np.ndarray:
    """(3, 3) principal axes as columns, longest first, a right-handed frame."""
    centred = points - points.mean(axis=0)
    # einsum's own loops, not BLAS: a BLAS product rounds with the thread count
    _, vectors = np.linalg.eigh(np.einsum("ni,nj->ij", centred, centred) / len(points))
    vectors = vectors[:, ::-1].copy()
    if np.linalg.det(vectors) < 0:
        vectors[:, 2] *= -1
    return vectors
