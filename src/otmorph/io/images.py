"""Float images (EXR) and 8-bit pictures (PNG) through OpenImageIO."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import OpenImageIO as oiio

from otmorph.errors import InputFileError
from otmorph.io.artifacts import atomic_path

# OpenImageIO stamps the current time into EXR headers; a fixed value keeps
# the files byte-deterministic.
_FIXED_DATETIME = "1980:01:01 00:00:00"


_FLOAT_TYPES = ("half", "float", "double")


def read_image(path: str | Path, require_float: bool = False) -> np.ndarray:
    """Read an image as float32.

    Parameters
    ----------
    path : str or Path
        Any format OpenImageIO reads (EXR, PNG, TIFF, ...).
    require_float : bool
        Refuse images whose stored pixels are not floating point (measured
        radiance: an 8-bit picture is display-referred and clipped at 1).

    Returns
    -------
    (height, width, channels) float32
        Pixel values as stored for float formats; integer formats are scaled
        to [0, 1] by OpenImageIO.
    """
    path = Path(path)
    if not path.is_file():
        raise InputFileError(path, "file does not exist")
    image_input = oiio.ImageInput.open(str(path))
    if image_input is None:
        raise InputFileError(path, f"not a readable image ({oiio.geterror() or 'unknown format'})")
    try:
        spec = image_input.spec()
        if require_float and str(spec.format) not in _FLOAT_TYPES:
            raise InputFileError(
                path,
                f"expected floating-point pixels (OpenEXR half or float, linear RGB), found "
                f"{image_input.format_name()} with {spec.format} pixels; 8-bit pictures are "
                "display-referred and clipped at 1, so they cannot stand for measured radiance",
            )
        pixels = image_input.read_image(0, 0, 0, spec.nchannels, oiio.FLOAT)
        if pixels is None:
            raise InputFileError(path, f"image data is unreadable ({image_input.geterror()})")
    finally:
        image_input.close()
    pixels = np.asarray(pixels, dtype=np.float32)
    if pixels.ndim == 2:
        pixels = pixels[:, :, None]
    return pixels


def write_exr(
    path: str | Path, pixels: np.ndarray, attributes: dict[str, object] | None = None
) -> None:
    """Write a float32 EXR atomically and byte-deterministically.

    Parameters
    ----------
    path : str or Path
        Destination ending in ``.exr``.
    pixels : (height, width) or (height, width, channels) array
        Stored as 32-bit float, zip compressed.
    attributes : dict, optional
        Extra header attributes (str, int, float, or lists of them).
    """
    pixels = np.asarray(pixels, dtype=np.float32)
    if pixels.ndim == 2:
        pixels = pixels[:, :, None]
    if pixels.ndim != 3 or pixels.shape[2] < 1:
        raise ValueError(
            f"pixels: expected (height, width[, channels]), received shape {pixels.shape}"
        )
    height, width, channels = pixels.shape
    spec = oiio.ImageSpec(width, height, channels, oiio.FLOAT)
    spec.attribute("compression", "zip")
    spec.attribute("DateTime", _FIXED_DATETIME)
    for name, value in (attributes or {}).items():
        spec.attribute(name, value)
    _write(path, spec, pixels)


def write_png(path: str | Path, pixels: np.ndarray) -> None:
    """Write an 8-bit PNG atomically from values in [0, 1] (clipped)."""
    pixels = np.asarray(pixels, dtype=np.float64)
    if pixels.ndim == 2:
        pixels = pixels[:, :, None]
    quantised = np.round(np.clip(pixels, 0.0, 1.0) * 255.0).astype(np.uint8)
    height, width, channels = quantised.shape
    spec = oiio.ImageSpec(width, height, channels, oiio.UINT8)
    _write(path, spec, quantised)


def _write(path: str | Path, spec: oiio.ImageSpec, pixels: np.ndarray) -> None:
    with atomic_path(path) as temporary:
        output = oiio.ImageOutput.create(str(temporary))
        if output is None:
            raise OSError(f"{path}: OpenImageIO cannot write this format ({oiio.geterror()})")
        try:
            if not output.open(str(temporary), spec):
                raise OSError(f"{path}: cannot open for writing ({output.geterror()})")
            if not output.write_image(np.ascontiguousarray(pixels)):
                raise OSError(f"{path}: writing failed ({output.geterror()})")
        finally:
            output.close()
