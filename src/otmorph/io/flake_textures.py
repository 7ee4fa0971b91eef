"""The flake texture bundle on disk: ``cdf``, ``inverse_cdf``, ``box_corners``, ``random`` EXRs.

One paint's statistics and every realised mix are written in this layout, so a
renderer reads both the same way.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from otmorph.io.images import write_exr
from otmorph.paints.statistics import FlakeTextures

# The bundle's files, <name>.exr each, in the order of write_flake_textures' outputs.
FLAKE_TEXTURE_NAMES = ("cdf", "inverse_cdf", "box_corners", "random")


def write_flake_textures(
    textures: FlakeTextures,
    attributes: dict[str, object],
    output_cdf: str | Path,
    output_inverse_cdf: str | Path,
    output_box_corners: str | Path,
    output_random: str | Path,
) -> None:
    """Write ``textures`` as four float32 EXRs, each atomically.

    Parameters
    ----------
    textures : FlakeTextures
    attributes : dict
        Header attributes of the CDF, inverse-CDF and box-corner textures
        (the random texture carries none: it is shared and weight-independent).
    output_cdf : path
        (rows, width, 1).
    output_inverse_cdf : path
        (rows, steps, 1), the int16 cluster indices as floats.
    output_box_corners : path
        (rows, 2 width, 3), CIELAB.
    output_random : path
        (r, r, 1) in [0, 1).
    """
    write_exr(output_cdf, textures.cdf[:, :, None], attributes)
    write_exr(output_inverse_cdf, textures.inverse_cdf[:, :, None].astype(np.float32), attributes)
    write_exr(output_box_corners, textures.box_corners, attributes)
    write_exr(output_random, textures.random[:, :, None])
