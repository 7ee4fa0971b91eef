"""A segmentation figure in the manner of thesis Fig. 4.6, rasterised with numpy.

Points are drawn coloured by segment in two orthographic side views (up axis
vertical, looking along each horizontal axis); the hierarchy is drawn on top
as white lines between segment centroids, with a dot per segment (ringed for
the root). A virtual root sits below the lowest point. Pure numpy, so the
picture is byte-deterministic; written as PNG by :mod:`otmorph.io.images`.
"""

from __future__ import annotations

import numpy as np

from otmorph.plants.axes import up_index
from otmorph.plants.segment import Segmentation
from otmorph.render.point_views import SideViews


def segment_colors(count: int) -> np.ndarray:
    """(count, 3) well-separated colours in [0, 1] (golden-ratio hues), fixed per index."""
    hues = np.mod(np.arange(count) * 0.618033988749895 + 0.1, 1.0)
    value = np.where(np.arange(count) % 2 == 0, 0.95, 0.75)
    sector = hues * 6.0
    k = np.mod(np.array([5.0, 3.0, 1.0])[None, :] + sector[:, None], 6.0)
    ramp = np.clip(np.minimum(k, 4.0 - k), 0.0, 1.0)
    return value[:, None] * (1.0 - 0.75 * ramp)


def segmentation_figure(
    points: np.ndarray, segmentation: Segmentation, up_axis: str = "z", size: int = 400
) -> np.ndarray:
    """Render the figure.

    Parameters
    ----------
    points : (n, 3) float64
    segmentation : Segmentation
    up_axis : {"x", "y", "z"}
    size : int
        Height of the image in pixels; two square views side by side.

    Returns
    -------
    (size, 2 * size, 3) float64 in [0, 1]
    """
    points = np.asarray(points, dtype=np.float64)
    up = up_index(up_axis)
    colors = segment_colors(segmentation.count)
    centroids = np.zeros((segmentation.count, 3))
    sizes = segmentation.sizes()
    for dimension in range(3):
        sums = np.bincount(
            segmentation.point_segments, points[:, dimension], minlength=segmentation.count
        )
        centroids[:, dimension] = np.divide(sums, np.maximum(sizes, 1))
    if segmentation.virtual_root:
        centroids[segmentation.root] = points.mean(axis=0)
        centroids[segmentation.root, up] = points[:, up].min()
    side = SideViews(points, up_axis, size)
    views = side.draw(points, colors[segmentation.point_segments])
    for view, image in enumerate(views):
        node_row, node_column = side.pixels(centroids, view)
        for child, parent in enumerate(segmentation.parents):
            if parent >= 0:
                _line(
                    image,
                    node_row[parent],
                    node_column[parent],
                    node_row[child],
                    node_column[child],
                )
        for segment in range(segmentation.count):
            radius = 4 if segment == segmentation.root else 3
            _disc(image, node_row[segment], node_column[segment], radius + 1, (1.0, 1.0, 1.0))
            _disc(image, node_row[segment], node_column[segment], radius, colors[segment])
    return np.concatenate(views, axis=1)


def _line(image, row0, column0, row1, column1, color=(1.0, 1.0, 1.0)) -> None:
    steps = int(max(abs(row1 - row0), abs(column1 - column0))) + 1
    rows = np.round(np.linspace(row0, row1, steps)).astype(int)
    columns = np.round(np.linspace(column0, column1, steps)).astype(int)
    image[rows, columns] = color


def _disc(image, row, column, radius, color) -> None:
    size_r, size_c = image.shape[:2]
    rows, columns = np.ogrid[:size_r, :size_c]
    mask = (rows - row) ** 2 + (columns - column) ** 2 <= radius**2
    image[mask] = color
