"""Paint previews: lit spheres of each paint and rows of spheres along each mix (paint_render,
mix_render), rendered offscreen with otmorph's car-paint GLSL shader."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from otmorph.io.artifacts import read_npz, write_json
from otmorph.io.images import read_image, write_png
from otmorph.paints.analytic import lobes_from_dicts, mix_analytic
from otmorph.paints.mixing import mode_weights
from otmorph.paints.reconstruct import reconstruct_at_angles
from otmorph.paints.slice_grid import SliceGrid
from otmorph.paints.statistics import FlakeTextures
from otmorph.render.car_paint_renderer import CarPaintRenderer, PaintForRendering, display
from otmorph.stages.logs import stage_logger
from otmorph.stages.mixes import RAMP, material_paints, material_realiser

SPHERE_SIZE = 256
UV_SCALE = 2.0
GAP = 4
# angles of the shader-against-reference check written beside the pictures
CHECK_ANGLES = ((0.0, 0.0), (0.35, 0.2), (0.9, 0.6))


def render_paint(
    paint: str,
    statistics_summary: str | Path,
    textures: dict[str, str | Path],
    paint_summary: str | Path,
    ingest: str | Path,
    output_picture: str | Path,
    output_summary: str | Path,
) -> None:
    """paint_render: one sphere of the paint, and the shader checked against the CPU reference.

    ``output_summary`` records, per check angle, the largest difference between
    the GLSL flake term on a flat quad and
    :func:`otmorph.paints.reconstruct.reconstruct_at_angles` (``inverse_cdf``
    lookup) at level 0 — numbers of this machine's OpenGL, so not golden-tested.
    """
    rendering = paint_for_rendering(statistics_summary, textures, paint_summary, ingest)
    renderer = CarPaintRenderer(SPHERE_SIZE, SPHERE_SIZE)
    try:
        renderer.load(rendering)
        write_png(output_picture, display(renderer.sphere(UV_SCALE)))
    finally:
        renderer.close()
    check = shader_check(rendering)
    write_json(output_summary, {"paint": paint, "shader_vs_reference": check})
    stage_logger().info(
        "sphere of %s rendered; shader against the CPU reference: largest difference %.2e",
        paint,
        max(entry["max_abs_difference"] for entry in check),
    )


def paint_for_rendering(
    statistics_summary: str | Path,
    textures: dict[str, str | Path],
    paint_summary: str | Path,
    ingest: str | Path,
) -> PaintForRendering:
    """One paint's statistics bundle and analytic parameters, as the shader reads them.

    Parameters
    ----------
    statistics_summary : path
        ``stats/stats.json``.
    textures : dict
        ``cdf``, ``inverse_cdf``, ``box_corners`` and ``random``: the bundle's EXR files.
    paint_summary, ingest : path
        ``ingest/paint.json`` (the parameters) and ``ingest/flakes.npz`` (its colour table).
    """
    statistics = json.loads(Path(statistics_summary).read_text(encoding="utf-8"))
    parameters = json.loads(Path(paint_summary).read_text(encoding="utf-8"))["parameters"]
    cdf = read_image(textures["cdf"])[:, :, 0]
    flake_textures = FlakeTextures(
        [(level["height"], level["width"]) for level in statistics["levels"]],
        int(statistics["slice_grid"]["thetaFI_sliceLUT"][-1]),
        cdf,
        read_image(textures["inverse_cdf"])[:, :, 0].round().astype(np.int16),
        read_image(textures["box_corners"]),
        read_image(textures["random"])[:, :, 0],
        np.asarray(statistics["offsets"], dtype=np.float64),
    )
    lobes = lobes_from_dicts(parameters["lobes"])
    return PaintForRendering(
        flake_textures,
        read_npz(ingest, ["color_table"])["color_table"],
        float(parameters["diffuse"]),
        lobes,
        float(parameters["clearcoat_ior"]),
        SliceGrid.from_dict(statistics["slice_grid"]),
    )


def shader_check(rendering: PaintForRendering) -> list[dict]:
    """The GLSL flake term on a flat quad against the CPU reference, at :data:`CHECK_ANGLES`."""
    height, width = rendering.textures.sizes[0]
    renderer = CarPaintRenderer(width, height)
    results = []
    try:
        renderer.load(rendering)
        for theta_f, theta_i in CHECK_ANGLES:
            shader = renderer.flake_quad(theta_f, theta_i)
            reference = reconstruct_at_angles(
                rendering.textures, rendering.grid, theta_f, theta_i, lookup="inverse_cdf"
            )
            difference = np.abs(shader - reference).max(axis=-1)
            scale = np.maximum(np.abs(reference).max(axis=-1), 1e-3)
            results.append(
                {
                    "theta_f": theta_f,
                    "theta_i": theta_i,
                    "max_abs_difference": float(difference.max()),
                    "pixels_within_1e-4_relative": float(np.mean(difference / scale <= 1e-4)),
                }
            )
    finally:
        renderer.close()
    return results


def render_mix(
    mix: str,
    material: str | Path,
    mix_summary: str | Path,
    mode: str,
    output_picture: str | Path,
) -> None:
    """mix_render: spheres of the first two paints' mix at t = −0.25 … 1.25 (thesis Fig. 3.8)."""
    summary = json.loads(Path(mix_summary).read_text(encoding="utf-8"))
    arrays = read_npz(material)
    realiser = material_realiser(arrays)
    flakes = realiser.material
    paints = material_paints(arrays)
    grid = SliceGrid.from_dict(summary["slice_grid"])
    renderer = CarPaintRenderer(SPHERE_SIZE, SPHERE_SIZE)
    tiles = []
    try:
        for t in RAMP:
            weights = np.zeros(flakes.num_paints)
            weights[0], weights[1] = 1.0 - t, t
            _, parameter_weights = mode_weights(weights, mode)
            analytic, _ = mix_analytic(paints, parameter_weights, summary["paints"])
            renderer.load(
                PaintForRendering(
                    realiser.realise(weights, mode),
                    analytic.color_table,
                    analytic.diffuse,
                    analytic.lobes,
                    analytic.clearcoat_ior,
                    grid,
                )
            )
            tiles.append(display(renderer.sphere(UV_SCALE)))
    finally:
        renderer.close()
    gap = np.ones((SPHERE_SIZE, GAP, 3))
    row = np.concatenate([piece for tile in tiles for piece in (tile, gap)][:-1], axis=1)
    write_png(output_picture, row)
    stage_logger().info("%s: %d spheres at t = %s (%s)", mix, len(tiles), RAMP, mode)
