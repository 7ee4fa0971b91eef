"""The aligned scans side by side: each scan over its predecessor, in two side views."""

from __future__ import annotations

import numpy as np

from otmorph.render.point_views import SideViews

PREVIOUS_COLOR = (0.55, 0.55, 0.55)
SCAN_COLOR = (0.95, 0.55, 0.1)
ROW_GAP = 4  # white pixels between rows


def alignment_figure(clouds: list[np.ndarray], up_axis: str = "z", size: int = 300) -> np.ndarray:
    """One row per scan: the scan (orange) drawn over its predecessor (grey), two views.

    Every row shares the bounds of all scans, so a scan that did not align
    shows beside, above or across its predecessor. The first row shows the
    first scan alone.

    Parameters
    ----------
    clouds : list of (n_i, 3) float64
        The aligned scans in time order.
    up_axis : {"x", "y", "z"}
    size : int
        Pixels per square view.

    Returns
    -------
    (rows × size + gaps, 2 × size, 3) float64 in [0, 1]
    """
    if not clouds:
        raise ValueError("clouds: expected at least one scan, received none")
    side = SideViews(np.concatenate(clouds), up_axis, size)
    rows = []
    for index, cloud in enumerate(clouds):
        previous = clouds[index - 1] if index else np.zeros((0, 3))
        points = np.concatenate([previous, cloud])
        colors = np.concatenate(
            [np.tile(PREVIOUS_COLOR, (len(previous), 1)), np.tile(SCAN_COLOR, (len(cloud), 1))]
        )
        rows.append(np.concatenate(side.draw(points, colors), axis=1))
        if index < len(clouds) - 1:
            rows.append(np.ones((ROW_GAP, 2 * size, 3)))
    return np.concatenate(rows, axis=0)
