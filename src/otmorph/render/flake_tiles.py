"""Pictures of flake slices: central crops side by side, exposed alike, as sRGB (numpy only)."""

from __future__ import annotations

import numpy as np

from otmorph.paints.color import linear_to_srgb

GAP = 4  # pixels of white between tiles


def central_crop(image: np.ndarray, size: int) -> np.ndarray:
    """The central ``size`` × ``size`` (or smaller, if the image is) part of (h, w, 3)."""
    side = min(size, image.shape[0], image.shape[1])
    top, left = (image.shape[0] - side) // 2, (image.shape[1] - side) // 2
    return image[top : top + side, left : left + side]


def tile_row(images: list[np.ndarray], size: int, exposure_from: np.ndarray | None = None):
    """Central crops of linear-RGB slices side by side, one exposure for the whole row.

    Parameters
    ----------
    images : list of (h, w, 3) linear RGB
    size : int
        Side of each crop (pixels).
    exposure_from : (h, w, 3), optional
        The image whose 99.5th percentile maps to 0.5 (default: all of ``images``),
        so that the median flake is visible and the brightest ones saturate.

    Returns
    -------
    (side, n side + (n − 1) GAP, 3) float64 sRGB in [0, 1]
    """
    reference = np.concatenate([image.ravel() for image in images])
    if exposure_from is not None:
        reference = np.asarray(exposure_from).ravel()
    exposure = 0.5 / max(float(np.percentile(reference, 99.5)), 1e-6)
    crops = [
        linear_to_srgb(np.clip(central_crop(image, size) * exposure, 0, 1)) for image in images
    ]
    gap = np.ones((crops[0].shape[0], GAP, 3))
    pieces = [piece for crop in crops for piece in (crop, gap)][:-1]
    return np.concatenate(pieces, axis=1)


def stack_rows(rows: list[np.ndarray]) -> np.ndarray:
    """Rows of tiles one above the other with a white gap between them."""
    gap = np.ones((GAP, rows[0].shape[1], 3))
    pieces = [piece for row in rows for piece in (row, gap)][:-1]
    return np.concatenate(pieces, axis=0)
