"""Transport stages: point pairs per scan pair (ot_solve) and the animation frames."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from otmorph.io.artifacts import read_npz, write_json, write_npz
from otmorph.io.segmentation import segmentation_from_arrays
from otmorph.plants.interpolate import PointPairs, frame_schedule, interpolate
from otmorph.plants.segment_colors import scan_pair_colors
from otmorph.plants.segment_transport import (
    MatchProblem,
    TransportSettings,
    solvers_used,
    transport_matches,
)
from otmorph.stages.logs import Progress, stage_logger


def match_problems(
    segment_p: dict, segment_q: dict, summary: dict, virtual: dict, decay_mode: str
) -> list[MatchProblem]:
    """The transport problem of every match of a ``hierarchy_match`` artifact, in order.

    The matched groups of a matching by shape are crossable (see
    :func:`transport_matches`); those matched by equal part names are not.
    """
    segmentation_p = segmentation_from_arrays(segment_p)
    segmentation_q = segmentation_from_arrays(segment_q)

    problems = []
    for number, match in enumerate(summary["matches"]):
        if match["kind"] == "growth":
            problems.append(
                MatchProblem(
                    virtual[f"growth_{number:03d}_source"],
                    segmentation_q.group_members(match["target_segments"]),
                )
            )
        elif match["kind"] == "decay":
            problems.append(
                MatchProblem(
                    virtual[f"decay_{number:03d}_source"],
                    np.zeros(0, dtype=np.int64),
                    decay_target=virtual[f"decay_{number:03d}_target"],
                    fade=decay_mode == "fade",
                )
            )
        else:
            problems.append(
                MatchProblem(
                    segmentation_p.group_members(match["source_segments"]),
                    segmentation_q.group_members(match["target_segments"]),
                    crossable=summary["by"] == "shape",
                )
            )
    return problems


def crossing_price(summary: dict, settings: TransportSettings) -> float | None:
    """μ of a scan pair (scan units²): ``settings.crossing_price`` × the match's λ, or None."""
    if settings.crossing_price is None:
        return None
    return settings.crossing_price * summary["correspondence"]["creation_cost"]


def solve_pair(
    segment_p: str | Path,
    segment_q: str | Path,
    match_arrays: str | Path,
    match_summary: str | Path,
    settings: dict,
    decay_mode: str,
    threads: int,
    output_arrays: str | Path,
    output_summary: str | Path,
) -> None:
    """ot_solve: the point pairs of every matched segment pair of one scan pair.

    Writes the :class:`PointPairs` arrays to ``output_arrays`` and, per
    match, sizes, solver figures and pair count to ``output_summary``.
    Sinkhorn runs that stop above their tolerance are counted there and
    logged with their figures.
    """
    arrays_p, arrays_q = read_npz(segment_p), read_npz(segment_q)
    summary = json.loads(Path(match_summary).read_text(encoding="utf-8"))
    problems = match_problems(arrays_p, arrays_q, summary, read_npz(match_arrays), decay_mode)
    transport_settings = TransportSettings(**settings)
    logger = stage_logger()
    progress = Progress(f"transport pair {summary['pair']}", len(problems))
    finished = []

    def on_done(number, record):
        finished.append(number)
        detail = f"(match {number}: {record['sizes'][0]} → {record['sizes'][1]} points"
        crossing = record.get("crossing", {})
        joint = crossing.get("transport")
        figures = crossing.get("alone", record)
        if joint is not None:
            together = joint["route"] == "one transport"
            if together:
                verdict = "crossings pay, solved as one transport"
            elif "joint" in joint:
                verdict = "solved as one transport, no cheaper: the groups' own plans kept"
            else:
                verdict = "no crossing pays"
            detail += (
                f"; matches {joint['crossing']['matches']} at crossing price "
                f"{joint['crossing']['price']:.4g}: {verdict}"
            )
            figures = joint if together else figures
        if "iterations" in figures:
            detail += f", {figures['iterations']} iterations, error {figures['marginal_error']:.2g}"
        if figures.get("optimality_gap") is not None:
            detail += f", gap to the optimum ≤ {figures['optimality_gap']:.2%} of the cost"
        if "crossing" in record:
            detail += f", {record['crossing']['kept']:.1%} of its mass kept"
        progress.step(len(finished), detail + f", {record['seconds']:.2f} s)")
        if figures.get("warning"):
            logger.warning("match %d: %s", number, figures["warning"])

    price = crossing_price(summary, transport_settings)
    pairs, records = transport_matches(
        arrays_p["points"],
        arrays_q["points"],
        problems,
        transport_settings,
        threads,
        on_done,
        price,
    )
    for record, match in zip(records, summary["matches"], strict=True):
        record.pop("seconds")
        record["kind"] = match["kind"]
    crossing = _crossing_summary(records, transport_settings)
    not_converged = [r["match"] for r in records if r.get("converged") is False]
    if crossing is not None and crossing.get("converged") is False:
        not_converged += crossing["crossing"]["matches"]
    write_npz(output_arrays, pairs.arrays())
    write_json(
        output_summary,
        {
            "pair": summary["pair"],
            "solver": solvers_used(records, transport_settings.solver),
            "pairs": len(pairs),
            "points": [len(arrays_p["points"]), len(arrays_q["points"])],
            "not_converged": not_converged,
            "crossing": crossing,
            "matches": records,
        },
    )
    if not_converged:
        logger.warning(
            "%d of %d Sinkhorn problems stopped above tolerance %g: matches %s",
            len(not_converged),
            len(records),
            transport_settings.tolerance,
            not_converged,
        )


def _crossing_summary(records: list[dict], settings: TransportSettings) -> dict | None:
    """The joint transport of the crossable matches (taken out of its first record), or None."""
    for record in records:
        transport = record.get("crossing", {}).pop("transport", None)
        if transport is not None:
            transport["factor_of_creation_cost"] = settings.crossing_price
            return transport
    return None


def colored_intervals(transports: list[str | Path], scan_arrays: list[str | Path]):
    """Each scan interval's point pairs with their start and end colours, in time order.

    Yields
    ------
    (PointPairs, (k, 3) float, (k, 3) float)
        Interval i's pairs (``transports[i]``) and :func:`scan_pair_colors` of
        scans i and i + 1 (``scan_arrays``; their colours, or the match's).
    """
    colors = [read_npz(path).get("colors") for path in scan_arrays]
    for interval, path in enumerate(transports):
        pairs = PointPairs.from_arrays(read_npz(path))
        yield pairs, *scan_pair_colors(pairs, colors[interval], colors[interval + 1])


def write_frames(
    transports: list[str | Path],
    scan_arrays: list[str | Path],
    times: list[float],
    frames_per_time_unit: float,
    output_arrays: str | Path,
    output_summary: str | Path,
) -> None:
    """The animation frames of a sequence: positions, colours and labels per frame.

    Frame f gets ``positions_FFFF`` (k, 3) float64 (offsets from the
    sequence's local origin, ``align.json``), ``colors_FFFF`` (k, 3)
    float32 in [0, 1] (the scans' colours blended along each pair, or the
    match's colour when the scans have none), ``labels_FFFF`` (k,) int64 (the
    match number) and ``opacity_FFFF`` (k,) float32 (1, falling to 0 over an
    interval for pairs that fade). The summary lists each frame's time,
    interval, local t and point count: one fixed count per scan interval.
    """
    if len(transports) != len(times) - 1:
        raise ValueError(
            f"transports: expected {len(times) - 1} (one per scan interval), "
            f"received {len(transports)}"
        )
    started = time.perf_counter()
    schedule = frame_schedule(times, frames_per_time_unit)
    progress = Progress("frames", len(schedule))
    arrays: dict[str, np.ndarray] = {}
    intervals = []
    for interval, (pairs, start_color, end_color) in enumerate(
        colored_intervals(transports, scan_arrays)
    ):
        intervals.append({"interval": interval, "points": len(pairs)})
        for frame in (f for f in schedule if f.interval == interval):
            key = f"{frame.number:04d}"
            arrays[f"positions_{key}"] = interpolate(pairs, frame.t)
            arrays[f"colors_{key}"] = ((1 - frame.t) * start_color + frame.t * end_color).astype(
                np.float32
            )
            arrays[f"labels_{key}"] = pairs.match
            arrays[f"opacity_{key}"] = np.where(pairs.fade, 1.0 - frame.t, 1.0).astype(np.float32)
            progress.step(frame.number + 1)
    write_npz(output_arrays, arrays)
    write_json(
        output_summary,
        {
            "frames_per_time_unit": frames_per_time_unit,
            "intervals": intervals,
            "frames": [
                {
                    "frame": f.number,
                    "time": f.time,
                    "interval": f.interval,
                    "t": f.t,
                    "points": intervals[f.interval]["points"],
                }
                for f in schedule
            ],
        },
    )
    stage_logger().info(
        "%d frames of %s points in %.2f s",
        len(schedule),
        [i["points"] for i in intervals],
        time.perf_counter() - started,
    )
