"""Paint stages: the statistical flake representation of one paint (paint_stats)."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from otmorph.io.artifacts import read_npz, write_json, write_npz
from otmorph.io.flake_textures import write_flake_textures
from otmorph.io.images import write_png
from otmorph.paints.fidelity import slice_fidelity
from otmorph.paints.reconstruct import reconstruct_slice
from otmorph.paints.statistics import paint_statistics
from otmorph.render.flake_tiles import tile_row
from otmorph.stages.logs import Progress, stage_logger

PICTURE_SLICES = 4
PICTURE_SIZE = 160


def compute_paint_statistics(
    flakes: str | Path,
    paint_summary: str | Path,
    settings: dict,
    seed: int,
    threads: int,
    output_cdf: str | Path,
    output_inverse_cdf: str | Path,
    output_box_corners: str | Path,
    output_random: str | Path,
    output_summary: str | Path,
    output_picture: str | Path,
    output_clusters: str | Path,
) -> None:
    """paint_stats: clusters per slice and mip level, the texture bundle, the evaluation.

    Textures (float EXR): ``cdf`` (rows, c_max, 1), ``inverse_cdf`` (rows,
    steps, 1; cluster indices as floats), ``box_corners`` (rows, 2 c_max, 3;
    CIELAB), ``random`` (r, r, 1); one row per (level, slice), level 0 first.
    ``clusters.npz`` holds the clusters of every row in float64
    (:class:`otmorph.paints.statistics.ClusterTable`), for the mixing.
    ``stats.json`` holds what a renderer needs (slice grid, c_max, levels and
    their sizes, offsets o1..o3, clusters per row), the memory of the
    representation against the raw flake BTF, and per slice the fidelity of
    the level-0 reconstruction beside the noise floor
    (:func:`otmorph.paints.fidelity.slice_fidelity`).
    """
    started = time.perf_counter()
    flakes_array = read_npz(flakes)["flakes"]
    summary = json.loads(Path(paint_summary).read_text(encoding="utf-8"))
    slices = flakes_array.shape[0]
    progress = Progress("paint statistics, slices", slices)
    statistics = paint_statistics(
        flakes_array,
        max_clusters=settings["max_clusters"],
        inverse_steps=settings["inverse_cdf_steps"],
        random_size=settings["random_size"],
        seed=seed,
        on_slice=progress.every(max(1, slices // 10)),
        workers=threads,
    )
    clustering_seconds = time.perf_counter() - started
    attributes = {
        "otmorph:max_clusters": statistics.max_clusters,
        "otmorph:levels": len(statistics.sizes),
        "otmorph:slices": slices,
        "otmorph:color_space": "CIELAB D65",
    }
    write_flake_textures(
        statistics, attributes, output_cdf, output_inverse_cdf, output_box_corners, output_random
    )
    write_npz(output_clusters, statistics.table().to_arrays())
    fidelity, picture_rows = [], []
    shown = set(np.linspace(0, slices - 1, min(PICTURE_SLICES, slices)).round().astype(int))
    for index in range(slices):
        reconstructed = reconstruct_slice(statistics, index)
        fidelity.append({"slice": index, **slice_fidelity(flakes_array[index], reconstructed)})
        if index in shown:
            original = flakes_array[index]
            picture_rows.append(tile_row([original, reconstructed], PICTURE_SIZE, original))
    raw = int(np.prod(flakes_array.shape)) * 4
    representation = statistics.nbytes()
    write_json(
        output_summary,
        {
            "slice_grid": summary["parameters"]["slice_grid"],
            "max_clusters": statistics.max_clusters,
            "levels": [
                {"level": k, "height": h, "width": w} for k, (h, w) in enumerate(statistics.sizes)
            ],
            "offsets": statistics.offsets.tolist(),
            "inverse_cdf_steps": int(statistics.inverse_cdf.shape[1]),
            "random_size": int(statistics.random.shape[0]),
            "box_color_space": "CIELAB, D65 white of linear Rec.709",
            "rows": "level-major: row = level × slices + slice",
            "clusters_per_row": [len(c) for level in statistics.clusters for c in level],
            "memory": {
                "representation_bytes": representation,
                "raw_flake_btf_bytes": raw,
                "raw_with_mipmaps_bytes": int(raw * 4 / 3),
                "ratio": raw / representation,
            },
            "fidelity": fidelity,
            "fidelity_summary": {
                "mean_distance": float(np.mean([f["distance"] for f in fidelity])),
                "mean_noise_floor": float(np.mean([f["noise_floor"] for f in fidelity])),
            },
        },
    )
    write_png(output_picture, np.concatenate(picture_rows, axis=0))
    stage_logger().info(
        "%d slices × %d levels: ≤ %d clusters; %.1f kB against %.1f kB raw (1:%.1f); "
        "clustering %.2f s, all %.2f s",
        slices,
        len(statistics.sizes),
        statistics.max_clusters,
        representation / 1e3,
        raw / 1e3,
        raw / representation,
        clustering_seconds,
        time.perf_counter() - started,
    )
