"""Which way up a scan stands, judged against its predecessor: the height profile test.

A rigid registration scored by overlap alone cannot tell a plant from the
same plant upside down when its organs moved between the scans: a flat
rosette whose leaves rose from near horizontal to 40° overlaps its
predecessor better flipped (0.63) than in its true pose (0.10). Up is a
property of the plant, so each candidate pose is tested on the plant's own
structure: its *height profile* along the output frame's up direction, set
against the predecessor's.

The profile of a cloud along a direction ``up`` is, in ``bins`` equal slices
of the height (between its 1st and 99th percentiles, so that a few stray
points do not stretch it), the share of the points in each slice and their
mean distance from the vertical line through the centroid (in units of the
cloud's mean distance). A plant keeps its profile's character as it grows:
a narrow base and a wide crown, a stem below a rosette, a pot below the
stem, whatever the plant is. Turned upside down, the profile runs backwards.
So a pose is *upright* when the aligned scan's profile is closer to the
predecessor's than the same profile reversed; nothing is assumed about what
the profile of a plant looks like, only that it is one plant at two times.

The distance of two profiles is the Wasserstein-1 distance of the two height
distributions (in units of the height range) plus the mean difference of the
spreads, weighted by the slices' mass.

In the registration suite (``benchmarks/registration.py``: 27 pairs of
consecutive scans, organ plants whose leaves rise, droop, touch or are
named, each also in a pot with soil, the ci preset and tomato4d's day pairs)
every true pose is judged upright, with margins (reversed − as aligned) of
0.07–1.00. Absolute estimates of up from one scan alone (the narrow end of
the cloud, the correlation of height and radius, the skew of the heights,
the direction whose profile best matches the predecessor's) were more than
90° wrong on 4 to 14 of 24 such scans, and a pot turns the narrow-end rule
round; so the test is relative: it decides between a pose and its flip, not
the axis. The search proposes the axis.

Limit: the test compares a pose with its exact flip, so a pose some 20° from
a flip, between two scans of very different shape (a flat rosette and the
same rosette with its leaves risen to a cone), can still be judged upright;
the alignment's height re-anchoring at the base is what refuses those.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from otmorph.arrays import checked_points

PROFILE_BINS = 10


@dataclass(frozen=True)
class HeightProfile:
    """A cloud's mass and spread by height along one direction.

    Attributes
    ----------
    mass : (bins,) float64
        Share of the points in each slice of the height, bottom first; sums to 1.
    spread : (bins,) float64
        Mean distance of the slice's points from the vertical line through the
        centroid, in units of the whole cloud's mean distance (0 for an empty slice).
    """

    mass: np.ndarray
    spread: np.ndarray

    def reversed(self) -> HeightProfile:
        """The profile of the same cloud turned upside down."""
        return HeightProfile(self.mass[::-1].copy(), self.spread[::-1].copy())


@dataclass(frozen=True)
class UprightTest:
    """A pose's height profile against its predecessor's, as aligned and reversed.

    Attributes
    ----------
    as_aligned : float
        Profile distance of the aligned scan to the predecessor.
    reversed : float
        The same with the aligned scan's profile reversed (the pose turned upside down).
    """

    as_aligned: float
    reversed: float

    @property
    def upright(self) -> bool:
        """True when the pose matches the predecessor better as it stands than upside down."""
        return self.as_aligned <= self.reversed


def height_profile(points: np.ndarray, up: np.ndarray, bins: int = PROFILE_BINS) -> HeightProfile:
    """The height profile of ``points`` along ``up`` (see the module docstring).

    Parameters
    ----------
    points : (n, 3) float64
    up : (3,) float64
        The up direction; need not be of unit length.
    bins : int
        Number of height slices.
    """
    points = checked_points(points, "points", minimum=2)
    up = np.asarray(up, dtype=float)
    if up.shape != (3,) or not np.linalg.norm(up) > 0:
        raise ValueError(f"up: expected a non-zero (3,) vector, received {up!r}")
    if bins < 2:
        raise ValueError(f"bins: expected ≥ 2, received {bins}")
    up = up / np.linalg.norm(up)
    centred = points - points.mean(axis=0)
    heights = centred @ up
    radii = np.linalg.norm(centred - heights[:, None] * up, axis=1)
    low, high = np.percentile(heights, [1.0, 99.0])
    span = high - low
    if not span > 0:
        slices = np.zeros(len(points), dtype=np.intp)
    else:
        slices = np.clip(((heights - low) / span * bins).astype(np.intp), 0, bins - 1)
    counts = np.bincount(slices, minlength=bins)
    mean_radius = float(radii.mean()) or 1.0
    spread = np.bincount(slices, weights=radii, minlength=bins) / np.maximum(counts, 1)
    return HeightProfile(counts / len(points), spread / mean_radius)


def profile_distance(first: HeightProfile, second: HeightProfile) -> float:
    """Wasserstein-1 distance of the height distributions plus the mass-weighted spread difference.

    Both terms are in units of their profile (height range, mean radius), so
    the distance is between 0 and about 2 for any two clouds.
    """
    if first.mass.shape != second.mass.shape:
        raise ValueError(
            f"second: expected a profile of {first.mass.size} slices, received {second.mass.size}"
        )
    bins = first.mass.size
    height_term = float(np.abs(np.cumsum(first.mass - second.mass)).sum()) / bins
    weights = 0.5 * (first.mass + second.mass)
    spread_term = float(np.sum(weights * np.abs(first.spread - second.spread)))
    return height_term + spread_term


def upright_test(
    aligned: np.ndarray, predecessor: HeightProfile | np.ndarray, up: np.ndarray
) -> UprightTest:
    """Whether ``aligned`` stands the way its predecessor does along ``up``.

    Parameters
    ----------
    aligned : (n, 3) float64
        The later scan under the pose being tested.
    predecessor : HeightProfile or (m, 3) float64
        The earlier scan (or its profile along ``up``, when many poses are tested).
    up : (3,) float64
        The output frame's up direction.
    """
    if not isinstance(predecessor, HeightProfile):
        predecessor = height_profile(predecessor, up)
    profile = height_profile(aligned, up, predecessor.mass.size)
    return UprightTest(
        profile_distance(profile, predecessor),
        profile_distance(profile.reversed(), predecessor),
    )
