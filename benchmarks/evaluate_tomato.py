"""Plant structure on the real tomato4d scans: segment counts, pictures, growth in the matching.

Usage: ``.venv/bin/python benchmarks/evaluate_tomato.py`` (needs
``../shared/data/tomato4d``). Runs the workflow on the four scans (days 0, 1,
3, 5; no labels, already registered) in ``benchmarks/output/tomato4d`` and
writes ``benchmarks/output/tomato4d/evaluation.md``: points and segments per
day, the segmentation pictures' paths, and per pair of days the matched,
growth and decay segments with the times of the stages (from the logs).
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
TOMATO = ROOT.parent / "shared" / "data" / "tomato4d"
WORK = ROOT / "benchmarks" / "output" / "tomato4d"
SCANS = [("03-05.xyz", 0.0), ("03-06.xyz", 1.0), ("03-08.ply", 3.0), ("03-10.ply", 5.0)]
# Wide cotyledons are not thin structures: a longer c and a larger minimum segment than the
# defaults keep each blade in a few pieces (see the closing note of the plant-structure issue).
SEGMENT = {"bifurcation_length": 0.3, "min_segment_fraction": 0.02}


def _seconds(log: Path) -> float:
    match = re.search(r"finished in ([0-9.]+) s", log.read_text())
    return float(match.group(1)) if match else float("nan")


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
        pair = json.loads((results / f"match/pair_{index:03d}.json").read_text())
        seconds = _seconds(logs / f"match/pair_{index:03d}.log")
        counts = pair["counts"]
        lines.append(
            f"| {SCANS[index][1]:g} → {SCANS[index + 1][1]:g} | {counts['matched']} | "
            f"{counts['growth']} | {counts['decay']} | {seconds:.2f} |"
        )
    text = "\n".join(lines) + "\n"
    (WORK / "evaluation.md").write_text(text, encoding="utf-8")
    print(text)


if __name__ == "__main__":
    main()
