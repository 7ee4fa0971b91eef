"""evaluate: leave-one-out reconstruction of every interior scan (thesis §4.4, "Verification")."""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path

import numpy as np

from otmorph.io.artifacts import read_npz, write_json
from otmorph.io.images import write_png
from otmorph.plants.evaluate import (
    differences_by_match,
    distance_statistics,
    nearest_distances,
    nearest_neighbour_statistics,
)
from otmorph.plants.interpolate import PointPairs, interpolate
from otmorph.plants.segment_transport import (
    MatchProblem,
    TransportSettings,
    solvers_used,
    transport_matches,
)
from otmorph.render.evaluation_figure import evaluation_figure
from otmorph.stages.logs import Progress, stage_logger


def evaluate_sequence(
    aligned: str | Path,
    align_summary: str | Path,
    transports: list[str | Path],
    times: list[float],
    settings: dict,
    up_axis: str,
    threads: int,
    truths: list[str | Path] | None,
    output_summary: str | Path,
    output_picture: str | Path,
) -> None:
    """Reconstruct scan i from scans i − 1 and i + 1 at its time; compare with the scan.

    For every interior scan i the segment-wise point pairs of (i − 1, i + 1)
    (``transports[i − 1]``, from ``ot_solve`` on that pair) are interpolated
    at t = (t_i − t_{i−1}) / (t_{i+1} − t_{i−1}); the baseline is one
    transport over the whole clouds (no segmentation, thesis Fig. 4.3) with
    the same solver and the sequence's ``max_gap``, without the Gaussian
    pre-alignment (part of our segment-wise method, not of the baseline). By
    default (``max_gap`` 0.02) it is certified within 2 % of the global
    optimum, from the coarse-guided support; with ``max_gap`` null it is the
    thesis' baseline on the raw kNN support, which keeps it off the global
    optimum and flatters the segment-wise result.
    Distances are nearest-neighbour distances both ways, in the unit cube
    (the sequence's bounding box scaled so its longest side is 1). With
    ``truths`` (synthetic sequences) both are also compared with the
    generator's noise-free points at that time, and the scan itself with them
    (the noise floor). Per reconstruction, ``by_match`` says where the
    difference between the two lies, by match of the pair's transport
    (:func:`otmorph.plants.evaluate.differences_by_match`); where the
    segment-wise one loses a distance, the log names the match that loses most.
    """
    started = time.perf_counter()
    arrays = read_npz(aligned)
    count = len(times)
    if count < 3:
        raise ValueError(f"times: leave-one-out needs ≥ 3 scans, received {count}")
    if len(transports) != count - 2:
        raise ValueError(
            f"transports: expected {count - 2} (one per interior scan), received {len(transports)}"
        )
    clouds = [arrays[f"points_{index:03d}"] for index in range(count)]
    everything = np.concatenate(clouds)
    extent = float(np.max(everything.max(axis=0) - everything.min(axis=0)))
    scale = 1.0 / extent
    alignment = json.loads(Path(align_summary).read_text(encoding="utf-8"))
    transforms = [np.asarray(scan["transform"]) for scan in alignment["scans"]]
    origin = np.asarray(alignment["origin"], dtype=np.float64)
    transport_settings = TransportSettings(**settings)
    # Certified (max_gap set), the baseline is the global optimum within max_gap whatever
    # support it was priced from, so it keeps the coarse guide, which makes it fast (on the
    # raw support the network simplex priced tomato4d's whole clouds for minutes a solve);
    # unrefined, it is the thesis' baseline on the raw kNN support.
    baseline_settings = dataclasses.replace(
        transport_settings,
        prealign="none",
        guide="none" if transport_settings.max_gap is None else transport_settings.guide,
    )
    progress = Progress("leave-one-out reconstructions", count - 2)
    records, picture_rows, baseline_solves = [], [], []
    for index in range(1, count - 1):
        t = (times[index] - times[index - 1]) / (times[index + 1] - times[index - 1])
        pairs = PointPairs.from_arrays(read_npz(transports[index - 1]))
        segmentwise = interpolate(pairs, t)
        whole, baseline_records = transport_matches(
            clouds[index - 1],
            clouds[index + 1],
            [MatchProblem(np.arange(len(clouds[index - 1])), np.arange(len(clouds[index + 1])))],
            baseline_settings,
            threads,
        )
        baseline_solves.extend(baseline_records)
        baseline = interpolate(whole, t)
        scan = clouds[index]
        # reconstruction → scan distances serve the statistics and the picture
        forward = {
            name: nearest_distances(cloud, scan)
            for name, cloud in (("segmentwise", segmentwise), ("baseline", baseline))
        }
        record = {
            "scan": index,
            "from": [index - 1, index + 1],
            "t": t,
            "points": {
                "scan": len(scan),
                "segmentwise": len(segmentwise),
                "baseline": len(baseline),
            },
            "segmentwise": distance_statistics(
                forward["segmentwise"], nearest_distances(scan, segmentwise), scale
            ),
            "baseline": distance_statistics(
                forward["baseline"], nearest_distances(scan, baseline), scale
            ),
        }
        record["by_match"] = differences_by_match(segmentwise, pairs.match, baseline, scan, scale)
        if truths is not None:
            truth = read_npz(truths[index])
            exact = _in_aligned_frame(
                truth["true_points"], truth["displacement"], origin, transforms[index]
            )
            record["exact_surface"] = {
                "segmentwise": nearest_neighbour_statistics(segmentwise, exact, scale),
                "baseline": nearest_neighbour_statistics(baseline, exact, scale),
                "scan": nearest_neighbour_statistics(scan, exact, scale),
            }
        records.append(record)
        _log_losses(record)
        picture_rows.append(
            (
                scan,
                segmentwise,
                forward["segmentwise"],
                baseline,
                forward["baseline"],
            )
        )
        progress.step(
            index,
            f"(scan {index}: mean distance segment-wise "
            f"{record['segmentwise']['reconstruction_to_reference']['mean']:.3g}, baseline "
            f"{record['baseline']['reconstruction_to_reference']['mean']:.3g})",
        )
    better = all(
        r["segmentwise"][d]["mean"] < r["baseline"][d]["mean"]
        for r in records
        for d in ("reconstruction_to_reference", "reference_to_reconstruction")
    )
    write_json(
        output_summary,
        {
            "unit_cube_scale": scale,
            "solver": solvers_used(baseline_solves, transport_settings.solver),
            "prealign": transport_settings.prealign,
            "baseline": (
                "one transport over the whole clouds on the raw kNN support (thesis Fig. 4.3)"
                if transport_settings.max_gap is None
                else "one transport over the whole clouds, certified within baseline_max_gap "
                "of the global optimum"
            ),
            "baseline_max_gap": transport_settings.max_gap,
            "segmentwise_better_on_both_distances": better,
            "reconstructions": records,
            "summary": _pooled(records),
        },
    )
    titles = [
        f"scan {r['scan']} (time {times[r['scan']]:g}) rebuilt from scans {r['from'][0]} and "
        f"{r['from'][1]} at t = {r['t']:.2f}"
        for r in records
    ]
    write_png(output_picture, evaluation_figure(picture_rows, up_axis, titles=titles, scale=scale))
    stage_logger().info(
        "%d reconstructions in %.2f s; segment-wise better than the baseline on both distances: %s",
        len(records),
        time.perf_counter() - started,
        better,
    )


def _log_losses(record):
    """Log, for each distance the segment-wise reconstruction loses, the match that loses most."""
    for distance in ("reconstruction_to_reference", "reference_to_reconstruction"):
        segmentwise = record["segmentwise"][distance]["mean"]
        baseline = record["baseline"][distance]["mean"]
        if segmentwise <= baseline:
            continue
        worst = max(record["by_match"], key=lambda entry: entry[distance]["difference"])
        figures = worst[distance]
        stage_logger().warning(
            "scan %d, %s: segment-wise %.4g against the baseline's %.4g; most of it near "
            "match %d (+%.4g of the difference; there segment-wise %s, baseline %s)",
            record["scan"],
            distance.replace("_", " "),
            segmentwise,
            baseline,
            worst["match"],
            figures["difference"],
            _figure(figures["segmentwise"]),
            _figure(figures["baseline"]),
        )


def _figure(value):
    return "—" if value is None else f"{value:.4g}"


def _in_aligned_frame(points, displacement, origin, transform):
    """Truth points (plant frame) → as scanned (displacement) → offsets from the local
    origin → aligned (the align transform)."""
    observed = points @ displacement[:3, :3].T + displacement[:3, 3] - origin
    return observed @ transform[:3, :3].T + transform[:3, 3]


def _pooled(records):
    """Means over the reconstructions of each method's mean distances, both ways."""
    pooled = {}
    for method in ("segmentwise", "baseline"):
        pooled[method] = {
            direction: float(np.mean([r[method][direction]["mean"] for r in records]))
            for direction in ("reconstruction_to_reference", "reference_to_reconstruction")
        }
    return pooled
