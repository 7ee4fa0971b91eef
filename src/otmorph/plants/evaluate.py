"""Quality measures: segmentation against known parts, reconstructions against scans."""

from __future__ import annotations

import numpy as np
import ot
from scipy.spatial import cKDTree
from scipy.special import comb

from otmorph.arrays import checked_points
from otmorph.plants.interpolate import PointPairs


def contingency_table(truth: np.ndarray, predicted: np.ndarray) -> np.ndarray:
    """(T, P) int64 count of points per (true class, predicted class), classes in sorted order.

    Parameters
    ----------
    truth, predicted : (n,)
        Two labelings of the same points (any sortable labels).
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
    return table


def adjusted_rand_index(truth: np.ndarray, predicted: np.ndarray) -> float:
    """Adjusted Rand index (Hubert & Arabie) between two labelings of the same points.

    1 for identical partitions (up to renaming), about 0 for random ones.

    Parameters
    ----------
    truth, predicted : (n,) int
    """
    table = contingency_table(truth, predicted)
    pairs = comb(table, 2).sum()
    rows, columns = comb(table.sum(axis=1), 2).sum(), comb(table.sum(axis=0), 2).sum()
    expected = rows * columns / comb(table.sum(), 2)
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


def global_exact_pairs(
    points_p: np.ndarray, points_q: np.ndarray, count: int, seed: int = 0
) -> PointPairs:
    """The baseline: one exact transport between random subsamples of the whole clouds.

    ``count`` points of each scan (all where it has fewer), drawn without
    replacement by one generator seeded with ``seed`` (P first), in index
    order; uniform masses; POT's exact ``ot.emd``. Every plan entry above
    1e-12 is one pair, so a point may appear in several.

    Parameters
    ----------
    points_p, points_q : (n, 3), (m, 3) float64
    count : int
        ≥ 1.
    seed : int

    Returns
    -------
    PointPairs
        One match (0); no fading pairs.
    """
    if count < 1:
        raise ValueError(f"count: expected ≥ 1, received {count}")
    rng = np.random.default_rng(seed)
    samples = []
    for name, points in (("points_p", points_p), ("points_q", points_q)):
        points = checked_points(points, name)
        chosen = rng.choice(len(points), min(count, len(points)), replace=False)
        samples.append(points[np.sort(chosen)])
    x, y = samples
    plan = ot.emd(
        np.full(len(x), 1 / len(x)), np.full(len(y), 1 / len(y)), ot.dist(x, y), numItermax=10**8
    )
    rows, columns = np.nonzero(plan > 1e-12)
    return PointPairs(
        x[rows], y[columns], *(np.zeros(len(rows), np.int64),) * 3, np.zeros(len(rows), bool)
    )


def nearest_distances(points: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """(k,) distance from each of ``points`` (k, 3) to its nearest point of ``reference``."""
    return cKDTree(reference).query(points, workers=-1)[0]


def _summary(distances: np.ndarray) -> dict[str, float]:
    return {
        "mean": float(distances.mean()),
        "std": float(distances.std()),
        "max": float(distances.max()),
    }


def differences_by_match(
    segmentwise: np.ndarray,
    matches: np.ndarray,
    baseline: np.ndarray,
    reference: np.ndarray,
    scale: float = 1.0,
) -> list[dict]:
    """Where a segment-wise reconstruction is nearer the reference than a baseline, by match.

    Every point is put in the region of one match: a segment-wise point in
    its own, a baseline or reference point in that of its nearest
    segment-wise point. Per match, the mean nearest-neighbour distances of
    both reconstructions within the region, and each region's share of the
    difference of the overall means (segment-wise minus baseline), so that
    the shares sum to it over the matches:

    * reconstruction → reference: n_s/N_s · mean_s − n_b/N_b · mean_b (n: the
      region's points of that reconstruction, N: all of them), which also
      moves with how many points each reconstruction puts there;
    * reference → reconstruction: n_r/N_r · (mean_s − mean_b) over the
      region's reference points.

    A region where both means are alike but far is motion neither follows
    (e.g. a leaf that turns); one where only the segment-wise mean is far is
    that match's correspondence.

    Parameters
    ----------
    segmentwise : (k, 3) float64
        The segment-wise reconstruction.
    matches : (k,) int
        The match of each of its points (as the point pairs carry it).
    baseline : (k2, 3) float64
    reference : (n, 3) float64
        The scan (or truth) reconstructed.
    scale : float
        > 0, the factor into the unit cube.

    Returns
    -------
    list of dict
        In match order, one per match holding points: ``match``,
        ``reconstruction_to_reference`` and ``reference_to_reconstruction``,
        each ``{"points", "segmentwise", "baseline", "difference"}`` (points: of
        each reconstruction, or of the reference, in the region; means in the
        unit cube, None where a region holds none of those points).
    """
    segmentwise = checked_points(segmentwise, "segmentwise")
    baseline = checked_points(baseline, "baseline")
    reference = checked_points(reference, "reference")
    matches = np.asarray(matches)
    if matches.shape != (len(segmentwise),):
        raise ValueError(
            f"matches: expected shape ({len(segmentwise)},) like segmentwise, received "
            f"{matches.shape}"
        )
    if not scale > 0:
        raise ValueError(f"scale: expected > 0, received {scale}")
    numbers, own = np.unique(matches, return_inverse=True)
    count = len(numbers)
    tree = cKDTree(segmentwise)
    reference_tree = cKDTree(reference)
    forward = {
        "segmentwise": (reference_tree.query(segmentwise, workers=-1)[0] * scale, own),
        "baseline": (
            reference_tree.query(baseline, workers=-1)[0] * scale,
            own[tree.query(baseline, workers=-1)[1]],
        ),
    }
    backward_segmentwise, nearest = tree.query(reference, workers=-1)
    backward_baseline = cKDTree(baseline).query(reference, workers=-1)[0]
    backward_region = own[nearest]

    def sums(distances, region):
        return (
            np.bincount(region, distances, count),
            np.bincount(region, minlength=count),
        )

    forward_sums = {name: sums(*values) for name, values in forward.items()}
    backward_counts = np.bincount(backward_region, minlength=count)
    backward_sums = {
        name: np.bincount(backward_region, distances * scale, count)
        for name, distances in (
            ("segmentwise", backward_segmentwise),
            ("baseline", backward_baseline),
        )
    }

    def mean(total, points):
        return float(total / points) if points else None

    result = []
    for region, number in enumerate(numbers):
        forward_figures = {
            "points": {name: int(forward_sums[name][1][region]) for name in forward_sums},
            **{
                name: mean(forward_sums[name][0][region], forward_sums[name][1][region])
                for name in forward_sums
            },
            "difference": float(
                forward_sums["segmentwise"][0][region] / len(segmentwise)
                - forward_sums["baseline"][0][region] / len(baseline)
            ),
        }
        inside = int(backward_counts[region])
        backward_figures = {
            "points": inside,
            **{name: mean(backward_sums[name][region], inside) for name in backward_sums},
            "difference": float(
                (backward_sums["segmentwise"][region] - backward_sums["baseline"][region])
                / len(reference)
            ),
        }
        result.append(
            {
                "match": int(number),
                "reconstruction_to_reference": forward_figures,
                "reference_to_reconstruction": backward_figures,
            }
        )
    return result
