"""Material export: USD car-paint materials of paints and of realised mixes (paint_export,
mix_export), each beside its texture bundle, with a .usdz package."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from otmorph.io.artifacts import read_npz
from otmorph.io.images import read_image, write_exr
from otmorph.io.usd_material import CarPaintMaterial, write_car_paint_material, write_usdz
from otmorph.paints.analytic import lobes_from_dicts
from otmorph.paints.color import lab_to_linear_rgb
from otmorph.stages.logs import stage_logger


def export_paint_material(
    paint: str,
    ingest: str | Path,
    paint_summary: str | Path,
    statistics_summary: str | Path,
    textures: dict[str, str | Path],
    output_color_table: str | Path,
    output_usda: str | Path,
    output_usdz: str | Path,
) -> None:
    """paint_export: one measured paint as a USD material beside its statistics' textures.

    Parameters
    ----------
    textures : dict
        ``cdf``, ``box_corners`` paths (read for the preview colour); all of
        the bundle must lie in ``textures/`` beside ``output_usda``.
    output_color_table : path
        ``textures/color_table.exr`` (linear Rec.709 RGB), written from the ingest.
    """
    parameters = json.loads(Path(paint_summary).read_text(encoding="utf-8"))["parameters"]
    statistics = json.loads(Path(statistics_summary).read_text(encoding="utf-8"))
    color_table = read_npz(ingest, ["color_table"])["color_table"]
    write_exr(output_color_table, color_table)
    _write_material(
        parameters,
        statistics["slice_grid"],
        statistics["max_clusters"],
        len(statistics["levels"]),
        statistics["offsets"],
        color_table,
        textures,
        f"otmorph car paint '{paint}' (statistical flakes, thesis ch. 2)",
        output_usda,
        output_usdz,
    )


def export_mix_material(
    mix: str,
    realised_summary: str | Path,
    textures: dict[str, str | Path],
    output_usda: str | Path,
    output_usdz: str | Path,
) -> None:
    """mix_export: one realised mix as a USD material beside its textures."""
    summary = json.loads(Path(realised_summary).read_text(encoding="utf-8"))
    weights = ", ".join(
        f"{name} {weight:g}"
        for name, weight in zip(summary["paints"], summary["weights"], strict=True)
    )
    _write_material(
        summary["parameters"],
        summary["slice_grid"],
        summary["width"],
        len(summary["levels"]),
        summary["offsets"],
        read_image(textures["color_table"]),
        textures,
        f"otmorph mix '{mix}' realised at {weights} (mode {summary['mode']}, thesis ch. 3)",
        output_usda,
        output_usdz,
    )


def _write_material(
    parameters,
    slice_grid,
    columns,
    levels,
    offsets,
    color_table,
    textures,
    documentation,
    output_usda,
    output_usdz,
) -> None:
    lobes = lobes_from_dicts(parameters["lobes"])
    cdf = read_image(textures["cdf"])[:, :, 0]
    boxes = read_image(textures["box_corners"])
    slices = int(slice_grid["thetaFI_sliceLUT"][-1])
    flake = _mean_flake_color(cdf[:slices], boxes[:slices])
    table = np.asarray(color_table, dtype=np.float64)[..., :3].reshape(-1, 3).mean(axis=0)
    preview = parameters["diffuse"] * table + flake
    material = CarPaintMaterial(
        float(parameters["diffuse"]),
        lobes,
        float(parameters["clearcoat_ior"]),
        slice_grid,
        int(columns),
        int(levels),
        np.asarray(offsets, dtype=np.float64),
        preview,
        documentation,
    )
    write_car_paint_material(output_usda, material)
    write_usdz(output_usda, output_usdz)
    stage_logger().info(
        "%s and %s: preview colour %s, validated",
        Path(output_usda).name,
        Path(output_usdz).name,
        np.round(np.clip(preview, 0, 1), 3).tolist(),
    )


def _mean_flake_color(cdf: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """Mean over the level-0 slices of Σ p_i RGB(box centre i): the flakes' average colour."""
    probabilities = np.diff(np.concatenate([np.zeros((len(cdf), 1)), cdf], axis=1), axis=1)
    centres = 0.5 * (boxes[:, 0::2] + boxes[:, 1::2]).astype(np.float64)
    rgb = np.maximum(lab_to_linear_rgb(centres), 0.0)
    return (probabilities[:, :, None] * rgb).sum(axis=1).mean(axis=0)
