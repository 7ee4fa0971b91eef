"""The workflow on the real tomato4d scans: segments, matching, transport, leave-one-out.

Usage: ``.venv/bin/python benchmarks/evaluate_tomato.py`` (needs
``../shared/data/tomato4d``). Runs the workflow on the four scans (days 0, 1,
3, 5; no labels, already registered) in ``benchmarks/output/tomato4d`` and
writes ``benchmarks/output/tomato4d/evaluation.md``: points and segments per
day, the segmentation pictures' paths, per pair of days the matched, growth
and decay segments and the transport (pairs, time), and the leave-one-out
reconstructions of days 1 (from 0 and 3) and 3 (from 1 and 5) against the
no-segmentation baseline, with the times of the stages (from the logs).
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import yaml

from otmorph.plants.evaluate import nearest_distances

ROOT = Path(__file__).resolve().parents[1]
TOMATO = ROOT.parent / "shared" / "data" / "tomato4d"
WORK = ROOT / "benchmarks" / "output" / "tomato4d"
SCANS = [("03-05.xyz", 0.0), ("03-06.xyz", 1.0), ("03-08.ply", 3.0), ("03-10.ply", 5.0)]
# The defaults: skeleton auto picks the level sets here (the spanning tree cuts each wide
# cotyledon into 5-8 strips, which two dates cut differently); see segment/skeleton.json.
SEGMENT: dict = {}


def _seconds(log: Path) -> float:
    match = re.search(r"finished in ([0-9.]+) s", log.read_text())
    return float(match.group(1)) if match else float("nan")


def _matches(results: Path, source: int, target: int) -> str:
    """One pair's matches as 'P segments → Q segments' with the segments' point shares."""
    shares = []
    for index in (source, target):
        segments = np.load(results / f"segment/scan_{index:03d}.npz")["segments"]
        shares.append(np.bincount(segments) / len(segments))
    pair = json.loads((results / f"match/{source:03d}_{target:03d}.json").read_text())
    parts = []
    for match in pair["matches"]:
        sides = [
            "+".join(f"{s} ({100 * shares[side][s]:.0f} %)" for s in match[key]) or "—"
            for side, key in ((0, "source_segments"), (1, "target_segments"))
        ]
        parts.append(f"{sides[0]} → {sides[1]} {match['kind']}")
    return "; ".join(parts)


def _by_match(results: Path, evaluation: dict) -> list[str]:
    """Where each reconstruction differs from the baseline (the artifact's ``by_match``), and
    what the real scans score as a 'reconstruction' of day 3."""
    lines = [
        "Where segment-wise and baseline differ, by match of the pair's transport (regions of "
        "the segment-wise points; means, unit cube; share: the region's part of the "
        "difference of the overall means, segment-wise minus baseline):",
        "",
        "| day | match | points segment-wise / baseline | reconstruction → scan | share | "
        "scan points | scan → reconstruction | share |",
        "|---:|---:|---|---|---:|---:|---|---:|",
    ]

    def pair(figures):
        return " / ".join("—" if figures[k] is None else f"{figures[k]:.4f}" for k in
                          ("segmentwise", "baseline"))  # fmt: skip

    for record in evaluation["reconstructions"]:
        for entry in record["by_match"]:
            forward, backward = (
                entry["reconstruction_to_reference"],
                entry["reference_to_reconstruction"],
            )
            counts = forward["points"]
            lines.append(
                f"| {SCANS[record['scan']][1]:g} | {entry['match']} | "
                f"{counts['segmentwise']} / {counts['baseline']} | {pair(forward)} | "
                f"{forward['difference']:+.4f} | {backward['points']} | {pair(backward)} | "
                f"{backward['difference']:+.4f} |"
            )
    clouds = [np.load(results / f"segment/scan_{i:03d}.npz")["points"] for i in range(len(SCANS))]
    scale = evaluation["unit_cube_scale"]
    lines += ["", "The real scans as a 'reconstruction' of day 3 (mean, both ways):", ""]
    for name, cloud in (("day 1", clouds[1]), ("day 5", clouds[3])):
        forward = nearest_distances(cloud, clouds[2]).mean() * scale
        back = nearest_distances(clouds[2], cloud).mean() * scale
        lines.append(f"- {name}: {forward:.4f} / {back:.4f}")
    return lines


def main() -> None:
    if not TOMATO.is_dir():
        sys.exit(f"{TOMATO} is not present")
    WORK.mkdir(parents=True, exist_ok=True)
    link = WORK / "tomato4d"
    if not link.exists():
        link.symlink_to(TOMATO)
    config = {
        "plants": {
            "tomato": {
                "labels": "none",
                "up_axis": "z",
                "align": "none",
                "segment": SEGMENT,
                "frames_per_time_unit": 1,
                "scans": [{"path": f"tomato4d/{name}", "time": time} for name, time in SCANS],
            }
        }
    }
    (WORK / "config.yaml").write_text(yaml.safe_dump(config), encoding="utf-8")
    subprocess.run(
        [
            sys.executable,
            "-m",
            "snakemake",
            "-s",
            str(ROOT / "Snakefile"),
            "--configfile",
            "config.yaml",
            "--cores",
            "2",
            "--quiet",
        ],
        cwd=WORK,
        check=True,
    )
    results = WORK / "results" / "plants" / "tomato"
    logs = WORK / "results" / "logs" / "plants" / "tomato"
    lines = [
        "# tomato4d: segmentation and matching (no labels)",
        "",
        f"Segment settings: {SEGMENT} (others default).",
        "",
        "| day | file | points | segments | segment s | picture |",
        "|---:|---|---:|---:|---:|---|",
    ]
    for index, (name, time) in enumerate(SCANS):
        summary = json.loads((results / f"segment/scan_{index:03d}.json").read_text())
        points = sum(entry["points"] for entry in summary["provenance"])
        seconds = _seconds(logs / f"segment/scan_{index:03d}.log")
        picture = (results / f"segment/scan_{index:03d}.png").relative_to(ROOT)
        lines.append(
            f"| {time:g} | {name} | {points} | {summary['segments']} | {seconds:.2f} | {picture} |"
        )
    lines += ["", "| days | matched | growth | decay | match s |", "|---|---:|---:|---:|---:|"]
    for index in range(len(SCANS) - 1):
        pair = json.loads((results / f"match/{index:03d}_{index + 1:03d}.json").read_text())
        seconds = _seconds(logs / f"match/{index:03d}_{index + 1:03d}.log")
        counts = pair["counts"]
        lines.append(
            f"| {SCANS[index][1]:g} → {SCANS[index + 1][1]:g} | {counts['matched']} | "
            f"{counts['growth']} | {counts['decay']} | {seconds:.2f} |"
        )
    lines += ["", "Matches (segment numbers as in the pictures; share of the scan's points):", ""]
    for source, target in [(i, i + 1) for i in range(len(SCANS) - 1)] + [(1, 3)]:
        lines.append(
            f"- days {SCANS[source][1]:g} → {SCANS[target][1]:g}: "
            + _matches(results, source, target)
        )
    lines += [
        "",
        "| scans | transport pairs | problems | crossing | ot_solve s | cost (mm²) | optimum ≥ "
        "| widest gap |",
        "|---|---:|---:|---|---:|---:|---:|---:|",
    ]
    indices = range(len(SCANS))
    for source, target in [(i, i + 1) for i in indices[:-1]] + [(i, i + 2) for i in indices[:-2]]:
        name = f"{source:03d}_{target:03d}"
        transport = json.loads((results / f"transport/{name}.json").read_text())
        seconds = _seconds(logs / f"transport/{name}.log")
        # summed over the problems, each certified (the matched groups' joint problem, where
        # they may cross, as one)
        crossing = transport.get("crossing")
        solved = [m for m in transport["matches"] if m.get("lower_bound") is not None]
        solved += [crossing] if crossing is not None else []
        cost = sum(m["cost"] for m in solved)
        bound = sum(m["lower_bound"] for m in solved)
        gap = max((m["optimality_gap"] for m in solved), default=0.0)
        route = "—"
        if crossing is not None:
            kept = [m["crossing"]["kept"] for m in transport["matches"] if "crossing" in m]
            route = f"{crossing['route']} (kept ≥ {min(kept):.1%})"
        lines.append(
            f"| day {SCANS[source][1]:g} → {SCANS[target][1]:g} | {transport['pairs']} | "
            f"{len(transport['matches'])} | {route} | {seconds:.2f} | {cost:.2f} | {bound:.2f} | "
            f"{gap:.1%} |"
        )
    evaluation = json.loads((results / "evaluation.json").read_text())
    lines += [
        "",
        "Leave-one-out (unit cube; nearest-neighbour distance, mean / std / max):",
        "",
        "| day | from days | method | reconstruction → scan | scan → reconstruction |",
        "|---:|---|---|---|---|",
    ]
    for record in evaluation["reconstructions"]:
        for method in ("segmentwise", "baseline"):
            cells = [
                " / ".join(f"{record[method][d][k]:.5f}" for k in ("mean", "std", "max"))
                for d in ("reconstruction_to_reference", "reference_to_reconstruction")
            ]
            days = " and ".join(f"{SCANS[i][1]:g}" for i in record["from"])
            lines.append(
                f"| {SCANS[record['scan']][1]:g} | {days} | {method} | {cells[0]} | {cells[1]} |"
            )
    lines += [
        "",
        "Segment-wise better than the baseline on both distances: "
        f"{evaluation['segmentwise_better_on_both_distances']} "
        f"(evaluate {_seconds(logs / 'evaluate.log'):.1f} s; thesis, Komatsuna: mean 0.001728, "
        "std 0.001130, max 0.00788).",
    ]
    lines += ["", *_by_match(results, evaluation)]
    text = "\n".join(lines) + "\n"
    (WORK / "evaluation.md").write_text(text, encoding="utf-8")
    print(text)


if __name__ == "__main__":
    main()
