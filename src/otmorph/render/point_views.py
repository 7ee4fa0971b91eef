"""Orthographic side views of coloured points, rasterised with numpy (byte-deterministic)."""

from __future__ import annotations

import numpy as np

from otmorph.plants.axes import up_index

BACKGROUND = 0.08


class SideViews:
    """Two orthographic views (up axis vertical, looking along each horizontal axis).

    Parameters
    ----------
    bounds_points : (n, 3) float64
        Points whose bounding box (plus 8 %) fills the views.
    up_axis : {"x", "y", "z"}
    size : int
        Pixels per square view.
    """

    def __init__(self, bounds_points: np.ndarray, up_axis: str = "z", size: int = 400):
        bounds_points = np.asarray(bounds_points, dtype=np.float64)
        self.up = up_index(up_axis)
        self.horizontal = [axis for axis in range(3) if axis != self.up]
        self.size = size
        low, high = bounds_points.min(axis=0), bounds_points.max(axis=0)
        self.span = float(max(np.max(high - low), 1e-12)) * 1.08
        self.centre = 0.5 * (low + high)

    def pixels(self, coordinates: np.ndarray, view: int) -> tuple[np.ndarray, np.ndarray]:
        """Row and column of each point in view ``view`` (0 or 1), clipped to the image."""
        across, size = self.horizontal[view], self.size
        column = (coordinates[:, across] - self.centre[across]) / self.span * (size - 1)
        row = 0.5 * size - (coordinates[:, self.up] - self.centre[self.up]) / self.span * (size - 1)
        return (
            np.clip(row.astype(int), 0, size - 1),
            np.clip((column + 0.5 * size).astype(int), 0, size - 1),
        )

    def draw(self, points: np.ndarray, colors: np.ndarray) -> list[np.ndarray]:
        """The two views (size, size, 3) in [0, 1], far points drawn first, 2 × 2 splats."""
        points = np.asarray(points, dtype=np.float64)
        views = []
        for view, across in enumerate(self.horizontal):
            image = np.full((self.size, self.size, 3), BACKGROUND)
            row, column = self.pixels(points, view)
            order = np.argsort(points[:, 3 - self.up - across], kind="stable")
            for dr in (0, 1):
                for dc in (0, 1):
                    image[
                        np.clip(row[order] + dr, 0, self.size - 1),
                        np.clip(column[order] + dc, 0, self.size - 1),
                    ] = colors[order]
            views.append(image)
        return views
