"""Viewer stages: self-contained WebGL2 pages to open from disk in a browser.

* paint_viewer and mix_viewer: a sphere or a flat panel in otmorph's car-paint
  shader, the paints' weights on sliders, realised in the page exactly as
  paint_realise does (``results/paints/<paint>/viewer.html``,
  ``results/mixes/<mix>/viewer.html``);
* plant_viewer: the point animation with a time slider
  (``results/plants/<sequence>/viewer.html``), from the same point pairs and
  colours as the frames stage, so that the page shows at any time what the
  frames hold at theirs.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from otmorph.io.artifacts import read_json, read_npz
from otmorph.io.viewer_pages import packed_array, write_viewer_page
from otmorph.paints.analytic import AnalyticParameters
from otmorph.paints.color import WHITE_D65, XYZ_TO_RGB, linear_rgb_to_lab
from otmorph.paints.mixing import checked_weights
from otmorph.paints.slice_grid import SliceGrid
from otmorph.paints.statistics import FlakeTextures
from otmorph.render.car_paint_renderer import (
    GROUND,
    LIGHT_COLOR,
    LIGHT_DIRECTION,
    MAX_LOBES,
    MAX_ROWS,
    SHADERS,
    SKY,
)
from otmorph.render.segmentation_figure import segment_colors
from otmorph.stages.logs import stage_logger
from otmorph.stages.mixes import material_paints, material_realiser
from otmorph.stages.paint_render import UV_SCALE, paint_for_rendering
from otmorph.stages.transport import colored_intervals


def write_paint_viewer(
    paint: str,
    statistics_summary: str | Path,
    textures: dict[str, str | Path],
    paint_summary: str | Path,
    ingest: str | Path,
    output_page: str | Path,
) -> None:
    """paint_viewer: one paint on a sphere or panel, its light and view draggable."""
    rendering = paint_for_rendering(statistics_summary, textures, paint_summary, ingest)
    analytic = AnalyticParameters(
        rendering.diffuse, rendering.lobes, rendering.clearcoat_ior, rendering.color_table
    )
    document = paint_document(
        [paint],
        rendering.textures,
        rendering.textures.box_corners[None],
        [analytic],
        rendering.grid,
        mode="full",
        initial_weights=[1.0],
    )
    write_viewer_page(output_page, "paint_viewer", f"paint {paint}", "one measured paint", document)
    stage_logger().info("viewer of paint %s written", paint)


def write_mix_viewer(
    mix: str,
    material: str | Path,
    mix_summary: str | Path,
    mode: str,
    weights: list[list[float]] | None,
    output_page: str | Path,
) -> None:
    """mix_viewer: the mix's paints on sliders, starting at the first weight vector given.

    ``weights`` None starts at equal weights; a vector is checked as paint_realise checks it
    (one per paint, summing to 1).
    """
    summary = read_json(mix_summary)
    names = summary["paints"]
    start = np.full(len(names), 1.0 / len(names)) if not weights else weights[0]
    start = checked_weights(start, len(names))
    arrays = read_npz(material)
    realiser = material_realiser(arrays)
    unit = np.eye(len(names))
    # each paint's own box corners in the texture layout; the page weighs them
    corners = np.stack([realiser.box_corners(unit_weights) for unit_weights in unit])
    document = paint_document(
        names,
        realiser.realise(unit[0]),  # the shared inverse CDF, random texture, offsets, levels
        corners,
        material_paints(arrays),
        SliceGrid.from_dict(summary["slice_grid"]),
        mode=mode,
        initial_weights=start.tolist(),
    )
    write_viewer_page(
        output_page, "paint_viewer", f"mix {mix}", f"{' + '.join(names)}, mode {mode}", document
    )
    stage_logger().info("viewer of mix %s (%s; %s) written", mix, ", ".join(names), mode)


def paint_document(
    names: list[str],
    textures: FlakeTextures,
    corners: np.ndarray,
    analytic: list[AnalyticParameters],
    grid: SliceGrid,
    mode: str,
    initial_weights: list[float],
) -> dict:
    """What the paint page reads: the bundle, each paint's corners and analytic parameters.

    Parameters
    ----------
    names : list of str
        P paints in mix order.
    textures : FlakeTextures
        The shared inverse CDF, random texture, offsets and levels.
    corners : (P, rows, 2 width, 3) float32
        Each paint's box corners in the texture layout (CIELAB).
    analytic : list of AnalyticParameters
        Per paint.
    """
    if corners.ndim != 4 or corners.shape[0] != len(names) or corners.shape[3] != 3:
        raise ValueError(
            f"corners: expected ({len(names)}, rows, 2 width, 3), received {corners.shape}"
        )
    lobes = max(len(paint.lobes) for paint in analytic)
    if lobes > MAX_LOBES or grid.max_thetaI > MAX_ROWS:
        # the shader's fixed uniform arrays, as CarPaintRenderer.load checks
        raise ValueError(
            f"paint: expected ≤ {MAX_LOBES} lobes and ≤ {MAX_ROWS} θ_I rows for the viewer's "
            f"shader, received {lobes} and {grid.max_thetaI}"
        )
    tables = np.stack([np.asarray(paint.color_table, dtype=np.float32) for paint in analytic])
    lab_tables = np.stack([linear_rgb_to_lab(table.astype(np.float64)) for table in tables])
    return {
        "paints": list(names),
        "mode": mode,
        "initial_weights": list(initial_weights),
        "rows": int(corners.shape[1]),
        "width": int(corners.shape[2] // 2),
        "num_slices": int(textures.num_slices),
        "sizes": [[int(height), int(width)] for height, width in textures.sizes],
        "grid": grid.to_dict(),
        "offsets": np.asarray(textures.offsets, dtype=np.float64).tolist(),
        "diffuse": [float(paint.diffuse) for paint in analytic],
        "lobes": [np.asarray(paint.lobes, dtype=np.float64).tolist() for paint in analytic],
        "clearcoat_ior": [float(paint.clearcoat_ior) for paint in analytic],
        "xyz_to_rgb": XYZ_TO_RGB.ravel().tolist(),
        "white": WHITE_D65.tolist(),
        "light_direction": (LIGHT_DIRECTION / np.linalg.norm(LIGHT_DIRECTION)).tolist(),
        "light_color": LIGHT_COLOR.tolist(),
        "sky": SKY.tolist(),
        "ground": GROUND.tolist(),
        "uv_scale": UV_SCALE,
        "shaders": {
            "vertex": (SHADERS / "otmorph_carpaint.vert").read_text(encoding="utf-8"),
            "fragment": (SHADERS / "otmorph_carpaint.frag").read_text(encoding="utf-8"),
        },
        "arrays": {
            "corners": packed_array(np.asarray(corners, dtype=np.float32)),
            "inverse_cdf": packed_array(np.asarray(textures.inverse_cdf, dtype=np.int32)),
            "random": packed_array(np.asarray(textures.random, dtype=np.float32)),
            "lab_tables": packed_array(lab_tables),
            "rgb_tables": packed_array(tables),
        },
    }


def write_plant_viewer(
    sequence: str,
    transports: list[str | Path],
    scan_arrays: list[str | Path],
    times: list[float],
    scan_names: list[str],
    up_axis: str,
    max_points: int,
    seed: int,
    output_page: str | Path,
) -> None:
    """plant_viewer: every scan interval's point paths, scrubbed by a time slider.

    Parameters
    ----------
    transports : list of paths
        The point pairs of each scan interval (ot_solve), in time order.
    scan_arrays : list of paths
        The aligned scans (their colours, when they have them).
    times : list of float
        The scans' times.
    scan_names : list of str
        Shown at the scans' marks on the time line (file names, no folders).
    max_points : int
        Most paths per interval; a seeded random subset beyond.

    The page puts a point at ``(1 − t) start + t end`` with the colour
    ``(1 − t) c_start + t c_end`` and opacity ``1 − t`` for pairs that fade: what
    the frames stage writes at its frames' t.
    """
    for name, given, expected in (
        ("transports", transports, len(times) - 1),
        ("scan_arrays", scan_arrays, len(times)),
        ("scan_names", scan_names, len(times)),
    ):
        if len(given) != expected:
            raise ValueError(
                f"{name}: expected {expected} for {len(times)} scan times, received {len(given)}"
            )
    if max_points < 1:
        raise ValueError(f"max_points: expected ≥ 1, received {max_points}")
    rng = np.random.default_rng(seed)
    intervals, arrays = [], {}
    lowest, highest = np.full(3, np.inf), np.full(3, -np.inf)
    for interval, (pairs, start_color, end_color) in enumerate(
        colored_intervals(transports, scan_arrays)
    ):
        shown = np.arange(len(pairs))
        if len(pairs) > max_points:
            shown = np.sort(rng.choice(len(pairs), size=max_points, replace=False))
        intervals.append({"points": len(pairs), "shown": len(shown)})
        arrays[interval] = {
            "start": pairs.start[shown],
            "end": pairs.end[shown],
            "start_color": _bytes(start_color[shown]),
            "end_color": _bytes(end_color[shown]),
            "fade": pairs.fade[shown].astype(np.uint8),
            "label": pairs.match[shown].astype(np.int32),
        }
        for ends in (pairs.start, pairs.end):
            if len(ends):
                lowest = np.minimum(lowest, ends.min(axis=0))
                highest = np.maximum(highest, ends.max(axis=0))
    center = 0.5 * (lowest + highest)
    radius = max(float(0.5 * np.linalg.norm(highest - lowest)), 1e-9)
    labels = max((int(entry["label"].max(initial=-1)) for entry in arrays.values()), default=-1)
    document = {
        "sequence": sequence,
        "up_axis": up_axis,
        "times": [float(time) for time in times],
        "scans": list(scan_names),
        "center": center.tolist(),
        "radius": radius,
        "intervals": intervals,
        "palette": packed_array(_bytes(segment_colors(labels + 1))),
        "arrays": {
            f"{name}_{interval}": packed_array(
                (values - center).astype(np.float32) if name in ("start", "end") else values
            )
            for interval, entry in arrays.items()
            for name, values in entry.items()
        },
    }
    subtitle = f"{len(times)} scans at t = {', '.join(f'{time:g}' for time in times)}"
    write_viewer_page(output_page, "plant_viewer", f"plant {sequence}", subtitle, document)
    shown_note = [f"{entry['shown']} of {entry['points']}" for entry in intervals]
    stage_logger().info("viewer of %s written: paths per interval %s", sequence, shown_note)


def _bytes(colors: np.ndarray) -> np.ndarray:
    """Colours in [0, 1] as uint8 (the page's 8-bit canvas holds no more)."""
    return np.round(np.clip(np.asarray(colors, dtype=np.float64), 0.0, 1.0) * 255).astype(np.uint8)
