"""The leave-one-out evaluation picture: reconstructions coloured by their error.

One row per reconstructed scan, titled with the scan and its time; left the
segment-wise reconstruction, right the no-segmentation baseline, each in two
side views, every point coloured by its distance to the nearest point of the
scan (dark blue = 0, through green and yellow, to red = the largest distance
of either method in any row), so the torn leaves of the baseline stand out.
A colour bar under the rows gives the scale in unit-cube units.
"""

from __future__ import annotations

import numpy as np

from otmorph.render.annotations import TEXT_HEIGHT, colour_bar, text_strip
from otmorph.render.point_views import SideViews

SEPARATOR = 6


def error_colors(distances: np.ndarray, largest: float) -> np.ndarray:
    """(k, 3) colours of a blue–green–yellow–red ramp for distances in [0, largest]."""
    stops = np.array([[0.15, 0.2, 0.6], [0.1, 0.7, 0.4], [0.95, 0.9, 0.2], [0.9, 0.15, 0.1]])
    position = np.clip(distances / max(largest, 1e-300), 0.0, 1.0) * (len(stops) - 1)
    lower = np.minimum(position.astype(int), len(stops) - 2)
    fraction = (position - lower)[:, None]
    return (1 - fraction) * stops[lower] + fraction * stops[lower + 1]


def evaluation_figure(
    rows, up_axis: str = "z", size: int = 240, titles=None, scale: float = 1.0
) -> np.ndarray:
    """Render the picture.

    Parameters
    ----------
    rows : list of (scan, segmentwise, segmentwise_distances, baseline, baseline_distances)
        Per reconstructed scan: the scan (n, 3), the two reconstructions (k, 3) and
        their points' distances to the scan (k,).
    up_axis : {"x", "y", "z"}
    size : int
        Pixels per square view.
    titles : list of str, optional
        One title per row (default "scan 1", "scan 2", …).
    scale : float
        Unit-cube units per scan unit, for the colour bar's labels.

    Returns
    -------
    (height, 4 × size + gap, 3) float64 in [0, 1]
    """
    if not rows:
        raise ValueError("rows: expected at least one reconstructed scan, received none")
    titles = titles or [f"scan {index + 1}" for index in range(len(rows))]
    if len(titles) != len(rows):
        raise ValueError(f"titles: expected {len(rows)} (one per row), received {len(titles)}")
    largest = max(float(max(row[2].max(), row[4].max())) for row in rows)
    width = 4 * size + SEPARATOR
    half = 2 * size
    header = np.concatenate(
        [
            text_strip("segment-wise (two side views)", half),
            np.ones((TEXT_HEIGHT, SEPARATOR, 3)),
            text_strip("one global transport, the baseline", half),
        ],
        axis=1,
    )
    parts = [header]
    for title, (scan, segmentwise, segmentwise_distances, baseline, baseline_distances) in zip(
        titles, rows, strict=True
    ):
        side = SideViews(np.concatenate([scan, segmentwise, baseline]), up_axis, size)
        left = side.draw(segmentwise, error_colors(segmentwise_distances, largest))
        right = side.draw(baseline, error_colors(baseline_distances, largest))
        gap = np.ones((size, SEPARATOR, 3))
        parts += [text_strip(title, width), np.concatenate([*left, gap, *right], axis=1)]
    parts.append(
        colour_bar(
            lambda values: error_colors(values, 1.0),
            width,
            "0",
            f"{largest * scale:.3g}",
            "distance of each point to the nearest point of the real scan (unit cube)",
        )
    )
    return np.concatenate(parts, axis=0)
