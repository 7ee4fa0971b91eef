"""The statistical flake representation of a paint: clusters per slice and mip level (§2.4).

For every flake slice and every mip level (2 × 2 box filter of the original
slice data, down to 1 × 1) the colours are clustered by
:func:`otmorph.paints.octree.octree_clusters` in CIELAB. The renderer's
textures follow §2.4.1 and §3.3.2, one row per (level, slice), level 0's
slices first:

* ``cdf`` (rows, c_max): the cumulative probabilities of the clusters; the
  columns past a slice's l clusters repeat its last value (1);
* ``inverse_cdf`` (rows, steps): for u_j = (j + ½) / steps the cluster index
  i with cdf[i − 1] ≤ u_j < cdf[i] (thesis: 500 steps);
* ``box_corners`` (rows, 2 c_max, 3): columns 2i and 2i + 1 the low and high
  corner of cluster i's box (CIELAB; unused columns 0);
* ``random`` (480 × 480 by default): uniform values in [0, 1), read with
  repeat wrapping at (u, v) and at (u, v) + o_j for the three offsets o_j.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np

from otmorph.paints.color import linear_rgb_to_lab
from otmorph.paints.octree import ColorClusters, octree_clusters

MAX_CLUSTERS = 50
INVERSE_CDF_STEPS = 500
RANDOM_SIZE = 480
# o_1, o_2, o_3 of §2.4.2: fixed, inside (0, 1)², far from each other and from (0, 0).
OFFSETS = np.array([[0.3183, 0.6180], [0.5772, 0.1414], [0.7854, 0.8660]])


@dataclass(frozen=True)
class PaintStatistics:
    """The representation of one paint.

    Attributes
    ----------
    clusters : list of list of ColorClusters
        ``clusters[level][slice]``.
    sizes : list of (int, int)
        (height, width) of each mip level.
    cdf : (levels × slices, c_max) float32
    inverse_cdf : (levels × slices, steps) int16
    box_corners : (levels × slices, 2 c_max, 3) float32, CIELAB
    random : (r, r) float32 in [0, 1)
    offsets : (3, 2) float64
    max_clusters : int
    """

    clusters: list
    sizes: list
    cdf: np.ndarray
    inverse_cdf: np.ndarray
    box_corners: np.ndarray
    random: np.ndarray
    offsets: np.ndarray
    max_clusters: int

    @property
    def num_slices(self) -> int:
        return len(self.clusters[0])

    def row(self, level: int, slice_index: int) -> int:
        """The texture row of (level, slice)."""
        return level * self.num_slices + slice_index

    def nbytes(self) -> int:
        """Memory of the textures a renderer holds (CDF, box corners, random)."""
        return int(self.cdf.nbytes + self.box_corners.nbytes + self.random.nbytes)


def mip_levels(image: np.ndarray) -> list[np.ndarray]:
    """Level 0 = ``image`` (h, w, 3); each next level averages 2 × 2 blocks, down to 1 × 1.

    An odd side drops its last row or column (the level below covers it).
    """
    levels = [np.asarray(image, dtype=np.float64)]
    while levels[-1].shape[0] > 1 or levels[-1].shape[1] > 1:
        current = levels[-1]
        height, width = max(current.shape[0] // 2, 1), max(current.shape[1] // 2, 1)
        rows = 2 if current.shape[0] > 1 else 1
        columns = 2 if current.shape[1] > 1 else 1
        cropped = current[: height * rows, : width * columns]
        # the 2 × 2 (or 2 × 1) block mean as strided sums: five times faster than .mean()
        blocks = [cropped[r::rows, c::columns] for r in range(rows) for c in range(columns)]
        total = blocks[0].copy()
        for block in blocks[1:]:
            total += block
        levels.append(total / len(blocks))
    return levels


def paint_statistics(
    flakes: np.ndarray,
    max_clusters: int = MAX_CLUSTERS,
    levels: int | None = None,
    inverse_steps: int = INVERSE_CDF_STEPS,
    random_size: int = RANDOM_SIZE,
    seed: int = 0,
    on_slice=None,
    workers: int = 1,
) -> PaintStatistics:
    """Compute the representation of a flake BTF.

    Parameters
    ----------
    flakes : (slices, height, width, 3) float
        Linear Rec.709 RGB slices.
    max_clusters : int
        c_max (default 50).
    levels : int, optional
        Mip levels to keep (default: all, down to 1 × 1).
    inverse_steps : int
        Steps of the inverse CDF (default 500, §3.3.2).
    random_size : int
        Side of the random texture (default 480, the AxF slice size).
    seed : int
        Seeds the random texture.
    on_slice : callable, optional
        Called with the number of slices done (progress).
    workers : int
        Processes clustering slices at once (slices are independent; the
        result does not depend on it).
    """
    flakes = np.asarray(flakes)
    if flakes.ndim != 4 or flakes.shape[-1] != 3 or 0 in flakes.shape:
        raise ValueError(
            f"flakes: expected (slices, height, width, 3), no empty axis, received {flakes.shape}"
        )
    if not np.isfinite(flakes).all():
        raise ValueError("flakes: values must be finite")
    if max_clusters < 1 or inverse_steps < 1 or random_size < 1:
        raise ValueError(
            f"max_clusters, inverse_steps, random_size: expected ≥ 1, received "
            f"{max_clusters}, {inverse_steps}, {random_size}"
        )
    if workers < 1:
        raise ValueError(f"workers: expected ≥ 1, received {workers}")
    all_sizes = [tuple(level.shape[:2]) for level in mip_levels(flakes[0])]
    if levels is not None and not 1 <= levels <= len(all_sizes):
        raise ValueError(f"levels: expected 1 … {len(all_sizes)}, received {levels}")
    jobs = [(image, max_clusters, levels) for image in flakes]
    per_slice = []
    if workers == 1:
        for index, job in enumerate(jobs):
            per_slice.append(_slice_clusters(job))
            if on_slice is not None:
                on_slice(index + 1)
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            for index, result in enumerate(pool.map(_slice_clusters, jobs)):
                per_slice.append(result)
                if on_slice is not None:
                    on_slice(index + 1)
    clusters = [list(level) for level in zip(*per_slice, strict=True)]
    sizes = all_sizes[: len(clusters)]
    rows = [c for level in clusters for c in level]
    cdf = np.ones((len(rows), max_clusters))
    boxes = np.zeros((len(rows), 2 * max_clusters, 3))
    for row, cluster in enumerate(rows):
        cumulative = np.cumsum(cluster.probabilities)
        cumulative[-1] = 1.0
        cdf[row, : len(cluster)] = cumulative
        boxes[row, 0 : 2 * len(cluster) : 2] = cluster.low
        boxes[row, 1 : 2 * len(cluster) : 2] = cluster.high
    steps = (np.arange(inverse_steps) + 0.5) / inverse_steps
    inverse = np.stack([cluster_of(row_cdf, steps) for row_cdf in cdf]).astype(np.int16)
    random = np.random.default_rng([seed, 2024]).random((random_size, random_size))
    return PaintStatistics(
        clusters,
        sizes,
        cdf.astype(np.float32),
        inverse,
        boxes.astype(np.float32),
        random.astype(np.float32),
        OFFSETS.copy(),
        max_clusters,
    )


def _slice_clusters(job) -> list[ColorClusters]:
    """The clusters of every mip level of one slice (a picklable unit of work)."""
    image, max_clusters, levels = job
    pyramid = mip_levels(image)[:levels]
    return [
        octree_clusters(linear_rgb_to_lab(level.reshape(-1, 3)), max_clusters) for level in pyramid
    ]


def cluster_of(cdf_row: np.ndarray, values: np.ndarray) -> np.ndarray:
    """The first column whose cumulative value exceeds each of ``values`` (the shader's walk)."""
    cdf_row = np.asarray(cdf_row, dtype=np.float64)
    return np.minimum(np.searchsorted(cdf_row, values, side="right"), len(cdf_row) - 1)


__all__ = [
    "INVERSE_CDF_STEPS",
    "MAX_CLUSTERS",
    "OFFSETS",
    "ColorClusters",
    "PaintStatistics",
    "cluster_of",
    "mip_levels",
    "paint_statistics",
]
