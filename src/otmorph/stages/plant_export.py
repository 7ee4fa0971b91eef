"""Plant export: the animation of a sequence as one USD points stage (plant_export)."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from otmorph.errors import InputFileError
from otmorph.io.artifacts import read_npz, write_json
from otmorph.io.usd import TIME_CODES_PER_SECOND, PointSample, write_points_animation
from otmorph.plants.interpolate import PointPairs, frame_schedule, interpolate
from otmorph.plants.segment_colors import pair_colors, propagate_segment_colors, scan_pair_colors
from otmorph.render.segmentation_figure import segment_colors
from otmorph.stages.logs import stage_logger

# The end of a scan interval is sampled this many time codes before the next scan's
# code, where the point count changes: USD interpolates only between samples of one
# count, so without it the last frame of every interval would hold still.
INTERVAL_END_OFFSET = 1e-3


def export_plant_animation(
    sequence: str,
    transports: list[str | Path],
    segment_arrays: list[str | Path],
    sequence_summary: str | Path,
    align_summary: str | Path,
    frames_per_time_unit: float,
    settings: dict,
    output_usd: str | Path,
    output_summary: str | Path,
    scan_arrays: list[str | Path] | None = None,
) -> None:
    """plant_export: one ``UsdGeomPoints`` animation of a whole sequence.

    Time code = frame number of :func:`otmorph.plants.interpolate.frame_schedule`
    (24 per second). Within scan interval i the point count is fixed (one
    point per pair): samples at each of its frames and at the next scan's code
    − 0.001 (t = 1). At each scan's own time code the points are that scan's
    (up to duplicates): the next interval's start, or for the last scan the
    end points of the pairs that reach it. Colours are segment colours
    carried along the transport (:mod:`otmorph.plants.segment_colors`), or
    with ``settings["colors"] == "scan"`` the scans' own colours blended
    along each pair (as the frames stage does); opacity falls to 0 on
    fading decay; widths are ``point_width_factor`` × the first scan's median
    nearest-neighbour spacing.

    Points are written as offsets from the sequence's local origin
    (``align_summary``), which the points prim holds in a double-precision
    translate: world positions equal the aligned scans' to float32's
    precision of offsets, whatever the coordinates' magnitude.

    Parameters
    ----------
    align_summary : path
        The align stage's ``align.json``: its ``origin``, and the warnings of
        scans it could not align (``align.on_failure: warn``), which go into
        the USD's ``customLayerData["otmorph"]["alignmentWarnings"]``.
    settings : dict
        ``meters_per_unit``, ``point_width_factor`` and ``colors``
        (``segments`` or ``scan``; default ``segments``).
    scan_arrays : list of paths, optional
        The ingested scans (``colors``), needed for ``colors: scan``.

    Raises
    ------
    InputFileError
        ``colors: scan`` and a scan without colours (named).
    """
    from pxr import Gf

    started = time.perf_counter()
    summary = json.loads(Path(sequence_summary).read_text(encoding="utf-8"))
    alignment = json.loads(Path(align_summary).read_text(encoding="utf-8"))
    origin = alignment["origin"]
    # scans kept unaligned under align.on_failure: warn, with why
    alignment_warnings = {
        f"{scan['index']:03d}": scan["warning"]
        for scan in alignment["scans"]
        if scan.get("warning") and not scan.get("accepted", True)
    }
    times = [scan["time"] for scan in summary["scans"]]
    pairs = [PointPairs.from_arrays(read_npz(path)) for path in transports]
    segments = [read_npz(path, ["points", "segments"]) for path in segment_arrays]
    labels = [arrays["segments"] for arrays in segments]
    color_mode = settings.get("colors", "segments")
    scan_colors = _scan_colors(color_mode, scan_arrays, summary)
    colors = propagate_segment_colors(labels, pairs)
    palette = segment_colors(int(max(c.max(initial=-1) for c in colors)) + 1)
    width = settings["point_width_factor"] * _median_spacing(segments[0]["points"])
    schedule = frame_schedule(times, frames_per_time_unit)
    scan_codes = [float(f.number) for f in schedule if f.t == 0.0] + [float(schedule[-1].number)]
    offsets = np.cumsum([0] + [len(p) for p in pairs])
    samples = []
    for interval, interval_pairs in enumerate(pairs):
        start, end = _colors_of(palette, colors, labels, scan_colors, interval, interval_pairs)
        ids = offsets[interval] + np.arange(len(interval_pairs))
        steps = [(float(f.number), f.t) for f in schedule if f.interval == interval and f.t < 1.0]
        steps.append((scan_codes[interval + 1] - INTERVAL_END_OFFSET, 1.0))
        for code, t in steps:
            samples.append(
                PointSample(
                    code,
                    interpolate(interval_pairs, t).astype(np.float32),
                    ((1 - t) * start + t * end).astype(np.float32),
                    np.where(interval_pairs.fade, 1.0 - t, 1.0).astype(np.float32),
                    ids,
                    width,
                )
            )
    last_pairs = pairs[-1]
    reached = last_pairs.target_point >= 0
    _, end = _colors_of(palette, colors, labels, scan_colors, len(pairs) - 1, last_pairs)
    samples.append(
        PointSample(
            scan_codes[-1],
            last_pairs.end[reached].astype(np.float32),
            end[reached].astype(np.float32),
            np.ones(int(reached.sum()), dtype=np.float32),
            offsets[-2] + np.flatnonzero(reached),
            width,
        )
    )
    scans = {
        f"{index:03d}": {"path": scan["source"], "time": float(scan["time"]), "timeCode": code}
        for index, (scan, code) in enumerate(zip(summary["scans"], scan_codes, strict=True))
    }
    layer_data = {
        "otmorph": {
            "sequence": sequence,
            "scans": scans,
            "upAxis": summary["up_axis"],
            "localOrigin": Gf.Vec3d(*origin),
            **({"alignmentWarnings": alignment_warnings} if alignment_warnings else {}),
            "framesPerTimeUnit": float(frames_per_time_unit),
            "pointWidth": float(width),
        }
    }
    write_points_animation(
        output_usd, samples, summary["up_axis"], settings["meters_per_unit"], layer_data, origin
    )
    write_json(
        output_summary,
        {
            "sequence": sequence,
            "usd": Path(output_usd).name,
            "time_codes_per_second": TIME_CODES_PER_SECOND,
            "start_time_code": samples[0].time_code,
            "end_time_code": samples[-1].time_code,
            "samples": len(samples),
            "scans": [
                {"index": index, "path": scan["source"], "time": scan["time"], "time_code": code}
                for index, (scan, code) in enumerate(zip(summary["scans"], scan_codes, strict=True))
            ],
            "points_per_interval": [len(p) for p in pairs],
            "point_width": width,
            "meters_per_unit": settings["meters_per_unit"],
            "up_axis": summary["up_axis"],
            "local_origin": origin,
            "alignment_warnings": alignment_warnings,
            "colors": color_mode,
            "segment_colors": len(palette),
            "validation": "pxr.UsdValidation: no errors; every per-point array read back",
        },
    )
    stage_logger().info(
        "%s: %d samples, %s points per interval, written and validated in %.2f s",
        Path(output_usd).name,
        len(samples),
        [len(p) for p in pairs],
        time.perf_counter() - started,
    )


def _scan_colors(mode: str, scan_arrays, summary) -> list[np.ndarray] | None:
    """Each scan's colours for ``colors: scan``; None for segment colours."""
    if mode == "segments":
        return None
    if mode != "scan":
        raise ValueError(f"settings['colors']: expected 'segments' or 'scan', received {mode!r}")
    if scan_arrays is None or len(scan_arrays) != len(summary["scans"]):
        raise ValueError(
            f"scan_arrays: expected {len(summary['scans'])} ingested scans for colors: scan, "
            f"received {None if scan_arrays is None else len(scan_arrays)}"
        )
    found = []
    for path, scan in zip(scan_arrays, summary["scans"], strict=True):
        arrays = read_npz(path)
        if "colors" not in arrays:
            raise InputFileError(scan["source"], COLORLESS_SCAN)
        found.append(arrays["colors"])
    return found


# The message for export.colors: scan and a scan without colours (check-config gives it too).
COLORLESS_SCAN = (
    "export.colors is 'scan', but this scan has no colours; expected red green blue in the "
    "file (or set export.colors: segments)"
)


def _colors_of(palette, colors, labels, scan_colors, interval, pairs):
    """Start and end colours of one interval's pairs: segment colours or the scans' own."""
    if scan_colors is not None:
        return scan_pair_colors(pairs, scan_colors[interval], scan_colors[interval + 1])
    return pair_colors(
        palette,
        colors[interval],
        colors[interval + 1],
        labels[interval],
        labels[interval + 1],
        pairs,
    )


def _median_spacing(points: np.ndarray) -> float:
    """Median distance of a point to its nearest neighbour (1 for fewer than two points)."""
    points = np.asarray(points, dtype=np.float64)
    if len(points) < 2:
        return 1.0
    distances, _ = cKDTree(points).query(points, k=2)
    spacing = float(np.median(distances[:, 1]))
    return spacing if spacing > 0 else 1.0
