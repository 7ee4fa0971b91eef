"""Virtual segments for growth and decay (thesis §4.3.3, "Segment Growth and Cropping/Decay").

* Growth: the ``l`` points of P's anchor segments nearest to the grown
  segment of Q are duplicated as a new segment of P (thesis: l between 10
  and 100), so the new part grows out of where it attaches.
* Decay: the lost segment's points are duplicated, carried by the motion of
  where they attach, and then set on Q's minimum along the up axis (they fall
  to the floor) or kept there to be faded out. The carry is the time-mirror
  of growth's anchor: the mean displacement of the ``l`` matched points of P
  nearest to the lost segment under their match's Gaussian map (the map the
  transport pre-aligns with). Without it a lost leaf stays where it was at
  P's date while the branch it hangs from grows away from it (ci plants
  losing a leaf, true correspondences, fade: the lost leaf 0.12 of the
  bounding box from its true place at the interval's middle).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from otmorph.plants.axes import up_index
from otmorph.plants.segment_transport import gaussian_prealignment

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
    lost_points: np.ndarray,
    floor: float,
    up_axis: str = "z",
    mode: str = "fade",
    carry: np.ndarray | None = None,
) -> np.ndarray:
    """Where the points of a lost segment go: carried, then to the floor or in place (to fade).

    Parameters
    ----------
    lost_points : (k, 3) float64
    floor : float
        Q's minimum along the up axis.
    up_axis : {"x", "y", "z"}
    mode : {"fall", "fade"}
    carry : (3,) float64, optional
        Translation of the place the segment attaches to (:func:`decay_carry`).
    """
    if mode not in DECAY_MODES:
        raise ValueError(f"mode: expected one of {DECAY_MODES}, received {mode!r}")
    target = np.array(lost_points, dtype=np.float64, copy=True)
    if carry is not None:
        carry = np.asarray(carry, dtype=np.float64)
        if carry.shape != (3,):
            raise ValueError(f"carry: expected shape (3,), received {carry.shape}")
        target += carry
    if mode == "fall":
        target[:, up_index(up_axis)] = floor
    return target


def decay_carry(
    points_p: np.ndarray,
    segmentation_p,
    points_q: np.ndarray,
    segmentation_q,
    matches,
    lost_indices: np.ndarray,
    count: int,
) -> np.ndarray:
    """(3,) Mean displacement of the ``count`` matched P points nearest to a lost segment.

    Each of those points moves by its matched group's Gaussian map (the
    Bures–Wasserstein map of :func:`gaussian_prealignment`, the transport's
    pre-alignment), so a lost leaf moves with the branch tip it hung from.
    Zero where no group is matched.

    Parameters
    ----------
    points_p, points_q : (n, 3), (m, 3) float64
    segmentation_p, segmentation_q : Segmentation
    matches : list of SegmentMatch
    lost_indices : (k,) int
        The lost segment's points (indices into P).
    count : int
        l, as for a growth source.
    """
    if count < 1:
        raise ValueError(f"count: expected ≥ 1, received {count}")
    if len(lost_indices) == 0:
        raise ValueError("lost_indices: the lost segment has no points")
    owner = np.full(len(points_p), -1, dtype=np.int64)
    for number, match in enumerate(matches):
        if match.kind == "matched" and match.target:
            owner[segmentation_p.group_members(match.source)] = number
    owner[np.asarray(lost_indices, dtype=np.int64)] = -1
    candidates = np.flatnonzero(owner >= 0)
    if len(candidates) == 0:
        return np.zeros(3)
    # the same choice as a growth source's: nearest first, ties by index
    nearest = growth_source(points_p, candidates, points_p[lost_indices], count)
    displacement = np.zeros(3)
    for number in np.unique(owner[nearest]):
        match = matches[number]
        members = segmentation_p.group_members(match.source)
        moved = gaussian_prealignment(
            points_p[members], points_q[segmentation_q.group_members(match.target)]
        )
        chosen = np.isin(members, nearest[owner[nearest] == number])
        displacement += (moved[chosen] - points_p[members[chosen]]).sum(axis=0)
    return displacement / len(nearest)


def virtual_segments(
    points_p: np.ndarray,
    segmentation_p,
    points_q: np.ndarray,
    segmentation_q,
    matches,
    growth_points: int,
    up_axis: str = "z",
    decay: str = "fade",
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
            carry = decay_carry(
                points_p, segmentation_p, points_q, segmentation_q, matches, source, growth_points
            )
            virtual[f"decay_{number:03d}_target"] = decay_target(
                points_p[source], floor, up_axis, decay, carry
            )
    return virtual
