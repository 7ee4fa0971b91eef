"""Where a plant stands must not change its animation: near the origin, at UTM, at 2 mm.

Usage: ``.venv/bin/python benchmarks/precision.py [work folder]``. One organ
plant (three scans of exact truth) is placed three ways, written as binary
double-precision PLY and run through the workflow as a user would (``align:
none``). For every frame between the scans the USD's world-space points
(its translate applied to its points, as a DCC tool places them) are compared
with the generator's exact surface at that time: mean nearest-neighbour
distance animation → truth / truth → animation, in units of the plant's size.
Writes ``<work folder>/precision.md`` (default ``benchmarks/output/precision``).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import yaml
from scipy.spatial import cKDTree

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from otmorph.io.ply import write_ply  # noqa: E402
from otmorph.synthetic.organs import Organ, organ_scan, organ_truth  # noqa: E402

SIZE = 0.6  # metres
PLACEMENTS = {
    "near the origin": ("local", 1.0, np.zeros(3)),
    "UTM (512,345 m, 5,412,345 m)": ("utm", 1.0, np.array([512345.0, 5412345.0, 210.0])),
    "2 mm plant": ("millimetre", 2e-3 / SIZE, np.array([0.1, 0.2, 0.0])),
}
TIMES = (0.0, 1.0, 2.0)
FRAMES_PER_TIME_UNIT = 4
DENSITY, NOISE = 25.0, 0.02


def organs() -> list[Organ]:
    """A stem with three wide leaves that lengthen, rise and turn."""
    plant = [Organ("stem", "stem", length=(4.0, 6.0), width=0.3, elevation=(1.57, 1.57))]
    for index, azimuth in enumerate((0.3, 2.4, 4.5)):
        plant.append(
            Organ(
                f"leaf{index}",
                "leaf",
                parent="stem",
                attach=0.4 + 0.25 * index,
                length=(2.0, 3.0),
                width=0.6,
                elevation=(0.2, 0.5),
                azimuth=(azimuth, azimuth + 0.3),
            )
        )
    return plant


def world_points(path: Path, code: float) -> np.ndarray:
    """The points prim's points at ``code`` under its local-to-world matrix (pxr, double)."""
    from pxr import Usd, UsdGeom

    stage = Usd.Stage.Open(str(path))
    points = UsdGeom.Points(stage.GetPrimAtPath("/Plant/Points"))
    time = Usd.TimeCode(code)
    matrix = np.array(points.ComputeLocalToWorldTransform(time), dtype=np.float64)
    local = np.asarray(points.GetPointsAttr().Get(time), dtype=np.float64)
    return local @ matrix[:3, :3] + matrix[3, :3]


def main(work: Path) -> None:
    work.mkdir(parents=True, exist_ok=True)
    plant = organs()
    scans = [organ_scan(plant, t / 2, DENSITY, NOISE, seed=i)[0] for i, t in enumerate(TIMES)]
    scale = SIZE / np.linalg.norm(np.ptp(np.concatenate(scans), axis=0))
    config = {}
    for name, shrink, offset in PLACEMENTS.values():
        (work / name).mkdir(exist_ok=True)
        entries = []
        for index, points in enumerate(scans):
            placed = points * scale * shrink + offset
            path = f"{name}/scan_{index}.ply"
            write_ply(work / path, {axis: placed[:, i] for i, axis in enumerate("xyz")})
            entries.append({"path": path, "time": TIMES[index]})
        config[name] = {
            "align": "none",
            "frames_per_time_unit": FRAMES_PER_TIME_UNIT,
            "scans": entries,
        }
    (work / "precision.yaml").write_text(yaml.safe_dump({"plants": config}))
    targets = [f"results/plants/{name}/animation.usdc" for name, _, _ in PLACEMENTS.values()]
    command = [sys.executable, "-m", "snakemake", "--snakefile", str(ROOT / "Snakefile")]
    command += ["--cores", "2", "--quiet", *targets, "--configfile", "precision.yaml"]
    subprocess.run(command, cwd=work, check=True)
    rows = ["| placement | animation → truth | truth → animation | worst frame (both) |"]
    rows.append("|---|---|---|---|")
    for label, (name, shrink, offset) in PLACEMENTS.items():
        forward, backward = [], []
        # frames strictly between scans: time = code / frames per time unit
        codes = [
            c for c in range(1, int(TIMES[-1] * FRAMES_PER_TIME_UNIT)) if c % FRAMES_PER_TIME_UNIT
        ]
        for code in codes:
            time = code / FRAMES_PER_TIME_UNIT
            truth = organ_truth(plant, time / 2, DENSITY) * scale * shrink + offset
            shown = world_points(work / f"results/plants/{name}/animation.usdc", code)
            size = SIZE * shrink
            forward.append(cKDTree(truth).query(shown)[0].mean() / size)
            backward.append(cKDTree(shown).query(truth)[0].mean() / size)
        worst = max(max(forward), max(backward))
        rows.append(f"| {label} | {np.mean(forward):.5f} | {np.mean(backward):.5f} | {worst:.5f} |")
    table = "\n".join(rows) + "\n"
    (work / "precision.md").write_text(
        "Mean nearest-neighbour distance of the USD's world-space points to the exact "
        "surface, frames between scans, in units of the plant's size.\n\n" + table
    )
    print(table)


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "benchmarks" / "output" / "precision")
