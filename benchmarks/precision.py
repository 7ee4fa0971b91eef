"""Where a plant stands must not change its animation: near the origin, at UTM, at 2 mm.

Usage: ``.venv/bin/python benchmarks/precision.py [work folder]``. The plant
of ``tests/workflow/test_georeferenced.py`` (three scans of an organ plant
with exact truth), placed near the origin, at UTM-like coordinates and shrunk
to 2 mm, written as double-precision PLY and run through the workflow as a
user would (``align: none``). For every frame between the scans the USD's
world-space points (its translate applied to its points, as a DCC tool places
them) are compared with the generator's exact surface at that time: mean
nearest-neighbour distance animation → truth / truth → animation, in units of
the plant's size. Writes ``<work folder>/precision.md`` (default
``benchmarks/output/precision``).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import yaml
from scipy.spatial import cKDTree

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from otmorph.io.usd import read_world_points  # noqa: E402
from otmorph.synthetic.organs import organ_truth  # noqa: E402
from tests.workflow.test_georeferenced import (  # noqa: E402
    DENSITY,
    FRAMES_PER_TIME_UNIT,
    PLACEMENTS,
    SIZE,
    TIMES,
    organs,
    write_placed_sequences,
)

LABELS = {
    "local": "near the origin",
    "utm": "UTM (x ≈ 512,300 m, y ≈ 5,412,300 m)",
    "millimetre": "2 mm plant",
}


def main(work: Path) -> None:
    work.mkdir(parents=True, exist_ok=True)
    plants, _, scale = write_placed_sequences(work)
    (work / "precision.yaml").write_text(yaml.safe_dump({"plants": plants}))
    targets = [f"results/plants/{name}/animation.usdc" for name in PLACEMENTS]
    # targets first: after --configfile or --quiet, Snakemake reads them as those options' values
    command = [sys.executable, "-m", "snakemake", *targets, "--snakefile", str(ROOT / "Snakefile")]
    command += ["--cores", "2", "--configfile", "precision.yaml", "--quiet"]
    subprocess.run(command, cwd=work, check=True)
    plant = organs()
    last = int(TIMES[-1] * FRAMES_PER_TIME_UNIT)
    codes = [code for code in range(1, last) if code % FRAMES_PER_TIME_UNIT]  # between scans
    rows = ["| placement | animation → truth | truth → animation | worst frame (either) |"]
    rows.append("|---|---|---|---|")
    for name, (shrink, offset) in PLACEMENTS.items():
        size = SIZE * shrink
        forward, backward = [], []
        for code in codes:
            time = code / FRAMES_PER_TIME_UNIT
            truth = organ_truth(plant, time / 2, DENSITY) * scale * shrink + offset
            shown = read_world_points(work / f"results/plants/{name}/animation.usdc", code)
            forward.append(cKDTree(truth).query(shown)[0].mean() / size)
            backward.append(cKDTree(shown).query(truth)[0].mean() / size)
        worst = max(*forward, *backward)
        rows.append(
            f"| {LABELS[name]} | {np.mean(forward):.5f} | {np.mean(backward):.5f} | {worst:.5f} |"
        )
    table = "\n".join(rows) + "\n"
    (work / "precision.md").write_text(
        "Mean nearest-neighbour distance of the USD's world-space points to the exact "
        "surface, frames between scans, in units of the plant's size.\n\n" + table
    )
    print(table)


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "benchmarks" / "output" / "precision")
