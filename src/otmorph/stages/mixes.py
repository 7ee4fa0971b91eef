"""Mix stages: the interpolatable material of two or more paints (paint_mix), its
realisations at chosen weights (paint_realise) and a picture of a mix ramp (paint_ramp)."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from otmorph.io.artifacts import read_npz, write_json, write_npz
from otmorph.io.flake_textures import write_flake_textures
from otmorph.io.images import read_image, write_exr, write_png
from otmorph.paints.analytic import AnalyticParameters, mix_analytic
from otmorph.paints.color import linear_rgb_to_lab
from otmorph.paints.mixing import (
    FlakeRealiser,
    InterpolatableFlakes,
    checked_weights,
    interpolatable_flakes,
    mode_weights,
)
from otmorph.paints.reconstruct import reconstruct_slice
from otmorph.paints.statistics import ClusterTable
from otmorph.render.flake_tiles import stack_rows, tile_row
from otmorph.stages.logs import stage_logger

RAMP = (-0.25, 0.0, 0.25, 0.5, 0.75, 1.0, 1.25)  # t of the weights (1 − t, t, 0, …)
RAMP_SLICES = 3
RAMP_SIZE = 96


def mix_paints(
    names: list[str],
    clusters: list[str | Path],
    ingests: list[str | Path],
    paint_summaries: list[str | Path],
    statistics_summaries: list[str | Path],
    random: str | Path,
    settings: dict,
    output_material: str | Path,
    output_summary: str | Path,
    output_cdf: str | Path,
    output_inverse_cdf: str | Path,
    output_corners: str | Path,
    output_random: str | Path,
    output_color_tables: str | Path,
) -> None:
    """paint_mix: one exact transport problem per texture row, iterated over the paints.

    Parameters
    ----------
    names : list of str
        The paints in mix order (the first is the source of the separate modes).
    clusters, ingests, paint_summaries, statistics_summaries : list of paths
        Per paint ``stats/clusters.npz``, ``ingest/flakes.npz`` (only its colour
        table and lobes are read), ``ingest/paint.json`` and ``stats/stats.json``.
    random : path
        The first paint's random texture.
    settings : dict
        ``solver``: "network_simplex" or "cbc".

    Writes
    ------
    output_material : ``.npz``
        Everything a realisation needs: the interpolatable clusters
        (:class:`otmorph.paints.mixing.InterpolatableFlakes`), per paint the
        analytic parameters and colour table, the random texture and offsets.
    output_summary : ``.json``
        Paints, grid, levels, per added paint the transport figures, memory.
    textures (float EXR), the interpolatable bundle for a renderer that realises
    any weights itself: ``cdf`` (rows, width, 1), ``inverse_cdf`` (rows, steps, 1),
    ``corners`` (P × rows, 2 width, 3; paint p's corners in rows p·rows …,
    CIELAB), ``random`` (r, r, 1), ``color_tables`` (P × table rows, columns, 3;
    CIELAB).
    """
    started = time.perf_counter()
    logger = stage_logger()
    paint_json = [json.loads(Path(path).read_text(encoding="utf-8")) for path in paint_summaries]
    stats_json = [
        json.loads(Path(path).read_text(encoding="utf-8")) for path in statistics_summaries
    ]
    grids = [summary["parameters"]["slice_grid"] for summary in paint_json]
    problem = grid_mismatch(names, [summary["source"] for summary in paint_json], grids)
    if problem:
        raise ValueError(problem)
    tables = []
    for name, path in zip(names, clusters, strict=True):
        try:
            tables.append(ClusterTable.from_arrays(read_npz(path), str(path)))
        except ValueError as error:
            raise ValueError(f"paint {name!r}: {error}") from None
    for name, table in zip(names[1:], tables[1:], strict=True):
        if table.sizes != tables[0].sizes:
            raise ValueError(
                f"paints {names[0]!r} and {name!r}: expected slices of one size and mip levels "
                f"to mix them, found levels {tables[0].sizes[:2]}… and {table.sizes[:2]}…"
            )
    analytic = [
        _analytic_parameters(summary, read_npz(path, ["color_table", "lobes"]))
        for summary, path in zip(paint_json, ingests, strict=True)
    ]
    mix_analytic(analytic, np.full(len(names), 1.0 / len(names)), names)  # checks compatibility

    def report(done, total, seconds):
        logger.info("paint %d of %d matched row by row in %.2f s", done, total, seconds)

    material, steps = interpolatable_flakes(tables, settings["solver"], on_paint=report)
    random_texture = read_image(random)[:, :, 0]
    offsets = np.asarray(stats_json[0]["offsets"], dtype=np.float64)
    steps_count = int(stats_json[0]["inverse_cdf_steps"])
    realiser = FlakeRealiser(material, random_texture, offsets, steps_count)
    arrays = {f"flakes_{key}": value for key, value in material.to_arrays().items()}
    arrays.update(
        diffuse=np.array([paint.diffuse for paint in analytic]),
        lobes=np.stack([paint.lobes for paint in analytic]),
        clearcoat_ior=np.array([paint.clearcoat_ior for paint in analytic]),
        color_tables=np.stack([paint.color_table for paint in analytic]).astype(np.float32),
        random=random_texture,
        offsets=offsets,
        inverse_cdf_steps=np.array(steps_count),
    )
    write_npz(output_material, arrays)
    attributes = {
        "otmorph:paints": ",".join(names),
        "otmorph:width": realiser.width,
        "otmorph:levels": len(material.sizes),
        "otmorph:slices": material.num_slices,
        "otmorph:color_space": "CIELAB D65",
    }
    write_exr(output_cdf, realiser.cdf[:, :, None], attributes)
    write_exr(output_inverse_cdf, realiser.inverse_cdf[:, :, None].astype(np.float32), attributes)
    unit = np.eye(len(names))
    corners = np.concatenate([realiser.box_corners(weights) for weights in unit])
    write_exr(output_corners, corners, attributes)
    write_exr(output_random, random_texture[:, :, None])
    lab_tables = np.concatenate([linear_rgb_to_lab(paint.color_table) for paint in analytic])
    write_exr(output_color_tables, lab_tables, attributes)
    paint_bytes = [
        int(summary["memory"]["representation_bytes"]) - int(summary["random_size"]) ** 2 * 4
        for summary in stats_json
    ]
    counts = material.clusters_per_row()
    write_json(
        output_summary,
        {
            "paints": names,
            "solver": settings["solver"],
            "slice_grid": grids[0],
            "levels": [
                {"level": k, "height": h, "width": w} for k, (h, w) in enumerate(material.sizes)
            ],
            "rows": "level-major: row = level × slices + slice",
            "width": realiser.width,
            "offsets": offsets.tolist(),
            "inverse_cdf_steps": steps_count,
            "clusters_per_row": counts.tolist(),
            "steps": [
                _step_summary(names[: index + 2], diagnostics, material.num_slices)
                for index, diagnostics in enumerate(steps)
            ],
            "memory": {
                "interpolatable_bytes": material.nbytes(),
                "paint_statistics_bytes": dict(zip(names, paint_bytes, strict=True)),
                "growth_over_paints": material.nbytes() / sum(paint_bytes),
                "note": "CDF and box-corner textures, float32; the random texture is shared",
            },
        },
    )
    logger.info(
        "mix of %s: %d rows, %d interpolatable clusters (≤ %d per row, widest %d); %.1f kB; %.2f s",
        ", ".join(names),
        material.num_rows,
        len(material.probabilities),
        int(counts.max()),
        realiser.width,
        material.nbytes() / 1e3,
        time.perf_counter() - started,
    )


def realise_mix(
    material: str | Path,
    mix_summary: str | Path,
    weights: list[float],
    mode: str,
    output_cdf: str | Path,
    output_inverse_cdf: str | Path,
    output_box_corners: str | Path,
    output_random: str | Path,
    output_color_table: str | Path,
    output_summary: str | Path,
) -> None:
    """paint_realise: one realised material at ``weights``, laid out like one paint's bundle.

    Writes the flake textures (``cdf``, ``inverse_cdf``, ``box_corners``,
    ``random``, as :func:`otmorph.stages.paints.compute_paint_statistics` does
    but ``width`` columns wide), the colour table (linear Rec.709 RGB EXR) and
    ``material.json``: weights, mode, the analytic parameters realised and what
    had to be clamped to keep them physical.
    """
    summary = json.loads(Path(mix_summary).read_text(encoding="utf-8"))
    arrays = read_npz(material)
    names = summary["paints"]
    weights = checked_weights(weights, len(names))
    realiser = material_realiser(arrays)
    flakes = realiser.material
    started = time.perf_counter()
    textures = realiser.realise(weights, mode)
    seconds = time.perf_counter() - started
    _, parameter_weights = mode_weights(weights, mode)
    paints = material_paints(arrays)
    parameters, clamped = mix_analytic(paints, parameter_weights, names)
    attributes = {
        "otmorph:width": realiser.width,
        "otmorph:levels": len(flakes.sizes),
        "otmorph:slices": flakes.num_slices,
        "otmorph:color_space": "CIELAB D65",
    }
    write_flake_textures(
        textures, attributes, output_cdf, output_inverse_cdf, output_box_corners, output_random
    )
    write_exr(output_color_table, parameters.color_table)
    write_json(
        output_summary,
        {
            "paints": names,
            "weights": weights.tolist(),
            "mode": mode,
            "parameter_weights": parameter_weights.tolist(),
            "parameters": parameters.to_dict(),
            "clamped": clamped,
            "slice_grid": summary["slice_grid"],
            "levels": summary["levels"],
            "rows": summary["rows"],
            "width": realiser.width,
            "offsets": summary["offsets"],
            "inverse_cdf_steps": summary["inverse_cdf_steps"],
            "box_color_space": "CIELAB, D65 white of linear Rec.709",
            "color_table_color_space": "linear Rec.709 RGB",
        },
    )
    stage_logger().info(
        "realised %s at %s (%s): flake textures in %.2f ms%s",
        ", ".join(names),
        weights.tolist(),
        mode,
        seconds * 1e3,
        f"; clamped {', '.join(clamped)}" if clamped else "",
    )


def mix_ramp(material: str | Path, mode: str, output_picture: str | Path) -> None:
    """paint_ramp: reconstructed slices of the first two paints' mix at t = −0.25 … 1.25.

    One row per shown slice (first, middle, last), one column per t of the
    weights (1 − t, t, 0, …) in ``mode``, exposed alike within a row (from
    t = 0, the first paint).
    """
    realiser = material_realiser(read_npz(material))
    write_png(output_picture, stack_rows(_ramp(realiser, realiser.material.num_paints, mode)))
    stage_logger().info(
        "ramp of %d slices at t = %s (%s)",
        min(RAMP_SLICES, realiser.material.num_slices),
        RAMP,
        mode,
    )


def material_realiser(arrays: dict) -> FlakeRealiser:
    """The realiser of a ``material.npz``'s arrays (what :func:`mix_paints` wrote)."""
    flakes = InterpolatableFlakes.from_arrays(
        {key[len("flakes_") :]: value for key, value in arrays.items() if key.startswith("flakes_")}
    )
    return FlakeRealiser(
        flakes, arrays["random"], arrays["offsets"], int(arrays["inverse_cdf_steps"])
    )


def material_paints(arrays: dict) -> list[AnalyticParameters]:
    """The analytic parameters of every paint of a ``material.npz``, in mix order."""
    return [
        AnalyticParameters(
            float(arrays["diffuse"][index]),
            arrays["lobes"][index],
            float(arrays["clearcoat_ior"][index]),
            arrays["color_tables"][index].astype(np.float64),
        )
        for index in range(len(arrays["diffuse"]))
    ]


def _analytic_parameters(summary: dict, arrays: dict) -> AnalyticParameters:
    parameters = summary["parameters"]
    return AnalyticParameters(
        float(parameters["diffuse"]),
        np.asarray(arrays["lobes"], dtype=np.float64),
        float(parameters["clearcoat_ior"]),
        np.asarray(arrays["color_table"], dtype=np.float64),
    )


def _step_summary(names: list[str], diagnostics: list[dict], slices: int) -> dict:
    """The figures of one added paint: all rows summarised, level 0's rows listed."""
    clusters = np.array([entry["interpolatable_clusters"] for entry in diagnostics])
    bounds = np.array([entry["vertex_bound"] for entry in diagnostics])
    return {
        "paints": names,
        "rows": len(diagnostics),
        "interpolatable_clusters": int(clusters.sum()),
        "rows_at_vertex_bound": int(np.sum(clusters == bounds)),
        "rows_over_vertex_bound": int(np.sum(clusters > bounds)),
        "max_marginal_error": max(entry["marginal_error"] for entry in diagnostics),
        "mean_cost": float(np.mean([entry["cost"] for entry in diagnostics])),
        "cost_unit": "CIELAB ΔE (W1 between the slices' cluster centres)",
        "level0": diagnostics[:slices],
    }


def _ramp(realiser: FlakeRealiser, paints: int, mode: str) -> list[np.ndarray]:
    """Per shown slice one row of tiles: the reconstruction at each t of :data:`RAMP`."""
    slices = realiser.material.num_slices
    shown = sorted(set(np.linspace(0, slices - 1, min(RAMP_SLICES, slices)).round().astype(int)))
    realisations = []
    for t in RAMP:
        weights = np.zeros(paints)
        weights[0], weights[1] = 1.0 - t, t
        realisations.append(realiser.realise(weights, mode))
    rows = []
    for index in shown:
        images = [reconstruct_slice(textures, int(index)) for textures in realisations]
        rows.append(tile_row(images, RAMP_SIZE, images[RAMP.index(0.0)]))
    return rows


def grid_mismatch(names: list[str], sources: list[str], grids: list[dict]) -> str:
    """Why paints of different slice grids cannot be mixed, or ``""`` when all match.

    Parameters
    ----------
    names, sources : list of str
        The paints' config names and directories, in mix order.
    grids : list of dict
        Their ``slice_grid`` parameters (``paint.yaml``).
    """
    for name, source, grid in zip(names[1:], sources[1:], grids[1:], strict=True):
        differing = sorted(key for key in grids[0] if grids[0][key] != grid.get(key))
        if differing:
            return (
                f"paints {names[0]!r} ({sources[0]}/paint.yaml) and {name!r} "
                f"({source}/paint.yaml): expected the same slice grid to mix them, found "
                + ", ".join(f"{key} {grids[0][key]} and {grid.get(key)}" for key in differing)
            )
    return ""
