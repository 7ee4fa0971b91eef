"""Coarse alignment of successive scans (thesis §4.3.1).

Each scan is registered to its (already aligned) predecessor, so every
transform maps into the first scan's frame. Scans of a plant taken on
different days may sit metres apart and turned about the vertical, so ICP
gets a robust start: the *base anchor* (the centroid of the lowest points
along the up axis, where the stem leaves the pot) is moved onto the
predecessor's, and ICP (open3d, point to point) is started from several
turns about the up axis through that anchor; the best result wins.

The winner is then *polished* by one closed-form rigid fit (Kabsch) on its
final nearest-neighbour correspondences. That fit depends only on which
pairs correspond, not on the last bits of open3d's multi-threaded result, so
the transform is byte-reproducible across machines and thread counts.
Finally the height is re-anchored: growth biases ICP's vertical shift (a
taller plant slides down into its shorter predecessor), while the base
barely moves, so the shift along the up axis puts the aligned base anchor at
the predecessor's height.

The frame's origin is a *local origin* near the first scan
(:func:`local_origin`): georeferenced scans (UTM-like coordinates of
10⁶–10⁷ m) are worked on, and written, as offsets from it, so every stage
computes near zero and the export can store float32 points under a
double-precision translation.

Overlap alone cannot tell a plant from the same plant upside down when its
organs moved between the scans, so every route's result is also tested on
the plant's own structure: its height profile along the up axis against the
predecessor's (:mod:`otmorph.plants.height_profile`). An upside-down result
loses to any upright one and is never accepted.

The base stays where and as it stands. Where the scans' bases already lie
together as given (one scanner, one set-up: tomato4d), the organs that moved
between the scans can pull a rigid fit far away (tomato4d days 1 → 3: a
140° turn about an axis tilted 42°, overlapping 0.87 where the given frame
overlaps 0.34). So a fit is kept only if it moves neither the base nor the
vertical through it (up to the plant's height) farther from the
predecessor's than they lie as given, give or take the ICP correspondence
distance; where every accepted fit does, the given frame is kept, with a
warning that says so. A turn about the base's vertical passes, and scans
metres apart as given (independent sessions) are never held to it.

A result whose fitness (share of points with a correspondence) or RMSE
misses the thresholds is rejected with a :class:`~otmorph.errors.NumericalWarning`
and the anchor-only transform is used instead; both figures are kept.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from otmorph.arrays import checked_points, random_subsample
from otmorph.errors import NumericalWarning
from otmorph.plants.axes import up_index
from otmorph.plants.height_profile import UprightTest, height_profile, upright_test
from otmorph.plants.rotation_search import near_share, search_rotation

ROUTES = ("given frame", "up-axis turns", "global search")
# Scans whose base anchors lie within this many ICP correspondence distances of each other
# as given come from one set-up: each anchor is found to about one (stem sway, a thick
# stem's lowest band, a stem cut lower), so two anchors of one base lie within two
# (tomato4d's days, one set-up: 2.0-4.5 mm apart, up to 1.6 distances; scans of other
# sessions: plant sizes).
SHARED_FRAME_BASES = 2.0


@dataclass(frozen=True)
class AlignmentResult:
    """Rigid transform of one scan onto its predecessor's (aligned) points.

    Attributes
    ----------
    transform : (4, 4) float64
        Homogeneous matrix; aligned = points @ R.T + t.
    fitness : float
        Share of the scan's points with a correspondence within ``max_distance``.
    rmse : float
        Root mean square distance of those correspondences, scan units.
    accepted : bool
        False when ICP was rejected and the anchor-only transform is used.
    start_angle_deg : float
        The start turn about the up axis that won (0 for the global search).
    coverage : float
        Share of the target's points with a correspondence of the aligned scan
        within ``max_distance`` (growth lowers the fitness, decay this).
    route : str
        One of :data:`ROUTES`: how the transform was found (for a rejected
        result, the route of the best figures).
    starts : int
        ICP starts tried.
    upright : UprightTest or None
        The winning route's height profile against the predecessor's, as
        aligned and reversed (:mod:`otmorph.plants.height_profile`).
    passed_over : str or None
        Where a route overlapped more but stood upside down and lost: its
        route, overlap and profile distances, for the log.
    """

    transform: np.ndarray
    fitness: float
    rmse: float
    accepted: bool
    start_angle_deg: float
    coverage: float = 1.0
    route: str = "given frame"
    starts: int = 0
    upright: UprightTest | None = None
    passed_over: str | None = None


def local_origin(points: np.ndarray) -> np.ndarray:
    """A round point near ``points`` from which they are stored as offsets.

    The centre of the bounding box, truncated towards zero to a multiple of
    the power of ten just below the box's diagonal: 0 for a 1.5 m plant
    around the origin, ``(512345.2, 5412345.7, 210.3)`` for a 0.6 m plant
    centred at UTM ``(512345.23, 5412345.71, 210.34)``. Offsets from it are
    at most about 1.5 diagonals, which float32 holds to 10⁻⁷ of the plant's
    size.

    Parameters
    ----------
    points : (n, 3) float64

    Returns
    -------
    (3,) float64
    """
    points = checked_points(points, "points", minimum=1)
    low, high = points.min(axis=0), points.max(axis=0)
    diagonal = float(np.linalg.norm(high - low))
    if not diagonal > 0:
        return low + 0.0
    step = 10.0 ** np.floor(np.log10(diagonal))
    return np.trunc(0.5 * (low + high) / step) * step + 0.0  # + 0.0: no negative zeros


def apply_transform(points: np.ndarray, transform: np.ndarray) -> np.ndarray:
    """(n, 3) points mapped by a (4, 4) rigid transform."""
    return points @ transform[:3, :3].T + transform[:3, 3]


def base_anchor(points: np.ndarray, up_axis: str, band: float | None = None) -> np.ndarray:
    """Where the plant leaves the ground, (3,).

    Along the up axis: the 1st percentile of the heights (the lowest points,
    robust to noise). Across it: the centroid of the points in the band of
    height ``band`` above that (default 5 % of the cloud's height). Give two
    clouds the same ``band`` so that growth does not shift their anchors.
    """
    up = up_index(up_axis)
    heights = points[:, up]
    bottom = float(np.percentile(heights, 1.0))
    if band is None:
        band = 0.05 * float(np.ptp(heights))
    in_band = heights <= bottom + max(band, 0.0)
    if not in_band.any():
        in_band = heights <= bottom
    anchor = points[in_band].mean(axis=0)
    anchor[up] = bottom
    return anchor


def align_pair(
    source: np.ndarray,
    target: np.ndarray,
    up_axis: str = "z",
    start_angles: int = 8,
    max_distance_fraction: float = 0.05,
    min_fitness: float = 0.5,
    max_rmse_fraction: float = 0.035,
    icp_points: int = 20000,
    seed: int = 0,
    global_search: bool = True,
) -> AlignmentResult:
    """Register ``source`` onto ``target`` by ICP with a robust start.

    Two routes, and the one whose result overlaps the target more wins (the
    first on a tie to 10⁻³): ``up-axis turns`` (the base anchors together,
    ``start_angles`` turns about the up axis: scans in one frame up to a turn
    and a shift) and ``global search``
    (:func:`otmorph.plants.rotation_search.search_rotation`: any rotation
    about any axis, for scans from independent sessions). Each ends with ICP
    on ``icp_points``, the Kabsch polish and the height re-anchoring. A route
    whose result stands upside down against the target (its height profile
    along the up axis matches the target's better reversed,
    :func:`otmorph.plants.height_profile.upright_test`) loses to an upright
    one whatever its overlap, and is never accepted. An accepted result
    that moves the base (:func:`base_anchor`) or the vertical through it, up
    to the target's height, across the up axis farther from the
    predecessor's than they lie as given, by more than the correspondence
    distance, gives way to an accepted route that does not, else to the
    given frame (route ``"given frame"``, accepted, with a
    :class:`~otmorph.errors.NumericalWarning` naming the fit it passed over):
    scans whose bases lie together as given share a frame, and a fit that
    pulls them apart or tilts the plant follows organs that moved. The
    result is accepted when the mean of its fitness and its coverage (growth
    lowers the one, decay the other, a misfit both) reaches ``min_fitness``
    and its RMSE stays within ``max_rmse_fraction`` of the diagonal; when no
    route's is, the base-anchor translation is returned, not accepted, with
    the best route's figures and a :class:`~otmorph.errors.NumericalWarning`.

    Parameters
    ----------
    source : (n, 3) float64
        The later scan.
    target : (m, 3) float64
        Its predecessor, already in the first scan's frame.
    up_axis : {"x", "y", "z"}
        The target's up axis.
    start_angles : int
        Number of equally spaced start turns about the up axis.
    max_distance_fraction : float
        ICP correspondence distance as a fraction of the target's bounding-box diagonal.
    min_fitness, max_rmse_fraction : float
        Acceptance thresholds (RMSE as a fraction of the diagonal). The inlier
        RMSE can never exceed the correspondence distance (5 % of the
        diagonal); a grown plant aligned well sits near 2–3 %, a diverged one
        shows as low fitness and coverage or an RMSE near the cut-off.
    icp_points : int
        ICP runs on at most this many points of each cloud (seeded subsample);
        the polish uses all points.
    seed : int
        Seed of the subsamples and of the search's rotations.
    global_search : bool
        Also try the rotation search (else the up-axis turns alone, as scans
        sharing a frame up to a turn need).
    """
    import open3d as o3d

    source = checked_points(source, "source", minimum=3)
    target = checked_points(target, "target", minimum=3)
    if start_angles < 1:
        raise ValueError(f"start_angles: expected ≥ 1, received {start_angles}")
    diagonal = float(np.linalg.norm(target.max(axis=0) - target.min(axis=0)))
    if diagonal == 0:
        diagonal = 1.0
    max_distance = max_distance_fraction * diagonal
    band = 0.05 * float(np.ptp(target[:, up_index(up_axis)]))
    anchor_source = base_anchor(source, up_axis, band)
    anchor_target = base_anchor(target, up_axis, band)
    target_tree = cKDTree(target)  # every candidate's figures are taken against it
    rng = np.random.default_rng(seed)
    clouds = [
        o3d.geometry.PointCloud(
            o3d.utility.Vector3dVector(random_subsample(cloud, icp_points, rng))
        )
        for cloud in (source, target)
    ]

    up_vector = np.eye(3)[up_index(up_axis)]
    target_profile = height_profile(target, up_vector)

    def accepted(candidate: _Candidate) -> bool:
        return (
            candidate.upright.upright
            and candidate.overlap >= min_fitness
            and candidate.rmse <= max_rmse_fraction * diagonal
        )

    def refined(starts, route: str, searched: int) -> _Candidate:
        icp_transform, index = _best_icp(clouds, starts, max_distance, diagonal)
        transform, _, _ = _polish(source, target, target_tree, icp_transform, max_distance)
        # Growth biases ICP's translation (a taller plant slides down into the shorter one);
        # the base, where the stem leaves the pot, barely changes: trust ICP's rotation, the
        # anchor's shift. It also keeps the bases together, which an upside-down fit cannot.
        up = up_index(up_axis)
        aligned_bottom = base_anchor(apply_transform(source, transform), up_axis, band)[up]
        transform[up, 3] += anchor_target[up] - aligned_bottom
        _, fitness, rmse = _polish(
            source, target, target_tree, transform, max_distance, refit=False
        )
        aligned = apply_transform(source, transform)
        coverage = near_share(target, cKDTree(aligned), max_distance)
        upright = upright_test(aligned, target_profile, up_vector)
        return _Candidate(transform, fitness, coverage, rmse, route, index, searched, upright)

    angles = np.arange(start_angles) * 360.0 / start_angles
    starts = [_turn_about(anchor_source, anchor_target, np.radians(a), up_axis) for a in angles]
    tried = [refined(starts, "up-axis turns", len(starts))]
    if global_search:
        # always: an upside-down plant can pass the acceptance figures (overlap 0.5-0.6
        # measured where the right alignment reaches 0.7-0.95), only a comparison tells
        found = search_rotation(source, target, max_distance, seed=seed, up=up_vector)
        tried.append(refined([found.transform], "global search", len(starts) + found.candidates))
    # an upright result beats any upside-down one; the up-axis turns win ties: the user's
    # frame, where it works
    best = max(tried, key=_rank)
    flipped = [c for c in tried if not c.upright.upright and c.overlap > best.overlap]
    passed_over = None
    if flipped:
        other = max(flipped, key=lambda c: c.overlap)
        passed_over = (
            f"{other.route} overlapped more ({other.overlap:.3f}) but stood upside down: its "
            f"height profile is {other.upright.reversed:.3f} from the predecessor's turned "
            f"over, {other.upright.as_aligned:.3f} as aligned"
        )
    if accepted(best):
        # One set-up: where the bases lie together as given, the scans share the up axis and
        # the base stays where and as it stands, so a fit that pulls the base, or the vertical
        # through it, away follows organs that moved; a turn about that vertical passes.
        up = up_index(up_axis)
        horizontal = [axis for axis in range(3) if axis != up]
        given_base = float(np.linalg.norm((anchor_source - anchor_target)[horizontal]))
        apart = float(np.linalg.norm(anchor_source - anchor_target))  # heights too
        one_set_up = apart <= SHARED_FRAME_BASES * max_distance
        height = float(np.ptp(target[:, up]))

        def base_offset(candidate: _Candidate) -> float:
            stem = np.array([anchor_source, anchor_source + height * up_vector])
            moved = apply_transform(stem, candidate.transform) - stem + anchor_source
            return float(np.max(np.linalg.norm((moved - anchor_target)[:, horizontal], axis=1)))

        keeping = [
            candidate
            for candidate in tried
            if accepted(candidate)
            and (not one_set_up or base_offset(candidate) <= given_base + max_distance)
        ]
        if not keeping:
            given = _given_frame(
                source,
                target,
                target_tree,
                best,
                base_offset(best),
                given_base,
                max_distance,
                tried[-1].searched,
                target_profile,
                up_vector,
            )
            if given is not None:
                return given
        elif not any(candidate is best for candidate in keeping):
            best = max(keeping, key=_rank)
        angle = float(angles[best.start]) if best.route == "up-axis turns" else 0.0
        return AlignmentResult(
            best.transform,
            best.fitness,
            best.rmse,
            True,
            angle,
            best.coverage,
            best.route,
            tried[-1].searched,
            best.upright,
            passed_over,
        )
    anchor_only = _turn_about(anchor_source, anchor_target, 0.0, up_axis)
    _, anchor_fitness, _ = _polish(
        source, target, target_tree, anchor_only, max_distance, refit=False
    )
    given_fitness, _, given_coverage = _as_given(source, target, target_tree, max_distance)
    given_overlap = 0.5 * (given_fitness + given_coverage)
    routes = ", ".join(candidate.route for candidate in tried)
    standing = "" if best.upright.upright else " and stands upside down (as every route's result)"
    warnings.warn(
        f"ICP rejected on every route ({routes}): the best, by {best.route}, has fitness "
        f"{best.fitness:.3f} and coverage {best.coverage:.3f} (need a mean ≥ {min_fitness}), "
        f"RMSE {best.rmse:.4g} (need ≤ {max_rmse_fraction * diagonal:.4g} = "
        f"{max_rmse_fraction} × diagonal {diagonal:.4g}){standing}; "
        + ("" if passed_over is None else f"{passed_over}; ")
        + f"using the base-anchor translation (fitness {anchor_fitness:.3f}); as given, the "
        f"scans overlap {given_overlap:.3f}",
        NumericalWarning,
        stacklevel=2,
    )
    return AlignmentResult(
        anchor_only,
        best.fitness,
        best.rmse,
        False,
        0.0,
        best.coverage,
        best.route,
        tried[-1].searched,
        best.upright,
        passed_over,
    )


def _rank(candidate: _Candidate) -> tuple:
    """Upright beats upside down, then overlap (to 10⁻³); the up-axis turns win ties."""
    return (
        candidate.upright.upright,
        round(candidate.overlap, 3),
        candidate.route == "up-axis turns",
    )


def _as_given(source, target, target_tree, max_distance) -> tuple[float, float, float]:
    """Fitness, RMSE and coverage of ``source`` where it stands (no fit)."""
    _, fitness, rmse = _polish(source, target, target_tree, np.eye(4), max_distance, refit=False)
    return fitness, rmse, near_share(target, cKDTree(source), max_distance)


def _given_frame(
    source, target, target_tree, fit, fit_base, given_base, max_distance, starts, profile, up
) -> AlignmentResult:
    """The scan as given, where every accepted fit pulled its base or its vertical away; warns.

    None where the scan stands upside down as given (then the bases lying
    together says nothing about a shared frame).
    """
    upright = upright_test(source, profile, up)
    if not upright.upright:
        return None
    fitness, rmse, coverage = _as_given(source, target, target_tree, max_distance)
    warnings.warn(
        f"kept the given frame: the bases lie {given_base:.4g} apart as given, and the best "
        f"fit ({fit.route}, overlap {fit.overlap:.3f} against {0.5 * (fitness + coverage):.3f} "
        f"as given) would move the base, or the vertical through it, to {fit_base:.4g} from "
        f"the predecessor's, more than the correspondence distance {max_distance:.4g} "
        "farther: the scans share a frame and the fit follows organs that moved between "
        "them. Set align: none for scans from one set-up",
        NumericalWarning,
        stacklevel=3,
    )
    return AlignmentResult(
        np.eye(4),
        fitness,
        rmse,
        True,
        0.0,
        coverage,
        "given frame",
        starts,
        upright,
        None,
    )


@dataclass(frozen=True)
class _Candidate:
    transform: np.ndarray
    fitness: float
    coverage: float
    rmse: float
    route: str
    start: int  # index of the winning start
    searched: int  # starts tried up to this route
    upright: UprightTest

    @property
    def overlap(self) -> float:
        """Mean of fitness and coverage: growth lowers one, decay the other, a misfit both."""
        return 0.5 * (self.fitness + self.coverage)


def _best_icp(clouds, starts, max_distance, diagonal) -> tuple[np.ndarray, int]:
    """ICP (open3d, point to point) from each start; the best by fitness, then RMSE."""
    import open3d as o3d

    source_cloud, target_cloud = clouds
    best = None
    for index, start in enumerate(starts):
        result = o3d.pipelines.registration.registration_icp(
            source_cloud,
            target_cloud,
            max_distance,
            start,
            o3d.pipelines.registration.TransformationEstimationPointToPoint(),
            o3d.pipelines.registration.ICPConvergenceCriteria(max_iteration=50),
        )
        key = (round(result.fitness, 6), -round(result.inlier_rmse / diagonal, 9))
        if best is None or key > best[0]:
            best = (key, np.array(result.transformation), index)  # a writable copy
    return best[1], best[2]


def _turn_about(anchor_source, anchor_target, angle, up_axis) -> np.ndarray:
    """Turn by ``angle`` about the up axis through the source anchor, then onto the target's."""
    axis = up_index(up_axis)
    first, second = [index for index in range(3) if index != axis]
    rotation = np.eye(3)
    rotation[first, first] = rotation[second, second] = np.cos(angle)
    rotation[first, second], rotation[second, first] = -np.sin(angle), np.sin(angle)
    transform = np.eye(4)
    transform[:3, :3] = rotation
    transform[:3, 3] = anchor_target - rotation @ anchor_source
    return transform


def _polish(source, target, tree, transform, max_distance, refit=True):
    """Correspondences under ``transform``; a Kabsch fit on them; fitness and RMSE after it.

    ``tree`` is a cKDTree over ``target``.
    """
    distances, nearest = tree.query(
        apply_transform(source, transform), distance_upper_bound=max_distance
    )
    matched = np.isfinite(distances)
    if refit and matched.sum() >= 3:
        transform = _kabsch(source[matched], target[nearest[matched]])
        distances, _ = tree.query(
            apply_transform(source, transform), distance_upper_bound=max_distance
        )
        matched = np.isfinite(distances)
    fitness = float(matched.mean())
    rmse = float(np.sqrt(np.mean(distances[matched] ** 2))) if matched.any() else float("inf")
    return transform, fitness, rmse


def _kabsch(source, target) -> np.ndarray:
    """Least-squares rigid transform (no scaling) taking ``source`` onto ``target``."""
    source_mean, target_mean = source.mean(axis=0), target.mean(axis=0)
    # einsum's own loops, not BLAS: a BLAS product over n points rounds with the thread count
    covariance = np.einsum("ni,nj->ij", source - source_mean, target - target_mean)
    left, _, right = np.linalg.svd(covariance)
    sign = np.sign(np.linalg.det(right.T @ left.T)) or 1.0
    rotation = right.T @ np.diag([1.0, 1.0, sign]) @ left.T
    transform = np.eye(4)
    transform[:3, :3] = rotation
    transform[:3, 3] = target_mean - rotation @ source_mean
    return transform
