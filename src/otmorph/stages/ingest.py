"""Ingest stages: validated scans and paints in otmorph's artifact form."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path, PurePath

import numpy as np

from otmorph.errors import InputFileError
from otmorph.io.artifacts import read_json, write_json, write_npz
from otmorph.io.paints import read_paint_directory
from otmorph.io.scans import load_scan
from otmorph.plants.axes import UP_AXES
from otmorph.stages.logs import Progress, stage_logger


def ingest_scan(
    path: str | Path,
    labels: str,
    mesh_samples: int,
    seed: int,
    output_arrays: str | Path,
    output_summary: str | Path,
    columns: list[str] | None = None,
) -> None:
    """Read one scan of any supported format and write it as artifacts.

    ``columns`` names the columns of a text or ``.npy`` table
    (:func:`otmorph.io.scans.load_scan`).

    Writes
    ------
    output_arrays : ``.npz``
        ``points`` (n, 3) float64; ``labels`` (n,) int64 when labelled, with
        ``label_names`` (L,) str (index = label) for a parts directory;
        ``colors`` (n, 3) float32 when the file has colours.
    output_summary : ``.json``
        Source path (as given), point count, label mode, label count and
        names, bounding box.
    """
    scan = load_scan(path, labels=labels, mesh_samples=mesh_samples, seed=seed, columns=columns)
    arrays = {"points": scan.points}
    if scan.labels is not None:
        arrays["labels"] = scan.labels
        if scan.label_names:
            # a part's name is its file stem: the same part on every date has the same name
            arrays["label_names"] = np.array(scan.label_names, dtype=str)
    if scan.colors is not None:
        arrays["colors"] = scan.colors
    summary = {
        "source": _portable(path),
        "points": len(scan.points),
        "labels": labels,
        "label_values": np.unique(scan.labels).tolist() if scan.labels is not None else [],
        "label_names": list(scan.label_names) if scan.label_names else [],
        "has_colors": scan.colors is not None,
        "bounds_min": scan.points.min(axis=0).tolist(),
        "bounds_max": scan.points.max(axis=0).tolist(),
    }
    write_npz(output_arrays, arrays)
    write_json(output_summary, summary)
    stage_logger().info(
        "ingested %s: %d points, %d labels",
        summary["source"],
        summary["points"],
        len(summary["label_values"]),
    )


def ingest_sequence(
    scan_summaries: list[str | Path],
    times: list[float],
    up_axis: str,
    labels: str,
    output: str | Path,
    max_size_ratio: float = 10.0,
) -> None:
    """Combine the per-scan summaries of one sequence into ``sequence.json``.

    Parameters
    ----------
    scan_summaries : list of paths
        The ``ingest_scan`` summaries, in time order.
    times : list of float
        Acquisition times, strictly increasing, one per scan.
    up_axis : {"x", "y", "z"}
    labels : {"none", "column", "parts"}
    max_size_ratio : float
        Largest ratio (≥ 1) of the bounding-box diagonals of successive scans;
        a larger one stops the run naming both files, as scans in different
        units (millimetres and metres) would otherwise be transported into
        each other.
    """
    if not max_size_ratio >= 1:
        raise ValueError(f"max_size_ratio: expected ≥ 1, received {max_size_ratio}")
    if len(scan_summaries) != len(times):
        raise ValueError(
            f"times: expected {len(scan_summaries)} times (one per scan), received {len(times)}"
        )
    if up_axis not in UP_AXES:
        raise ValueError(f"up_axis: expected one of {UP_AXES}, received {up_axis!r}")
    scans = []
    previous = None
    for index, (summary_path, time) in enumerate(zip(scan_summaries, times, strict=True)):
        summary = read_json(summary_path)
        if index and not time > times[index - 1]:
            raise InputFileError(
                summary["source"], f"scan time {time} does not follow {times[index - 1]}"
            )
        diagonal = float(np.linalg.norm(np.subtract(summary["bounds_max"], summary["bounds_min"])))
        if previous is not None:
            check_size_ratio(summary["source"], diagonal, previous, max_size_ratio)
        previous = (index, summary["source"], diagonal)
        scans.append(
            {
                "index": index,
                "time": float(time),
                "source": summary["source"],
                "points": summary["points"],
                "label_values": summary["label_values"],
            }
        )
    write_json(output, {"up_axis": up_axis, "labels": labels, "scans": scans})
    stage_logger().info("sequence of %d scans, %s to %s", len(scans), times[0], times[-1])


def check_size_ratio(
    source: str, diagonal: float, previous: tuple[int, str, float], max_size_ratio: float
) -> None:
    """Raise :class:`InputFileError` naming ``source`` when it and ``previous`` differ too much.

    ``previous`` is the earlier scan's (index, source, diagonal); diagonals are of
    the bounding boxes, in scan units.
    """
    previous_index, previous_source, previous_diagonal = previous
    smaller, larger = sorted((diagonal, previous_diagonal))
    if larger > max_size_ratio * smaller:
        ratio = larger / smaller if smaller > 0 else float("inf")
        raise InputFileError(
            source,
            f"a size ratio of {ratio:.3g} to scan {previous_index} ({previous_source}), "
            f"bounding-box diagonals {diagonal:.4g} and {previous_diagonal:.4g}; expected at "
            f"most max_size_ratio = {max_size_ratio:g}. Are both scans in the same units? "
            "(raise plants.<sequence>.max_size_ratio if the plant really grew this much)",
        )


def ingest_paint(path: str | Path, output_arrays: str | Path, output_summary: str | Path) -> None:
    """Read a paint directory and write it as artifacts.

    Writes
    ------
    output_arrays : ``.npz``
        ``flakes`` (num_slices, height, width, 3) float32, ``color_table``
        (rows, columns, 3) float32, ``lobes`` (K, 3) float64.
    output_summary : ``.json``
        The ``paint.yaml`` parameters, slice size and count, raw flake BTF bytes.
    """
    progress: dict[str, Callable[[int], None]] = {}

    def report(done: int, total: int) -> None:
        if "step" not in progress:
            progress["step"] = Progress(f"reading slices of {_portable(path)}", total).every(10)
        progress["step"](done)

    paint = read_paint_directory(path, on_slice=report)
    write_npz(
        output_arrays,
        {"flakes": paint.flakes, "color_table": paint.color_table, "lobes": paint.lobes},
    )
    summary = {
        "source": _portable(path),
        "parameters": paint.parameters(),
        "slices": int(paint.flakes.shape[0]),
        "slice_height": int(paint.flakes.shape[1]),
        "slice_width": int(paint.flakes.shape[2]),
        "flake_btf_bytes": int(paint.flakes.nbytes),
    }
    write_json(output_summary, summary)
    stage_logger().info(
        "ingested paint %s: %d slices of %d×%d",
        summary["source"],
        summary["slices"],
        summary["slice_width"],
        summary["slice_height"],
    )


def _portable(path: str | Path) -> str:
    """A path fit for an artifact: as given when relative, else only its name."""
    pure = PurePath(path)
    return pure.as_posix() if not pure.is_absolute() else pure.name
