"""Virtual segments for growth and decay (thesis §4.3.3, "Segment Growth and Cropping/Decay").

* Growth: the ``l`` points of P's anchor segments nearest to the grown
  segment of Q are duplicated as a new segment of P (thesis: l between 10
  and 100), so the new part grows out of where it attaches.
* Decay: the lost segment's points are duplicated with their coordinate along
  the up axis set to Q's minimum (they fall to the floor), or kept in place
  to be faded out.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from otmorph.plants.axes import up_index

DECAY_MODES = ("fall", "fade")


def growth_source(
    points_p: np.ndarray, anchor_indices: np.ndarray, grown_points: np.ndarray, count: int
) -> np.ndarray:
    """Indices (into ``points_p``) of the ``count`` anchor points nearest to the grown segment.

    Parameters
    ----------
    points_p : (n, 3) float64
        Scan P.
    anchor_indices : (a,) int
        Points of P to choose from (the anchor segments); all of P when empty.
    grown_points : (m, 3) float64
        The grown segment of Q.
    count : int
        l; fewer when the anchor has fewer points.

    Returns
    -------
    (min(count, a),) int64, ordered by distance then index
    """
    if count < 1:
        raise ValueError(f"count: expected ≥ 1, received {count}")
    if len(grown_points) == 0:
        raise ValueError("grown_points: the grown segment has no points")
    candidates = np.asarray(anchor_indices, dtype=np.int64)
    if len(candidates) == 0:
        candidates = np.arange(len(points_p))
    distances, _ = cKDTree(grown_points).query(points_p[candidates])
    order = np.lexsort((candidates, distances))[: min(count, len(candidates))]
    return candidates[order]


def decay_target(
    lost_points: np.ndarray, floor: float, up_axis: str = "z", mode: str = "fall"
) -> np.ndarray:
    """Where the points of a lost segment go: to the floor, or stay (to fade).

    Parameters
    ----------
    lost_points : (k, 3) float64
    floor : float
        Q's minimum along the up axis.
    up_axis : {"x", "y", "z"}
    mode : {"fall", "fade"}
    """
    if mode not in DECAY_MODES:
        raise ValueError(f"mode: expected one of {DECAY_MODES}, received {mode!r}")
    target = np.array(lost_points, dtype=np.float64, copy=True)
    if mode == "fall":
        target[:, up_index(up_axis)] = floor
    return target


def virtual_segments(
    points_p: np.ndarray,
    segmentation_p,
    points_q: np.ndarray,
    segmentation_q,
    matches,
    growth_points: int,
    up_axis: str = "z",
    decay: str = "fall",
) -> dict[str, np.ndarray]:
    """The virtual sources of growth and targets of decay of every match of a scan pair.

    Parameters
    ----------
    points_p, points_q : (n, 3), (m, 3) float64
    segmentation_p, segmentation_q : Segmentation
    matches : list of SegmentMatch
    growth_points : int
        l.
    up_axis : {"x", "y", "z"}
    decay : {"fall", "fade"}

    Returns
    -------
    dict
        Per growth match ``m``: ``growth_MMM_source`` (indices into P of the
        duplicated points); per decay match: ``decay_MMM_source`` (indices
        into P) and ``decay_MMM_target`` (their end positions).
    """
    floor = float(points_q[:, up_index(up_axis)].min())
    virtual: dict[str, np.ndarray] = {}
    for number, match in enumerate(matches):
        if match.kind == "growth":
            anchor = segmentation_p.group_members(match.anchor)
            grown = points_q[segmentation_q.group_members(match.target)]
            virtual[f"growth_{number:03d}_source"] = growth_source(
                points_p, anchor, grown, growth_points
            )
        elif match.kind == "decay":
            source = segmentation_p.group_members(match.source)
            virtual[f"decay_{number:03d}_source"] = source
            virtual[f"decay_{number:03d}_target"] = decay_target(
                points_p[source], floor, up_axis, decay
            )
    return virtual
