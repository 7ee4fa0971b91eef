"""Stages that generate the embedded synthetic dataset."""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from otmorph.io.artifacts import write_npz
from otmorph.io.paints import write_paint_directory
from otmorph.io.ply import write_ply
from otmorph.stages.logs import Progress, stage_logger
from otmorph.synthetic.paints import PAINT_PRESETS, synthetic_paint
from otmorph.synthetic.plants import PlantModel, synthetic_scan


def generate_plant_scan(
    times: list[float],
    index: int,
    preset: str,
    seed: int,
    labels: str,
    decay: bool,
    output: str | Path,
    truth: str | Path,
    displace: bool = False,
) -> None:
    """Write scan ``index`` of a synthetic sequence as PLY, and its truth as ``.npz``.

    Parameters
    ----------
    times : list of float
        All scan times of the sequence (the plant is built around them).
    index : int
        Which scan to write.
    preset, seed, labels, decay
        See :class:`otmorph.synthetic.PlantModel` and
        :func:`otmorph.synthetic.synthetic_scan`.
    output : path
        Binary PLY with float ``x y z`` and, unless ``labels == "none"``, int ``label``.
    truth : path
        ``.npz`` with ``true_points`` (n, 3) float64 and ``true_labels`` (n,) int64 in the
        plant's frame, and ``displacement`` (4, 4), the rigid motion applied to the scan.
    displace : bool
        Move every scan but the first by a seeded random turn about the up axis and a
        shift of 0.5–2 m, as scans of a plant moved between scanning days.
    """
    model = PlantModel(times, preset=preset, seed=seed, decay=decay)
    scan = synthetic_scan(model, index, labels=labels)
    displacement = np.eye(4)
    if displace and index > 0:
        rng = np.random.default_rng([seed, index, 31])
        angle, distance, heading = (
            rng.uniform(-np.pi, np.pi),
            rng.uniform(500, 2000),
            rng.uniform(0, 2 * np.pi),
        )
        displacement[:2, :2] = [[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]]
        displacement[:3, 3] = [distance * np.cos(heading), distance * np.sin(heading), 0.0]
    observed = scan.points @ displacement[:3, :3].T + displacement[:3, 3]
    properties = {
        "x": observed[:, 0].astype(np.float32),
        "y": observed[:, 1].astype(np.float32),
        "z": observed[:, 2].astype(np.float32),
    }
    if scan.labels is not None:
        properties["label"] = scan.labels.astype(np.int32)
    write_ply(
        output, properties, comments=(f"otmorph synthetic plant, scan {index}, time {scan.time!r}",)
    )
    write_npz(
        truth,
        {
            "true_points": scan.true_points,
            "true_labels": scan.true_labels,
            "time": np.array(scan.time),
            "displacement": displacement,
        },
    )
    stage_logger().info(
        "synthetic scan %d at time %s: %d points, %d parts",
        index,
        scan.time,
        len(scan.points),
        len(np.unique(scan.true_labels)),
    )


def generate_paint(model: str, preset: str, seed: int, output: str | Path) -> None:
    """Write a synthetic paint directory (built beside ``output``, then renamed onto it)."""
    output = Path(output)
    slices = PAINT_PRESETS[preset].grid.num_slices if preset in PAINT_PRESETS else 0
    progress = Progress(f"synthetic paint {model} ({preset}) slices", slices)
    paint = synthetic_paint(model, preset=preset, seed=seed, on_slice=progress.every(10))
    output.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{output.name}.", dir=output.parent))
    try:
        write_paint_directory(staging, paint)
        if output.exists():
            shutil.rmtree(output)
        os.replace(staging, output)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    stage_logger().info(
        "synthetic paint %s (%s): %d slices of %d×%d",
        model,
        preset,
        paint.grid.num_slices,
        paint.flakes.shape[2],
        paint.flakes.shape[1],
    )
