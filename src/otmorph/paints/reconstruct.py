"""The CPU reference of the shader: a flake slice rebuilt from the statistics (§2.4.2, §3.3.2).

Per pixel (texture coordinate (u, v) at the pixel centre): a random value r
read from the random texture (nearest texel, repeat wrapping) picks the
cluster by walking the CDF row (the first column whose cumulative value
exceeds r); three more random values read at (u, v) + o_j place the colour
inside the cluster's box (CIELAB), which is converted to linear Rec.709 RGB.
Between angle steps the four neighbouring slices' colours are blended
bilinearly. Deterministic: the only randomness is the stored texture.
"""

from __future__ import annotations

import numpy as np

from otmorph.paints.color import lab_to_linear_rgb
from otmorph.paints.slice_grid import SliceGrid
from otmorph.paints.statistics import FlakeTextures, cluster_of

LOOKUPS = ("cdf", "inverse_cdf")


def reconstruct_slice(
    statistics: FlakeTextures,
    slice_index: int,
    level: int = 0,
    size=None,
    return_clusters: bool = False,
    lookup: str = "cdf",
):
    """Slice ``slice_index`` at mip ``level``, (height, width, 3) linear RGB.

    Parameters
    ----------
    size : (int, int), optional
        Output (height, width); default the level's size. Any size works: the
        random texture repeats.
    return_clusters : bool
        Also return the (height, width) cluster index of every pixel.
    lookup : {"cdf", "inverse_cdf"}
        How the random value picks the cluster: walking the CDF row (exact,
        Golla and Klein's shader), or reading the inverse-CDF texture at step
        ⌊r · steps⌋ (the thesis' faster shader, §3.3.2; what otmorph's GLSL
        shader does — a value within a step of a CDF boundary can pick the
        neighbouring cluster).
    """
    if lookup not in LOOKUPS:
        raise ValueError(f"lookup: expected one of {LOOKUPS}, received {lookup!r}")
    if not 0 <= level < len(statistics.sizes):
        raise ValueError(f"level: expected 0 … {len(statistics.sizes) - 1}, received {level}")
    if not 0 <= slice_index < statistics.num_slices:
        raise ValueError(
            f"slice_index: expected 0 … {statistics.num_slices - 1}, received {slice_index}"
        )
    height, width = statistics.sizes[level] if size is None else size
    if height < 1 or width < 1:
        raise ValueError(f"size: expected positive (height, width), received {size}")
    u = (np.arange(width) + 0.5) / width
    v = (np.arange(height) + 0.5) / height
    uu, vv = np.meshgrid(u, v)
    row = statistics.row(level, slice_index)
    pick = _read(statistics.random, uu, vv)
    if lookup == "cdf":
        cluster = cluster_of(statistics.cdf[row], pick)
    else:
        steps = statistics.inverse_cdf.shape[1]
        step = np.minimum(np.floor(pick * steps).astype(np.int64), steps - 1)
        cluster = statistics.inverse_cdf[row, step].astype(np.int64)
    low = statistics.box_corners[row, 2 * cluster].astype(np.float64)
    high = statistics.box_corners[row, 2 * cluster + 1].astype(np.float64)
    inside = np.stack(
        [_read(statistics.random, uu + du, vv + dv) for du, dv in statistics.offsets], axis=-1
    )
    colors = lab_to_linear_rgb(low + (high - low) * inside)
    return (colors, cluster) if return_clusters else colors


def reconstruct_at_angles(
    statistics: FlakeTextures,
    grid: SliceGrid,
    theta_f: float,
    theta_i: float,
    level: int = 0,
    size=None,
    lookup: str = "cdf",
) -> np.ndarray:
    """Flake colours at (θ_F, θ_I) in radians: the bilinear blend of the 4 nearest slices.

    Angles beyond the stored steps clamp to the last slice of their row.
    """
    step_f, step_i = 0.5 * np.pi / grid.num_thetaF, 0.5 * np.pi / grid.num_thetaI
    position_i = min(max(theta_i / step_i, 0.0), grid.max_thetaI - 1)
    row_low = int(np.floor(position_i))
    row_high = min(row_low + 1, grid.max_thetaI - 1)
    weight_i = position_i - row_low
    blended = 0.0
    for row, row_weight in ((row_low, 1.0 - weight_i), (row_high, weight_i)):
        if row_weight == 0.0:
            continue
        first, stop = grid.thetaFI_sliceLUT[row], grid.thetaFI_sliceLUT[row + 1]
        position_f = min(max(theta_f / step_f, 0.0), stop - first - 1)
        column_low = int(np.floor(position_f))
        column_high = min(column_low + 1, stop - first - 1)
        weight_f = position_f - column_low
        for column, weight in ((column_low, 1.0 - weight_f), (column_high, weight_f)):
            if weight > 0.0:
                colors = reconstruct_slice(statistics, first + column, level, size, lookup=lookup)
                blended = blended + row_weight * weight * colors
    return blended


# Reads are nudged this far (in texels) past the coordinate: the pixel centres of lower mip
# levels fall exactly on texel edges of the random texture, where float32 on the GPU and
# float64 here would otherwise round to different texels.
TEXEL_NUDGE = 1e-3


def _read(texture: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Nearest-texel reads with repeat wrapping at texture coordinates (u, v)."""
    size_v, size_u = texture.shape
    columns = np.floor(np.mod(u, 1.0) * size_u + TEXEL_NUDGE).astype(np.int64) % size_u
    rows = np.floor(np.mod(v, 1.0) * size_v + TEXEL_NUDGE).astype(np.int64) % size_v
    return texture[rows, columns].astype(np.float64)
