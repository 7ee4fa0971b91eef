"""Plant-structure stages: align a sequence, segment a scan, match a scan pair."""

from __future__ import annotations

import time
import warnings
from pathlib import Path

import numpy as np

from otmorph.errors import AlignmentError, NumericalWarning
from otmorph.io.artifacts import read_json, read_npz, write_json, write_npz
from otmorph.io.images import write_png
from otmorph.io.segmentation import segmentation_arrays, segmentation_from_arrays
from otmorph.plants.align import align_pair, apply_transform, local_origin
from otmorph.plants.correspondence import correspond_with_settings
from otmorph.plants.match import MATCH_KINDS
from otmorph.plants.segment import segment_with_settings
from otmorph.plants.skeleton_choice import choose_skeleton
from otmorph.plants.virtual import virtual_segments
from otmorph.render.alignment_figure import alignment_figure
from otmorph.render.segmentation_figure import segmentation_figure
from otmorph.stages.logs import Progress, stage_logger

ALIGN_METHODS = ("icp", "none")
ALIGN_FAILURE_MODES = ("error", "warn")


def align_sequence(
    scan_arrays: list[str | Path],
    up_axis: str,
    method: str,
    seed: int,
    output_arrays: str | Path,
    output_summary: str | Path,
    on_failure: str = "error",
    sequence_summary: str | Path | None = None,
    output_picture: str | Path | None = None,
) -> None:
    """Align every scan to its predecessor, into the first scan's frame.

    With ``method="icp"`` each later scan goes through
    :func:`otmorph.plants.align.align_pair` (turns about the up axis, and a
    search over every rotation for scans from independent sessions). A scan
    that no route aligns stops the stage with an
    :class:`~otmorph.errors.AlignmentError` naming both scans and the best
    figures, and nothing is written; with ``on_failure="warn"`` it keeps the
    base-anchor translation and the warning goes to the log, the summary and
    (through it) the USD's custom data.

    Points are stored as offsets from the sequence's local origin
    (:func:`otmorph.plants.align.local_origin` of the first scan), so
    georeferenced coordinates keep their precision in every later stage:
    world = aligned + origin. Writes ``origin`` (3,) float64 and, per scan,
    ``points_NNN`` (n, 3) float64 (and ``labels_NNN`` where labelled) to
    ``output_arrays``; the origin and, per scan, the 4 × 4 transform (acting
    on offsets from the origin), fitness, RMSE and whether ICP was accepted
    to ``output_summary``, with the ``route`` that aligned it (one of
    :data:`otmorph.plants.align.ROUTES`) and its ``coverage``.

    Parameters
    ----------
    on_failure : {"error", "warn"}
    sequence_summary : path, optional
        The ingest stage's ``sequence.json``: its scan sources name the scans
        in messages (else the array files do).
    output_picture : path, optional
        A PNG of the aligned scans side by side, each over its predecessor
        (:func:`otmorph.render.alignment_figure.alignment_figure`).
    """
    if method not in ALIGN_METHODS:
        raise ValueError(f"method: expected one of {ALIGN_METHODS}, received {method!r}")
    if on_failure not in ALIGN_FAILURE_MODES:
        raise ValueError(
            f"on_failure: expected one of {ALIGN_FAILURE_MODES}, received {on_failure!r}"
        )
    sources = [str(path) for path in scan_arrays]
    if sequence_summary is not None:
        sources = [scan["source"] for scan in read_json(sequence_summary)["scans"]]
    logger = stage_logger()
    progress = Progress("align scans", len(scan_arrays))
    arrays: dict[str, np.ndarray] = {}
    scans = []
    previous = origin = None
    for index, path in enumerate(scan_arrays):
        scan = read_npz(path)
        if origin is None:
            origin = local_origin(scan["points"])
            arrays["origin"] = origin
            logger.info("local origin %s (world = aligned + origin)", origin.tolist())
        points = scan["points"] - origin
        record = {
            "index": index,
            "transform": np.eye(4).tolist(),
            "fitness": None,
            "rmse": None,
            "accepted": True,
            "route": "given frame",
            "start_angle_deg": 0.0,
            "coverage": None,
            "starts": 0,
            "warning": None,
        }
        if method == "icp" and previous is not None:
            started = time.perf_counter()
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always", NumericalWarning)
                result = align_pair(points, previous, up_axis=up_axis, seed=seed)
            problems = [str(warning.message) for warning in caught]
            if not result.accepted and on_failure == "error":
                raise AlignmentError(
                    f"{sources[index]}: cannot be aligned onto scan {index - 1} "
                    f"({sources[index - 1]}): {'; '.join(problems)}. Are they the same plant? "
                    "If the scans already share one frame (one scanner and set-up), set "
                    "align: none; else align.on_failure: warn goes on with the base-anchor "
                    "translation."
                )
            for problem in problems:
                logger.warning("scan %d (%s): %s", index, sources[index], problem)
                record["warning"] = problem
            points = apply_transform(points, result.transform)
            record.update(
                transform=result.transform.tolist(),
                fitness=result.fitness,
                rmse=result.rmse,
                accepted=result.accepted,
                route=result.route,
                start_angle_deg=result.start_angle_deg,
                coverage=result.coverage,
                starts=result.starts,
            )
            logger.info(
                "scan %d: %s by %s (%d ICP starts), fitness %.3f, coverage %.3f, RMSE %.4g, "
                "height profile %.3f from the predecessor's as aligned, %.3f turned over, %.2f s",
                index,
                "aligned" if result.accepted else "NOT aligned",
                result.route,
                result.starts,
                result.fitness,
                result.coverage,
                result.rmse,
                result.upright.as_aligned,
                result.upright.reversed,
                time.perf_counter() - started,
            )
            if result.passed_over is not None:
                logger.info("scan %d: %s", index, result.passed_over)
        arrays[f"points_{index:03d}"] = points
        if "labels" in scan:
            arrays[f"labels_{index:03d}"] = scan["labels"]
        if "label_names" in scan:
            arrays[f"label_names_{index:03d}"] = scan["label_names"]
        scans.append(record)
        previous = points
        progress.step(index + 1, f"(fitness {record['fitness']}, rmse {record['rmse']})")
    write_npz(output_arrays, arrays)
    if output_picture is not None:
        clouds = [arrays[f"points_{index:03d}"] for index in range(len(scan_arrays))]
        write_png(output_picture, alignment_figure(clouds, up_axis))
    write_json(
        output_summary,
        {
            "method": method,
            "on_failure": on_failure,
            "up_axis": up_axis,
            "origin": origin.tolist(),
            "scans": scans,
        },
    )


def choose_sequence_skeleton(
    aligned: str | Path,
    labels: str,
    up_axis: str,
    settings: dict,
    output_summary: str | Path,
) -> None:
    """Resolve ``segment.skeleton`` for a whole sequence; write the choice and its figures.

    With ``skeleton: auto`` on unlabelled scans every scan is segmented with
    both skeletons, and the level sets replace the spanning tree where their
    flow agreement is larger on every draw
    (:func:`otmorph.plants.skeleton_choice.choose_skeleton`); a configured
    skeleton is recorded as given; labelled scans are segmented by their
    labels and use none.

    Parameters
    ----------
    aligned : path
        The sequence's ``aligned.npz``.
    labels : {"none", "column", "parts"}
    settings : dict
        The sequence's ``segment`` config.
    output_summary : path
        JSON with ``skeleton`` (the resolved one, or null for labelled scans)
        and ``chosen_by`` (``auto``, ``config`` or ``labels``), and with auto
        the agreement of every pair under both skeletons.
    """
    logger = stage_logger()
    if labels != "none":
        write_json(output_summary, {"skeleton": None, "chosen_by": "labels"})
        logger.info("labelled scans: the segments are the labels, no skeleton")
        return
    if settings["skeleton"] != "auto":
        write_json(output_summary, {"skeleton": settings["skeleton"], "chosen_by": "config"})
        logger.info("skeleton %s, as configured", settings["skeleton"])
        return
    arrays = read_npz(aligned)
    scans = [arrays[key] for key in sorted(arrays) if key.startswith("points_")]
    progress = Progress(
        "skeleton choice: segment-flow agreement of successive pairs", len(scans) - 1
    )
    choice = choose_skeleton(scans, up_axis, settings, on_pair=lambda done, _: progress.step(done))
    report = choice.report()
    write_json(output_summary, report)
    logger.info(
        "skeleton %s: mean flow agreement %s, segments per scan %s, %.2f s",
        choice.skeleton,
        {name: round(value["mean"], 4) for name, value in report["agreement"].items()},
        report["segments"],
        choice.seconds,
    )


def resolved_skeleton(skeleton: str, skeleton_choice: str | Path | None) -> str:
    """``segment.skeleton`` with ``auto`` replaced by the sequence's choice.

    Parameters
    ----------
    skeleton : str
        The sequence's configured skeleton.
    skeleton_choice : path or None
        The ``skeleton.json`` of :func:`choose_sequence_skeleton`; needed only
        where ``skeleton`` is ``"auto"``.
    """
    if skeleton != "auto":
        return skeleton
    if skeleton_choice is None:
        raise ValueError(
            "segment.skeleton: auto is chosen per sequence; expected the sequence's "
            "skeleton.json (stage choose-skeleton), received none"
        )
    chosen = read_json(skeleton_choice)["skeleton"]
    if chosen is None:
        raise ValueError(
            f"{skeleton_choice}: expected the skeleton chosen for unlabelled scans, found "
            "none (it was written for labelled scans); rerun choose-skeleton with --labels none"
        )
    return chosen


def segment_scan(
    aligned: str | Path,
    index: int,
    labels: str,
    up_axis: str,
    settings: dict,
    output_arrays: str | Path,
    output_summary: str | Path,
    output_picture: str | Path,
    skeleton_choice: str | Path | None = None,
) -> None:
    """Segment one aligned scan and build its hierarchy; write arrays, summary and picture.

    Parameters
    ----------
    aligned : path
        The sequence's ``aligned.npz``.
    index : int
        Scan index.
    labels : {"none", "column", "parts"}
        Labelled scans use :func:`hierarchy_from_labels`, others
        :func:`segment_thin_structures`.
    settings : dict
        The sequence's ``segment`` config (k, bifurcation_length,
        bifurcation_unit, voxel_fraction, min_segment_fraction, skeleton,
        level_width, contact_distance, root).
    skeleton_choice : path, optional
        The sequence's ``skeleton.json``; needed where ``settings["skeleton"]``
        is ``"auto"`` (see :func:`resolved_skeleton`).
    """
    started = time.perf_counter()
    if labels == "none":
        settings = {
            **settings,
            "skeleton": resolved_skeleton(settings["skeleton"], skeleton_choice),
        }
    arrays = read_npz(aligned)
    points = arrays[f"points_{index:03d}"]
    segmentation = segment_with_settings(
        points,
        up_axis,
        settings,
        None if labels == "none" else arrays[f"labels_{index:03d}"],
        arrays.get(f"label_names_{index:03d}"),
    )
    sizes = segmentation.sizes()
    empty = [
        int(s)
        for s in np.flatnonzero(sizes == 0)
        if s != segmentation.root or not segmentation.virtual_root
    ]
    if empty:
        raise ValueError(f"scan {index}: segments {empty} hold no points")
    write_npz(output_arrays, {"points": points, **segmentation_arrays(segmentation)})
    write_json(
        output_summary,
        {
            "index": index,
            "segments": segmentation.count,
            "root": segmentation.root,
            "virtual_root": segmentation.virtual_root,
            "hierarchy": [
                [int(parent), int(child)]
                for child, parent in enumerate(segmentation.parents)
                if parent >= 0
            ],
            "provenance": [
                {
                    "segment": segment,
                    "points": int(sizes[segment]),
                    "origin": (
                        "virtual root"
                        if segmentation.virtual_root and segment == segmentation.root
                        else f"label {segmentation.label_names[segment]}"
                        if segmentation.source_labels[segment] >= 0
                        else "geometry"
                    ),
                }
                for segment in range(segmentation.count)
            ],
            "details": segmentation.details,
        },
    )
    write_png(output_picture, segmentation_figure(points, segmentation, up_axis))
    stage_logger().info(
        "scan %d: %d points → %d segments in %.2f s",
        index,
        len(points),
        segmentation.count,
        time.perf_counter() - started,
    )


def match_pair(
    segment_p: str | Path,
    segment_q: str | Path,
    pair: tuple[int, int],
    labels: str,
    up_axis: str,
    settings: dict,
    output_arrays: str | Path,
    output_summary: str | Path,
    skeleton: str = "spanning_tree",
    skeleton_choice: str | Path | None = None,
) -> None:
    """Match the segments of scans ``pair`` = (P, Q); make the virtual segments.

    ``skeleton`` is the unlabelled segmentation's (config ``segment.skeleton``;
    ``"auto"`` is read from the sequence's ``skeleton_choice``, the
    ``skeleton.json`` of :func:`choose_sequence_skeleton`): with
    ``"level_sets"`` the walk opens junctions (see
    :func:`otmorph.plants.match.match_segments`).

    Successive scans make the animation; scans two apart make the
    leave-one-out evaluation.

    Writes the matches to ``output_summary`` and, per growth match ``m``,
    ``growth_MMM_source`` (indices into P of the duplicated points) and, per
    decay match, ``decay_MMM_source`` (indices into P) and ``decay_MMM_target``
    (their end positions) to ``output_arrays``.
    """
    started = time.perf_counter()
    arrays_p, arrays_q = read_npz(segment_p), read_npz(segment_q)
    points_p, points_q = arrays_p["points"], arrays_q["points"]
    segmentation_p = segmentation_from_arrays(arrays_p)
    segmentation_q = segmentation_from_arrays(arrays_q)
    if labels == "none":
        skeleton = resolved_skeleton(skeleton, skeleton_choice)
    correspondence = correspond_with_settings(
        points_p, segmentation_p, points_q, segmentation_q, labels, skeleton, settings
    )
    matches = correspondence.matches
    logger = stage_logger()
    report = correspondence.report()
    logger.info(
        "pair %d→%d: candidates %s; chosen %s, its cost %.4g is %.2f× one global transport's",
        pair[0],
        pair[1],
        {name: round(score["cost"], 6) for name, score in report["candidates"].items()},
        correspondence.chosen,
        report["candidates"].get(correspondence.chosen, {}).get("cost", float("nan")),
        correspondence.ratio,
    )
    if correspondence.fallback:
        logger.warning(
            "pair %d→%d: every segment-wise matching costs more than %.1f× one global "
            "transport (best %.2f×); falling back to one transport over the whole clouds",
            pair[0],
            pair[1],
            report["fallback_ratio"],
            correspondence.ratio,
        )
    virtual = virtual_segments(
        points_p,
        segmentation_p,
        points_q,
        segmentation_q,
        matches,
        settings["growth_points"],
        up_axis,
        settings["decay"],
    )
    records = []
    for number, match in enumerate(matches):
        record = {
            "kind": match.kind,
            "source_segments": list(match.source),
            "target_segments": list(match.target),
            "distance": match.distance,
            "anchor_segments": list(match.anchor),
        }
        if match.kind == "growth":
            record["virtual"] = {
                "side": "source",
                "points": len(virtual[f"growth_{number:03d}_source"]),
                "from": "nearest points of the anchor segments in P",
            }
        elif match.kind == "decay":
            record["virtual"] = {
                "side": "target",
                "points": len(virtual[f"decay_{number:03d}_source"]),
                "from": f"lost points, {settings['decay']}",
            }
        records.append(record)
    counts = {kind: sum(m.kind == kind for m in matches) for kind in MATCH_KINDS}
    write_npz(output_arrays, virtual)
    write_json(
        output_summary,
        {
            "pair": [int(pair[0]), int(pair[1])],
            "by": "labels" if correspondence.chosen == "labels" else "shape",
            "counts": counts,
            "correspondence": report,
            "matches": records,
            "segments": [segmentation_p.count, segmentation_q.count],
        },
    )
    logger.info("pair %d→%d: %s in %.2f s", pair[0], pair[1], counts, time.perf_counter() - started)
