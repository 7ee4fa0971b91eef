"""Paint directories: the measured-paint input format (mirrors AxF CarPaint2).

::

    <paint>/
      paint.yaml          analytic parameters and slice grid (see below)
      color_table.exr     χ(θ_h, θ_i), RGB float; x indexes θ_h over [0°, 90°],
                          y indexes θ_i over [0°, 90°]
      flakes/0000.exr     one RGB float slice per angle combination, in the
      flakes/0001.exr     slice order of the grid (:mod:`otmorph.paints.slice_grid`)
      …

``paint.yaml``::

    format: otmorph-paint/1
    color_space: linear_rec709      # linear RGB, Rec.709/sRGB primaries, D65 white
    diffuse: 0.05                   # CT_diffuse, the Lambertian albedo a
    lobes:                          # CT_coeffs, CT_spreads, CT_F0s per lobe
      - {specular: 0.6, spread: 0.08, f0: 0.9}
    clearcoat_ior: 1.5
    slice_grid: {num_thetaF: 4, num_thetaI: 3, max_thetaI: 3, thetaFI_sliceLUT: [0, 3, 5, 6]}
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from otmorph.errors import InputFileError
from otmorph.io.artifacts import write_bytes
from otmorph.io.images import read_image, write_exr
from otmorph.paints.slice_grid import SliceGrid

PAINT_FORMAT = "otmorph-paint/1"
COLOR_SPACES = ("linear_rec709",)
_SLICE_NAME = re.compile(r"^\d{4}\.exr$")
_SLICE_STEM = re.compile(r"^\d{4}\.[A-Za-z]+$")
_PAINT_KEYS = {"format", "color_space", "diffuse", "lobes", "clearcoat_ior", "slice_grid"}
_LOBE_KEYS = ("specular", "spread", "f0")


@dataclass(frozen=True)
class PaintMeasurement:
    """A measured paint as read from its directory.

    Attributes
    ----------
    diffuse : float
        Lambertian albedo a (≥ 0).
    lobes : (K, 3) float64
        Per Cook-Torrance lobe: specular coefficient s_k (≥ 0), spread α_k (> 0)
        and F0_k (in [0, 1]).
    clearcoat_ior : float
        Refractive index of the clear coat (≥ 1).
    grid : SliceGrid
        Angular layout of the flake slices.
    color_table : (rows, columns, 3) float32
        χ(θ_h, θ_i), linear RGB.
    flakes : (num_slices, height, width, 3) float32
        Flake BTF slices, linear RGB, finite and non-negative.
    color_space : str
        Colour space of ``color_table`` and ``flakes``.
    """

    diffuse: float
    lobes: np.ndarray
    clearcoat_ior: float
    grid: SliceGrid
    color_table: np.ndarray
    flakes: np.ndarray
    color_space: str = "linear_rec709"

    def parameters(self) -> dict[str, object]:
        """The analytic parameters and grid as plain values (the ``paint.yaml`` content)."""
        return {
            "format": PAINT_FORMAT,
            "color_space": self.color_space,
            "diffuse": float(self.diffuse),
            "lobes": [
                {key: float(value) for key, value in zip(_LOBE_KEYS, lobe, strict=True)}
                for lobe in self.lobes
            ],
            "clearcoat_ior": float(self.clearcoat_ior),
            "slice_grid": self.grid.to_dict(),
        }


def read_paint_directory(
    path: str | Path, on_slice: Callable[[int, int], None] | None = None
) -> PaintMeasurement:
    """Read and validate a paint directory.

    Parameters
    ----------
    path : str or Path
        The paint directory.
    on_slice : callable, optional
        Called with (slices read, slice count) after each slice (progress).

    Raises
    ------
    InputFileError
        Naming the file (``paint.yaml``, ``color_table.exr`` or the slice),
        what was expected and what was found: missing or extra slices, slices
        of differing sizes or channel counts, non-finite or negative values,
        unknown or missing keys.
    """
    directory = Path(path)
    if not directory.is_dir():
        raise InputFileError(directory, "paint directory does not exist")
    parameters_path = directory / "paint.yaml"
    parameters = _read_parameters(parameters_path)
    color_table = read_image(directory / "color_table.exr", require_float=True)
    _check_rgb(directory / "color_table.exr", color_table)
    color_table = color_table[:, :, :3]
    _check_values(directory / "color_table.exr", color_table)
    flakes = _read_slices(directory / "flakes", parameters["grid"], on_slice)
    return PaintMeasurement(color_table=color_table, flakes=flakes, **parameters)


def _read_parameters(path: Path) -> dict[str, object]:
    if not path.is_file():
        raise InputFileError(path, "paint parameters file does not exist")
    try:
        document = yaml.safe_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as error:
        raise InputFileError(path, f"not valid YAML ({error})") from None
    if not isinstance(document, dict):
        raise InputFileError(path, f"expected a mapping, found {type(document).__name__}")
    unknown, missing = set(document) - _PAINT_KEYS, _PAINT_KEYS - set(document)
    if unknown or missing:
        raise InputFileError(
            path,
            f"keys differ from {sorted(_PAINT_KEYS)}: unknown {sorted(unknown)}, "
            f"missing {sorted(missing)}",
        )
    if document["format"] != PAINT_FORMAT:
        raise InputFileError(
            path, f"format: expected '{PAINT_FORMAT}', found {document['format']!r}"
        )
    if document["color_space"] not in COLOR_SPACES:
        raise InputFileError(
            path, f"color_space: expected one of {COLOR_SPACES}, found {document['color_space']!r}"
        )
    diffuse = _number(path, "diffuse", document["diffuse"], minimum=0.0)
    ior = _number(path, "clearcoat_ior", document["clearcoat_ior"], minimum=1.0)
    lobes_value = document["lobes"]
    if not isinstance(lobes_value, list) or not lobes_value:
        raise InputFileError(path, f"lobes: expected a non-empty list, found {lobes_value!r}")
    lobes = []
    for index, lobe in enumerate(lobes_value):
        if not isinstance(lobe, dict) or set(lobe) != set(_LOBE_KEYS):
            raise InputFileError(
                path, f"lobes[{index}]: expected keys {list(_LOBE_KEYS)}, found {lobe!r}"
            )
        lobes.append(
            [
                _number(path, f"lobes[{index}].specular", lobe["specular"], minimum=0.0),
                _number(path, f"lobes[{index}].spread", lobe["spread"], minimum=0.0, strict=True),
                _number(path, f"lobes[{index}].f0", lobe["f0"], minimum=0.0, maximum=1.0),
            ]
        )
    try:
        grid = SliceGrid.from_dict(document["slice_grid"])
    except (ValueError, TypeError) as error:
        raise InputFileError(path, str(error)) from None
    return {
        "diffuse": diffuse,
        "lobes": np.array(lobes, dtype=np.float64),
        "clearcoat_ior": ior,
        "grid": grid,
        "color_space": document["color_space"],
    }


def _number(path, key, value, minimum=None, maximum=None, strict=False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not np.isfinite(value):
        raise InputFileError(path, f"{key}: expected a finite number, found {value!r}")
    if minimum is not None and (value < minimum or (strict and value == minimum)):
        relation = ">" if strict else "≥"
        raise InputFileError(path, f"{key}: expected {relation} {minimum}, found {value}")
    if maximum is not None and value > maximum:
        raise InputFileError(path, f"{key}: expected ≤ {maximum}, found {value}")
    return float(value)


def _read_slices(folder: Path, grid: SliceGrid, on_slice=None) -> np.ndarray:
    if not folder.is_dir():
        raise InputFileError(folder, "flake slice folder does not exist")
    expected = [f"{index:04d}.exr" for index in range(grid.num_slices)]
    present = sorted(entry.name for entry in folder.iterdir() if not entry.name.startswith("."))
    missing = sorted(set(expected) - set(present))
    extra = sorted(set(present) - set(expected))
    stand_ins = [
        name for name in extra if Path(name).stem + ".exr" in missing and _SLICE_STEM.match(name)
    ]
    if stand_ins:
        raise InputFileError(
            folder / stand_ins[0],
            f"flake slices must be float OpenEXR files named {Path(stand_ins[0]).stem}.exr; "
            f"found {', '.join(stand_ins[:5])} instead (8-bit pictures are display-referred "
            "and clipped at 1: convert the measurement to linear float EXR)",
        )
    if missing:
        raise InputFileError(
            folder,
            f"the slice grid needs {grid.num_slices} slices 0000.exr.."
            f"{grid.num_slices - 1:04d}.exr; missing {', '.join(missing[:5])}"
            + (" …" if len(missing) > 5 else ""),
        )
    if extra:
        kind = "slices beyond the grid" if all(_SLICE_NAME.match(n) for n in extra) else "files"
        raise InputFileError(
            folder,
            f"unexpected {kind} {', '.join(extra[:5])}; the grid has "
            f"{grid.num_slices} slices (float EXR named NNNN.exr)",
        )
    first = None
    slices = None
    for index, name in enumerate(expected):
        slice_path = folder / name
        pixels = read_image(slice_path, require_float=True)
        _check_rgb(slice_path, pixels)
        pixels = pixels[:, :, :3]
        if first is None:
            first = (slice_path, pixels.shape)
            slices = np.empty((grid.num_slices, *pixels.shape), dtype=np.float32)
        elif pixels.shape != first[1]:
            raise InputFileError(
                slice_path,
                f"slice is {pixels.shape[1]}×{pixels.shape[0]}, but "
                f"{first[0].name} is {first[1][1]}×{first[1][0]}; all slices must match",
            )
        _check_values(slice_path, pixels)
        slices[index] = pixels
        if on_slice is not None:
            on_slice(index + 1, grid.num_slices)
    return slices


def _check_rgb(path: Path, pixels: np.ndarray) -> None:
    if pixels.shape[2] not in (3, 4):
        raise InputFileError(path, f"expected RGB (3 or 4 channels), found {pixels.shape[2]}")


def _check_values(path: Path, pixels: np.ndarray) -> None:
    finite = np.isfinite(pixels)
    if not finite.all():
        row, column, _ = np.argwhere(~finite)[0]
        raise InputFileError(
            path,
            f"{int((~finite).sum())} pixel values are NaN or infinite, the first at pixel "
            f"(x {column}, y {row}); expected finite linear RGB",
        )
    negative = pixels < 0
    if negative.any():
        row, column, _ = np.argwhere(negative)[0]
        raise InputFileError(
            path,
            f"{int(negative.sum())} pixel values are negative (minimum "
            f"{float(pixels.min()):.4g}, the first at pixel (x {column}, y {row})); "
            "expected ≥ 0 linear RGB",
        )


def write_paint_directory(path: str | Path, paint: PaintMeasurement) -> None:
    """Write ``paint`` in the paint-directory format (each file atomically)."""
    directory = Path(path)
    (directory / "flakes").mkdir(parents=True, exist_ok=True)
    text = yaml.safe_dump(paint.parameters(), sort_keys=True, default_flow_style=None)
    write_bytes(directory / "paint.yaml", text.encode("utf-8"))
    write_exr(directory / "color_table.exr", paint.color_table)
    for index, pixels in enumerate(paint.flakes):
        write_exr(directory / "flakes" / f"{index:04d}.exr", pixels)
