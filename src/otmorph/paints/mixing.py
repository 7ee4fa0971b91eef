"""Interpolatable flake statistics of two or more paints by optimal transport (thesis §3.4).

For every texture row (mip level × flake slice) the cluster centres of two
paints are matched by an exact transport problem in CIELAB with Euclidean
cost (eq. 3.8–3.12). Every x_ij > 0 of the optimal plan becomes one
*interpolatable cluster* E_ij = (C_i, D_j) with probability x_ij: at most
n_s + n_t − 1 per row, since the network simplex returns a vertex of the
transport polytope. A realisation for weights (α, β) moves each box to the
corners l = α g + β h, l' = α g' + β h' (eq. 3.14–3.15); the probabilities,
and so the CDF textures, stay those of the plan.

Three or more paints (§3.4.3): the material of the paints so far is realised
at equal weights (½, ½ for two) and its realised centres are matched against
the next paint's, so that the clusters become tuples (C_i, D_j, F_l). Each
further paint repeats this.

Separate interpolation (§3.4.4), chosen by ``mode``:

* ``full``: every flake channel and every other parameter follows the weights;
* ``lightness``: only the flakes' L* follows them; their a*, b* and all other
  parameters stay the first paint's (thesis Fig. 3.3);
* ``hue``: the flakes' a*, b* and all other parameters follow the weights, the
  flakes' L* stays the first paint's (Fig. 3.4);
* ``no_hue``: as ``full``, with the flakes' a*, b* set to 0 (white sparkles,
  Fig. 3.5).

With extrapolating weights the two corners may cross; the box is then the
one they span (per channel the smaller value is the low corner), and L* is
clamped at 0 (no negative lightness).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy.spatial.distance import cdist

from otmorph.config import WEIGHT_SUM_TOLERANCE
from otmorph.paints.statistics import ClusterTable, FlakeTextures, flake_textures
from otmorph.transport import solve_exact

MIX_MODES = ("full", "lightness", "hue", "no_hue")


@dataclass(frozen=True)
class InterpolatableFlakes:
    """The interpolatable clusters of P paints, row by row.

    Attributes
    ----------
    row_offsets : (rows + 1,) int64
        Row r's clusters are ``row_offsets[r] : row_offsets[r + 1]``; rows are
        level-major as in :class:`otmorph.paints.statistics.ClusterTable`.
    probabilities : (n,) float64
        x_ij (or y_kl …); per row they sum to 1.
    corners : (n, P, 2, 3) float64
        Per cluster and paint the low and high corner of that paint's box, CIELAB.
    sources : (n, P) int64
        Per cluster the index, within its row, of each paint's cluster.
    sizes : list of (int, int)
        (height, width) per mip level.
    num_slices : int
    """

    row_offsets: np.ndarray
    probabilities: np.ndarray
    corners: np.ndarray
    sources: np.ndarray
    sizes: list
    num_slices: int

    @property
    def num_paints(self) -> int:
        return self.corners.shape[1]

    @property
    def num_rows(self) -> int:
        return len(self.row_offsets) - 1

    def clusters_per_row(self) -> np.ndarray:
        return np.diff(self.row_offsets)

    def centres(self, weights: np.ndarray) -> np.ndarray:
        """(n, 3) centres of the boxes realised (mode ``full``) at ``weights``."""
        low, high = realise_corners(self, weights)
        return 0.5 * (low + high)

    def nbytes(self) -> int:
        """Memory of what a renderer holds to realise any weights (float32 textures)."""
        width = int(self.clusters_per_row().max())
        cdf = self.num_rows * width * 4
        corners = self.num_paints * self.num_rows * 2 * width * 3 * 4
        return cdf + corners

    def to_arrays(self) -> dict[str, np.ndarray]:
        return {
            "row_offsets": self.row_offsets,
            "probabilities": self.probabilities,
            "corners": self.corners,
            "sources": self.sources,
            "sizes": np.array(self.sizes, dtype=np.int64).reshape(-1, 2),
            "num_slices": np.array(self.num_slices, dtype=np.int64),
        }

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray]) -> InterpolatableFlakes:
        return cls(
            np.asarray(arrays["row_offsets"], dtype=np.int64),
            np.asarray(arrays["probabilities"], dtype=np.float64),
            np.asarray(arrays["corners"], dtype=np.float64),
            np.asarray(arrays["sources"], dtype=np.int64),
            [tuple(int(v) for v in size) for size in arrays["sizes"]],
            int(arrays["num_slices"]),
        )


def single_paint(table: ClusterTable) -> InterpolatableFlakes:
    """One paint as a material of 1-tuples: the start of the iteration."""
    local = np.arange(len(table.probabilities)) - np.repeat(
        table.row_offsets[:-1], np.diff(table.row_offsets)
    )
    return InterpolatableFlakes(
        table.row_offsets.copy(),
        table.probabilities.copy(),
        np.stack([table.low, table.high], axis=1)[:, None],
        local[:, None].astype(np.int64),
        list(table.sizes),
        table.num_slices,
    )


def add_paint(
    material: InterpolatableFlakes, table: ClusterTable, solver: str = "network_simplex"
) -> tuple[InterpolatableFlakes, list[dict]]:
    """Match ``material`` realised at equal weights against one more paint, row by row.

    Parameters
    ----------
    material : InterpolatableFlakes
        P paints so far (P = 1: one paint's clusters).
    table : ClusterTable
        The next paint's clusters, with the same levels and slices.
    solver : {"network_simplex", "cbc"}
        Passed to :func:`otmorph.transport.solve_exact`.

    Returns
    -------
    InterpolatableFlakes
        P + 1 paints.
    list of dict
        Per row: clusters on both sides, non-zeros of the plan, the transport
        cost (W1 in CIELAB units) and the plan's marginal error.
    """
    if material.sizes != list(table.sizes) or material.num_slices != table.num_slices:
        raise ValueError(
            f"table: expected {material.num_slices} slices at mip sizes {material.sizes} like "
            f"the paints before it, received {table.num_slices} slices at {list(table.sizes)}"
        )
    equal = np.full(material.num_paints, 1.0 / material.num_paints)
    centres = material.centres(equal)
    target_centres = 0.5 * (table.low + table.high)
    offsets, probabilities, corners, sources, diagnostics = [0], [], [], [], []
    for row in range(material.num_rows):
        mine = slice(int(material.row_offsets[row]), int(material.row_offsets[row + 1]))
        theirs = table.rows(row)
        result = solve_exact(
            material.probabilities[mine],
            table.probabilities[theirs],
            cdist(centres[mine], target_centres[theirs]),
            solver=solver,
        )
        # row-major: the new clusters come ordered by (material cluster, paint cluster)
        source, target = np.nonzero(result.plan > 0)
        offsets.append(offsets[-1] + len(source))
        probabilities.append(result.plan[source, target])
        new_corners = np.stack([table.low[theirs][target], table.high[theirs][target]], axis=1)
        corners.append(
            np.concatenate([material.corners[mine][source], new_corners[:, None]], axis=1)
        )
        sources.append(np.column_stack([material.sources[mine][source], target]))
        n_source, n_target = mine.stop - mine.start, theirs.stop - theirs.start
        diagnostics.append(
            {
                "row": row,
                "source_clusters": n_source,
                "target_clusters": n_target,
                "interpolatable_clusters": len(source),
                "vertex_bound": n_source + n_target - 1,
                "cost": result.value,
                "marginal_error": result.marginal_error,
            }
        )
    mixed = InterpolatableFlakes(
        np.array(offsets, dtype=np.int64),
        np.concatenate(probabilities),
        np.concatenate(corners),
        np.concatenate(sources).astype(np.int64),
        list(material.sizes),
        material.num_slices,
    )
    return mixed, diagnostics


def interpolatable_flakes(
    tables: list[ClusterTable], solver: str = "network_simplex", on_paint=None
) -> tuple[InterpolatableFlakes, list[list[dict]]]:
    """The interpolatable material of two or more paints (iteratively, §3.4.3).

    Parameters
    ----------
    tables : list of ClusterTable
        The paints' clusters, in mix order (the first is the "source" of the
        separate-interpolation modes).
    solver : {"network_simplex", "cbc"}
    on_paint : callable, optional
        Called with (paints done, paints, seconds of that step) after each added paint.

    Returns
    -------
    InterpolatableFlakes
    list of list of dict
        Per added paint (the second, third, …), the per-row diagnostics of :func:`add_paint`.
    """
    if len(tables) < 2:
        raise ValueError(f"tables: expected two or more paints, received {len(tables)}")
    material = single_paint(tables[0])
    steps = []
    for index, table in enumerate(tables[1:], start=2):
        started = time.perf_counter()
        material, diagnostics = add_paint(material, table, solver)
        steps.append(diagnostics)
        if on_paint is not None:
            on_paint(index, len(tables), time.perf_counter() - started)
    return material, steps


def checked_weights(weights, paints: int) -> np.ndarray:
    """``weights`` as (paints,) float64 summing to 1, or a ValueError naming ``weights``."""
    values = np.asarray(weights, dtype=np.float64)
    if values.shape != (paints,) or not np.isfinite(values).all():
        raise ValueError(
            f"weights: expected {paints} finite numbers (one per paint), received {weights!r}"
        )
    if abs(values.sum() - 1.0) > WEIGHT_SUM_TOLERANCE:
        raise ValueError(f"weights: expected a sum of 1, received {weights!r} (sum {values.sum()})")
    return values


def mode_weights(weights, mode: str = "full") -> tuple[np.ndarray, np.ndarray]:
    """Per-channel flake weights and the weights of the other parameters for ``mode``.

    Returns
    -------
    flake : (P, 3) float64
        Column c weighs the paints' box corners in CIELAB channel c.
    parameters : (P,) float64
        Weighs the analytic parameters and the colour table.
    """
    if mode not in MIX_MODES:
        raise ValueError(f"mode: expected one of {MIX_MODES}, received {mode!r}")
    weights = np.asarray(weights, dtype=np.float64)
    first = np.zeros_like(weights)
    first[0] = 1.0
    flake = np.repeat(weights[:, None], 3, axis=1)
    parameters = weights
    if mode == "lightness":
        flake[:, 1:] = first[:, None]
        parameters = first
    elif mode == "hue":
        flake[:, 0] = first
    return flake, parameters


def realise_corners(
    material: InterpolatableFlakes, weights, mode: str = "full"
) -> tuple[np.ndarray, np.ndarray]:
    """The low and high corners (n, 3) of every cluster realised at ``weights``.

    Parameters
    ----------
    material : InterpolatableFlakes
    weights : (P,) array_like
        One weight per paint, summing to 1; values outside [0, 1] extrapolate.
    mode : {"full", "lightness", "hue", "no_hue"}
    """
    weights = checked_weights(weights, material.num_paints)
    flake, _ = mode_weights(weights, mode)
    # a sum over the few paints written out: no BLAS, so no thread-dependent rounding
    realised = material.corners[:, 0] * flake[0]
    for paint in range(1, material.num_paints):
        realised += material.corners[:, paint] * flake[paint]
    low = np.minimum(realised[:, 0], realised[:, 1])
    high = np.maximum(realised[:, 0], realised[:, 1])
    np.maximum(low[:, 0], 0.0, out=low[:, 0])
    np.maximum(high[:, 0], 0.0, out=high[:, 0])
    if mode == "no_hue":
        low[:, 1:] = 0.0
        high[:, 1:] = 0.0
    return low, high


class FlakeRealiser:
    """Realisations of an interpolatable material as shader textures, fast enough for interaction.

    The CDF and inverse-CDF textures do not depend on the weights and are
    built once; a realisation only writes the box corners (§3.4.2).

    Parameters
    ----------
    material : InterpolatableFlakes
    random : (r, r) float32
        The random texture.
    offsets : (3, 2) float64
        o1 … o3.
    inverse_steps : int
        Steps of the inverse CDF.
    """

    def __init__(
        self, material: InterpolatableFlakes, random: np.ndarray, offsets, inverse_steps: int
    ):
        self.material = material
        counts = material.clusters_per_row()
        self.width = int(counts.max())
        rows = []
        for row in range(material.num_rows):
            mine = slice(int(material.row_offsets[row]), int(material.row_offsets[row + 1]))
            probabilities = material.probabilities[mine]
            empty = np.zeros((len(probabilities), 3))
            rows.append((probabilities, empty, empty))
        self.cdf, self.inverse_cdf, _ = flake_textures(rows, self.width, inverse_steps)
        # Every paint's low and high corners laid out once as two contiguous blocks per
        # paint, (P, 2, rows, width · 3): a realisation is then a few passes over
        # contiguous float32 rows into reused buffers, and one interleave into the
        # texture layout. Broadcasting a 3-vector over (…, 3) instead runs numpy's inner
        # loop 3 elements at a time, 5–10× slower.
        row_of = np.repeat(np.arange(material.num_rows), counts)
        column = np.arange(len(row_of)) - material.row_offsets[row_of]
        self._rows = material.num_rows
        corners = np.zeros(
            (material.num_paints, 2, material.num_rows, self.width, 3), dtype=np.float32
        )
        for paint in range(material.num_paints):
            for corner in range(2):
                corners[paint, corner, row_of, column] = material.corners[:, paint, corner]
        self._corners = corners.reshape(material.num_paints, 2 * self._rows, 3 * self.width)
        self._sum = np.empty((2 * self._rows, 3 * self.width), dtype=np.float32)
        self._term = np.empty_like(self._sum)
        self._box = np.empty_like(self._sum)
        self.random = np.asarray(random, dtype=np.float32)
        self.offsets = np.asarray(offsets, dtype=np.float64)

    def box_corners(self, weights, mode: str = "full", out: np.ndarray | None = None):
        """(rows, 2 width, 3) float32: the box-corner texture at ``weights``.

        The boxes of :func:`realise_corners`, computed in float32. With all
        weights ≥ 0 the corners cannot cross and L* stays ≥ 0, so the swap and
        the clamp run only when a weight is negative.

        Parameters
        ----------
        out : (rows, 2 width, 3) float32, optional
            Written in place and returned (what an interactive caller reuses).
        """
        weights = checked_weights(weights, self.material.num_paints)
        flake, _ = mode_weights(weights, mode)
        shape = (self._rows, 2 * self.width, 3)
        if out is None:
            out = np.empty(shape, dtype=np.float32)
        elif out.shape != shape or out.dtype != np.float32 or not out.flags.c_contiguous:
            raise ValueError(
                f"out: expected a C-contiguous float32 array of shape {shape}, received "
                f"{out.dtype} {out.shape}"
            )
        tiles = np.tile(flake.astype(np.float32), (1, self.width))  # (P, 3 width)
        np.multiply(self._corners[0], tiles[0], out=self._sum)
        for paint in range(1, len(tiles)):
            np.multiply(self._corners[paint], tiles[paint], out=self._term)
            self._sum += self._term
        realised = self._sum.reshape(2, self._rows, self.width, 3)
        if (weights < 0).any():
            box = self._box.reshape(2, self._rows, self.width, 3)
            np.minimum(realised[0], realised[1], out=box[0])
            np.maximum(realised[0], realised[1], out=box[1])
            np.maximum(box[..., 0], 0.0, out=box[..., 0])
            realised = box
        if mode == "no_hue":
            realised[..., 1:] = 0.0
        # interleave low and high corners, one 12-byte colour at a time
        colour = np.dtype((np.void, 12))
        texture = out.view(colour).reshape(self._rows, self.width, 2)
        texture[:, :, 0] = realised[0].view(colour).reshape(self._rows, self.width)
        texture[:, :, 1] = realised[1].view(colour).reshape(self._rows, self.width)
        return out

    def realise(self, weights, mode: str = "full") -> FlakeTextures:
        """The flake textures of the realisation at ``weights``."""
        return FlakeTextures(
            list(self.material.sizes),
            self.material.num_slices,
            self.cdf,
            self.inverse_cdf,
            self.box_corners(weights, mode),
            self.random,
            self.offsets,
        )


__all__ = [
    "MIX_MODES",
    "FlakeRealiser",
    "InterpolatableFlakes",
    "add_paint",
    "checked_weights",
    "interpolatable_flakes",
    "mode_weights",
    "realise_corners",
    "single_paint",
]
