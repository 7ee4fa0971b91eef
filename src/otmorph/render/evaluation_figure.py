"""The leave-one-out evaluation picture: reconstructions coloured by their error.

One row per reconstructed scan; left the segment-wise reconstruction, right
the no-segmentation baseline, each in two side views, every point coloured
by its distance to the nearest point of the scan (dark blue = 0, through
green and yellow, to red = the row's largest distance of either method), so
the torn leaves of the baseline stand out.
"""

from __future__ import annotations

import numpy as np

from otmorph.render.point_views import SideViews

SEPARATOR = 6


def error_colors(distances: np.ndarray, largest: float) -> np.ndarray:
    """(k, 3) colours of a blue–green–yellow–red ramp for distances in [0, largest]."""
    stops = np.array([[0.15, 0.2, 0.6], [0.1, 0.7, 0.4], [0.95, 0.9, 0.2], [0.9, 0.15, 0.1]])
    position = np.clip(distances / max(largest, 1e-300), 0.0, 1.0) * (len(stops) - 1)
    lower = np.minimum(position.astype(int), len(stops) - 2)
    fraction = (position - lower)[:, None]
    return (1 - fraction) * stops[lower] + fraction * stops[lower + 1]


def evaluation_figure(rows, up_axis: str = "z", size: int = 240) -> np.ndarray:
    """Render the picture.

    Parameters
    ----------
    rows : list of (scan, segmentwise, segmentwise_distances, baseline, baseline_distances)
        Per reconstructed scan: the scan (n, 3), the two reconstructions (k, 3) and
        their points' distances to the scan (k,).
    up_axis : {"x", "y", "z"}
    size : int
        Pixels per square view.

    Returns
    -------
    (rows × size + gaps, 4 × size + gap, 3) float64 in [0, 1]
    """
    if not rows:
        raise ValueError("rows: expected at least one reconstructed scan, received none")
    images = []
    for scan, segmentwise, segmentwise_distances, baseline, baseline_distances in rows:
        side = SideViews(np.concatenate([scan, segmentwise, baseline]), up_axis, size)
        largest = float(max(segmentwise_distances.max(), baseline_distances.max()))
        left = side.draw(segmentwise, error_colors(segmentwise_distances, largest))
        right = side.draw(baseline, error_colors(baseline_distances, largest))
        gap = np.ones((size, SEPARATOR, 3))
        images.append(np.concatenate([*left, gap, *right], axis=1))
    width = images[0].shape[1]
    spaced = []
    for image in images:
        spaced += [image, np.ones((SEPARATOR, width, 3))]
    return np.concatenate(spaced[:-1], axis=0)
