"""One coarse global transport between two scans, and the mass it sends between segments.

The plan is exact (POT ``ot.emd``) between at most ``max_points`` points of
each whole scan, taken evenly (every k-th point, so no random choice), with
uniform masses. It does not depend on any segmentation, so one plan serves
every segmentation of the pair: the ``flow`` matching candidate
(:mod:`otmorph.plants.correspondence`) and the skeleton choice
(:mod:`otmorph.plants.skeleton_choice`) both sum it per segment pair.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import ot

from otmorph.arrays import checked_points

DEFAULT_MAX_POINTS = 1500


@dataclass(frozen=True)
class CoarsePlan:
    """The non-zero entries of a coarse global plan.

    Attributes
    ----------
    source_points, target_points : (e,) int64
        Indices into P and Q of each entry's points.
    mass : (e,) float64
        Its mass; the masses sum to 1.
    """

    source_points: np.ndarray
    target_points: np.ndarray
    mass: np.ndarray


def coarse_global_plan(
    points_p: np.ndarray,
    points_q: np.ndarray,
    max_points: int = DEFAULT_MAX_POINTS,
    offset: float = 0.0,
) -> CoarsePlan:
    """Exact transport between at most ``max_points`` evenly taken points of each scan.

    Parameters
    ----------
    points_p, points_q : (n, 3), (m, 3) float64
        The two scans in one frame.
    max_points : int
        Points taken from each scan, at most (≥ 1).
    offset : float
        In [0, 1): every k-th point is taken from the ⌊offset · k⌋-th on, so
        other offsets give other, disjoint subsamples where k > 1.

    Returns
    -------
    CoarsePlan
    """
    points_p = checked_points(points_p, "points_p")
    points_q = checked_points(points_q, "points_q")
    if max_points < 1:
        raise ValueError(f"max_points: expected ≥ 1, received {max_points}")
    if not 0.0 <= offset < 1.0:
        raise ValueError(f"offset: expected a value in [0, 1), received {offset}")
    steps = [max(1, -(-len(points) // max_points)) for points in (points_p, points_q)]
    picks = [
        np.arange(int(offset * step), len(points), step)
        for points, step in zip((points_p, points_q), steps, strict=True)
    ]
    x, y = points_p[picks[0]], points_q[picks[1]]
    plan = ot.emd(
        np.full(len(x), 1.0 / len(x)),
        np.full(len(y), 1.0 / len(y)),
        ot.dist(x, y),
        numItermax=10**8,
    )
    rows, columns = np.nonzero(plan)
    return CoarsePlan(picks[0][rows], picks[1][columns], plan[rows, columns])


def segment_flow(
    plan: CoarsePlan,
    point_segments_p: np.ndarray,
    count_p: int,
    point_segments_q: np.ndarray,
    count_q: int,
) -> np.ndarray:
    """(count_p, count_q) mass the plan sends from each P segment to each Q segment.

    Parameters
    ----------
    plan : CoarsePlan
    point_segments_p, point_segments_q : (n,), (m,) int
        Segment of every point of each scan, in 0..count − 1.
    count_p, count_q : int
        Segments of each scan.
    """
    flow = np.zeros((count_p, count_q))
    np.add.at(
        flow,
        (
            np.asarray(point_segments_p)[plan.source_points],
            np.asarray(point_segments_q)[plan.target_points],
        ),
        plan.mass,
    )
    return flow
