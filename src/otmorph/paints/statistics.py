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
class FlakeTextures:
    """What the shader reads to rebuild flake slices: one row per (level, slice).

    Attributes
    ----------
    sizes : list of (int, int)
        (height, width) of each mip level.
    num_slices : int
        Slices per level.
    cdf : (levels × slices, width) float32
        Cumulative cluster probabilities; columns past a row's clusters are 1.
    inverse_cdf : (levels × slices, steps) int16
    box_corners : (levels × slices, 2 width, 3) float32, CIELAB
    random : (r, r) float32 in [0, 1)
    offsets : (3, 2) float64
    """

    sizes: list
    num_slices: int
    cdf: np.ndarray
    inverse_cdf: np.ndarray
    box_corners: np.ndarray
    random: np.ndarray
    offsets: np.ndarray

    def row(self, level: int, slice_index: int) -> int:
        """The texture row of (level, slice)."""
        return level * self.num_slices + slice_index

    def nbytes(self) -> int:
        """Memory of the textures a renderer holds (CDF, box corners, random)."""
        return int(self.cdf.nbytes + self.box_corners.nbytes + self.random.nbytes)


@dataclass(frozen=True)
class PaintStatistics(FlakeTextures):
    """The representation of one paint: its textures and the clusters behind them.

    Attributes
    ----------
    clusters : list of list of ColorClusters
        ``clusters[level][slice]``.
    max_clusters : int
        c_max, the width of the CDF texture.
    """

    clusters: list
    max_clusters: int

    def table(self) -> ClusterTable:
        """The clusters of every row as one flat table."""
        rows = [cluster for level in self.clusters for cluster in level]
        return ClusterTable(
            np.cumsum([0] + [len(cluster) for cluster in rows]),
            np.concatenate([cluster.counts for cluster in rows]),
            np.concatenate([cluster.probabilities for cluster in rows]),
            np.concatenate([cluster.low for cluster in rows]),
            np.concatenate([cluster.high for cluster in rows]),
            [tuple(size) for size in self.sizes],
            self.num_slices,
        )


@dataclass(frozen=True)
class ClusterTable:
    """The clusters of every (level, slice) row in flat arrays, as stored in ``clusters.npz``.

    Attributes
    ----------
    row_offsets : (rows + 1,) int64
        Row r's clusters are ``row_offsets[r] : row_offsets[r + 1]``.
    counts : (n,) int64
        Pixels per cluster.
    probabilities : (n,) float64
        Per row they sum to 1.
    low, high : (n, 3) float64
        Colour box corners, CIELAB.
    sizes : list of (int, int)
        (height, width) per mip level.
    num_slices : int
    """

    row_offsets: np.ndarray
    counts: np.ndarray
    probabilities: np.ndarray
    low: np.ndarray
    high: np.ndarray
    sizes: list
    num_slices: int

    @property
    def num_rows(self) -> int:
        return len(self.row_offsets) - 1

    def rows(self, index: int) -> slice:
        """The clusters of row ``index``."""
        return slice(int(self.row_offsets[index]), int(self.row_offsets[index + 1]))

    def to_arrays(self) -> dict[str, np.ndarray]:
        return {
            "row_offsets": self.row_offsets.astype(np.int64),
            "counts": self.counts.astype(np.int64),
            "probabilities": self.probabilities,
            "low": self.low,
            "high": self.high,
            "sizes": np.array(self.sizes, dtype=np.int64).reshape(-1, 2),
            "num_slices": np.array(self.num_slices, dtype=np.int64),
        }

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray], name: str = "clusters") -> ClusterTable:
        """The table from :meth:`to_arrays`' arrays, checked (``name`` goes in the message)."""
        expected = ("row_offsets", "counts", "probabilities", "low", "high", "sizes", "num_slices")
        missing = [key for key in expected if key not in arrays]
        if missing:
            raise ValueError(f"{name}: missing arrays {missing}")
        offsets = np.asarray(arrays["row_offsets"], dtype=np.int64)
        total = int(offsets[-1]) if len(offsets) else -1
        sizes = [tuple(int(v) for v in size) for size in np.asarray(arrays["sizes"])]
        num_slices = int(arrays["num_slices"])
        if (
            len(offsets) != len(sizes) * num_slices + 1
            or offsets[0] != 0
            or np.any(np.diff(offsets) < 1)
            or any(np.shape(arrays[key])[:1] != (total,) for key in expected[1:5])
        ):
            raise ValueError(
                f"{name}: expected {len(sizes)} levels × {num_slices} slices of non-empty rows "
                f"and {total} clusters in every array, received offsets of length {len(offsets)} "
                f"and arrays of lengths "
                f"{[len(arrays[key]) for key in expected[1:5]]}"
            )
        return cls(
            offsets,
            np.asarray(arrays["counts"], dtype=np.int64),
            np.asarray(arrays["probabilities"], dtype=np.float64),
            np.asarray(arrays["low"], dtype=np.float64),
            np.asarray(arrays["high"], dtype=np.float64),
            sizes,
            num_slices,
        )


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
    rows = [c for level in clusters for c in level]
    textures = flake_textures(
        [(cluster.probabilities, cluster.low, cluster.high) for cluster in rows],
        max_clusters,
        inverse_steps,
    )
    random = np.random.default_rng([seed, 2024]).random((random_size, random_size))
    return PaintStatistics(
        all_sizes[: len(clusters)],
        len(flakes),
        *textures,
        random.astype(np.float32),
        OFFSETS.copy(),
        clusters,
        max_clusters,
    )


def flake_textures(rows, width: int, inverse_steps: int = INVERSE_CDF_STEPS):
    """The CDF, inverse-CDF and box-corner textures of clusters given row by row.

    Parameters
    ----------
    rows : sequence of (probabilities (l,), low (l, 3), high (l, 3))
        One entry per texture row, l ≤ ``width`` clusters each.
    width : int
        Columns of the CDF texture (c_max for one paint).
    inverse_steps : int
        Steps of the inverse CDF.

    Returns
    -------
    cdf : (rows, width) float32
    inverse_cdf : (rows, steps) int16
    box_corners : (rows, 2 width, 3) float32
    """
    cdf = np.ones((len(rows), width))
    boxes = np.zeros((len(rows), 2 * width, 3))
    for row, (probabilities, low, high) in enumerate(rows):
        if len(probabilities) > width:
            raise ValueError(
                f"rows[{row}]: expected ≤ {width} clusters, received {len(probabilities)}"
            )
        cumulative = np.cumsum(probabilities)
        cumulative[-1] = 1.0
        cdf[row, : len(probabilities)] = cumulative
        boxes[row, 0 : 2 * len(probabilities) : 2] = low
        boxes[row, 1 : 2 * len(probabilities) : 2] = high
    steps = (np.arange(inverse_steps) + 0.5) / inverse_steps
    inverse = np.stack([cluster_of(row_cdf, steps) for row_cdf in cdf]).astype(np.int16)
    return cdf.astype(np.float32), inverse, boxes.astype(np.float32)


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
    "ClusterTable",
    "ColorClusters",
    "FlakeTextures",
    "PaintStatistics",
    "cluster_of",
    "flake_textures",
    "mip_levels",
    "paint_statistics",
]
