"""otmorph benchmarks: time and peak memory of the stages that exist, as a table.

Usage: ``make benchmark`` (or ``.venv/bin/python benchmarks/run.py [--repeats N]``).
Writes ``benchmarks/output/results.md`` and prints it. Each case runs in a
fresh subprocess ``repeats`` times; the table gives the median wall time and
the median peak resident memory. Cases that compare two ways of doing the
same thing run side by side in the same invocation and report their ratio,
since these machines are shared and noisy.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TOMATO = ROOT.parent / "shared" / "data" / "tomato4d"
OUTPUT = ROOT / "benchmarks" / "output"

# Each case is Python code run in a fresh subprocess with ``work`` (a
# temporary folder), ``TOMATO`` and ``PAINT_FULL`` defined. Lines before
# "# timed" (imports) are not timed; peak memory covers the whole process.
CASES: dict[str, str] = {
    "synthetic plant ci: 4 scans (≤ 5k points)": """
from otmorph.stages.synthetic import generate_plant_scan
# timed
for index in range(4):
    generate_plant_scan([0, 2, 3, 5], index, "ci", 1, "consistent", False,
                        f"{work}/s{index}.ply", f"{work}/s{index}.npz")
""",
    "synthetic plant large: 77,448 + 326,032 points": """
from otmorph.stages.synthetic import generate_plant_scan
# timed
for index in range(2):
    generate_plant_scan([0, 1], index, "large", 1, "consistent", False,
                        f"{work}/s{index}.ply", f"{work}/s{index}.npz")
""",
    "synthetic paint ci: 6 slices 96×96": """
from otmorph.stages.synthetic import generate_paint
# timed
generate_paint("sparkling_brown", "ci", 1, f"{work}/paint")
""",
    "synthetic paint full: 68 slices 480×480": """
from otmorph.stages.synthetic import generate_paint
# timed
generate_paint("sparkling_brown", "full", 1, f"{work}/paint")
""",
    "paint_ingest full: 68 slices 480×480 (188 MB raw)": """
from otmorph.stages.ingest import ingest_paint
# timed
ingest_paint(PAINT_FULL, f"{work}/p.npz", f"{work}/p.json")
""",
}

# Segmentation and matching against points per scan: the last two scans of a synthetic
# "large" sequence (about 301k and 326k points) subsampled to N points each, no labels,
# workflow defaults. Peak RSS includes generating the plant.
_STRUCTURE = """
import numpy as np
from otmorph.plants.match import match_segments
from otmorph.plants.segment import segment_thin_structures
from otmorph.synthetic.plants import PlantModel, synthetic_scan
model = PlantModel([0.0, 0.9, 1.0], preset="large", seed=1)
rng = np.random.default_rng(0)
clouds = [synthetic_scan(model, index, labels="none").points for index in (1, 2)]
clouds = [cloud[np.sort(rng.choice(len(cloud), min(COUNT, len(cloud)), replace=False))]
          for cloud in clouds]
# timed
segmentations = [segment_thin_structures(cloud, voxel_fraction=0.02, min_segment_fraction=0.01)
                 for cloud in clouds]
match_segments(clouds[0], segmentations[0], clouds[1], segmentations[1], merge=True,
               rescue_factor=2.0)
"""
for _count in (5000, 50000, 260000):
    CASES[f"segment 2 scans + match, {_count:,} points each (synthetic large)"] = (
        f"COUNT = {_count}\n" + _STRUCTURE
    )

_EXACT = """
import numpy as np
import ot
from otmorph.transport import solve_exact
rng = np.random.default_rng(0)
weights = np.full(SIZE, 1.0 / SIZE)
cost = ot.dist(rng.normal(size=(SIZE, 3)), rng.normal(size=(SIZE, 3)))
# timed
solve_exact(weights, weights, cost, solver=SOLVER)
"""
for _size in (50, 200):
    for _solver in ("network_simplex", "cbc"):
        CASES[f"solve_exact {_size}×{_size}, {_solver}"] = (
            f"SIZE = {_size}\nSOLVER = {_solver!r}\n" + _EXACT
        )

CASES["sparse_sinkhorn 10k helix vs resampling, k = 15, tol 1e-3"] = """
import numpy as np
from otmorph.transport import sparse_sinkhorn
rng = np.random.default_rng(0)
t = np.linspace(0, 20, 10000)
helix = np.column_stack([np.cos(t), np.sin(t), t / 5])
x = helix + rng.normal(0, 0.05, (10000, 3))
y = helix[rng.permutation(10000)] + rng.normal(0, 0.05, (10000, 3))
# timed
sparse_sinkhorn(x, y)
"""

TOMATO_CASES: dict[str, str] = {
    "ingest_scan tomato 03-10.ply (261k points), otmorph PLY reader": """
from otmorph.io.scans import load_scan
# timed
load_scan(TOMATO / "03-10.ply")
""",
    "  same file, open3d.io.read_point_cloud (reference)": """
import numpy as np
import open3d as o3d
# timed
np.asarray(o3d.io.read_point_cloud(str(TOMATO / "03-10.ply")).points)
""",
    "ingest_scan tomato 03-06.xyz (50k points, text)": """
from otmorph.io.scans import load_scan
# timed
load_scan(TOMATO / "03-06.xyz")
""",
}

_RUNNER = """
import json, resource, sys, time
from pathlib import Path
work, TOMATO, PAINT_FULL = sys.argv[1], Path(sys.argv[2]), sys.argv[3]
setup, timed = sys.stdin.read().split("# timed\\n")
exec(compile(setup, "setup", "exec"))
started = time.perf_counter()
exec(compile(timed, "case", "exec"))
elapsed = time.perf_counter() - started
peak_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps({"seconds": elapsed, "peak_mib": peak_mib}))
"""


def run_case(code: str, paint_full: str) -> dict[str, float]:
    with tempfile.TemporaryDirectory() as work:
        result = subprocess.run(
            [sys.executable, "-c", _RUNNER, work, str(TOMATO), paint_full],
            input=code,
            capture_output=True,
            text=True,
            check=True,
        )
    return json.loads(result.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=3)
    arguments = parser.parse_args()
    cases = dict(CASES)
    if TOMATO.is_dir():
        cases.update(TOMATO_CASES)
    with tempfile.TemporaryDirectory() as paint_folder:
        # generated in a child process: a child inherits the parent's peak RSS
        paint_full = f"{paint_folder}/full"
        subprocess.run(
            [
                sys.executable,
                "-m",
                "otmorph.cli",
                "synthetic-paint",
                "--model",
                "sparkling_brown",
                "--preset",
                "full",
                "--seed",
                "1",
                "--output",
                paint_full,
            ],
            capture_output=True,
            check=True,
        )
        rows = []
        for name, code in cases.items():
            runs = [run_case(code, paint_full) for _ in range(arguments.repeats)]
            seconds = statistics.median(run["seconds"] for run in runs)
            peak = statistics.median(run["peak_mib"] for run in runs)
            rows.append((name, seconds, peak))
            print(f"{name}: {seconds:.3f} s, {peak:.0f} MiB", file=sys.stderr)
    by_name = {name: seconds for name, seconds, _ in rows}
    lines = [
        f"# otmorph benchmarks (median of {arguments.repeats} runs, one process each)",
        "",
        "| case | median wall time (s) | median peak RSS (MiB) |",
        "|---|---:|---:|",
    ]
    lines += [f"| {name} | {seconds:.3f} | {peak:.0f} |" for name, seconds, peak in rows]
    lines.append("")
    for size in (50, 200):
        simplex = by_name[f"solve_exact {size}×{size}, network_simplex"]
        cbc = by_name[f"solve_exact {size}×{size}, cbc"]
        lines.append(f"Ratio CBC / network simplex at {size}×{size}: {cbc / simplex:.0f}.")
    ours = "ingest_scan tomato 03-10.ply (261k points), otmorph PLY reader"
    reference = "  same file, open3d.io.read_point_cloud (reference)"
    if ours in by_name:
        lines += [
            "",
            f"Ratio otmorph PLY reader / open3d on the same file: "
            f"{by_name[ours] / by_name[reference]:.2f} (imports not timed).",
        ]
    OUTPUT.mkdir(parents=True, exist_ok=True)
    (OUTPUT / "results.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
