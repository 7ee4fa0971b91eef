"""How often ``skeleton: auto`` picks the skeleton whose animation is nearer the truth.

Usage::

    .venv/bin/python benchmarks/skeleton_choice.py [--seeds 3 11 12 13 14 15 16]

For each seed, a branching plant of the ci generator is scanned at days
0, 1, 2 and 3; :func:`otmorph.plants.skeleton_choice.choose_skeleton` picks a
skeleton for the sequence. Every successive pair is then reconstructed at its
midpoint on both skeletons (the workflow's matching and transport) and
compared with the generator's noise-free plant there (a ``PlantModel`` at
half days; its geometry depends on the time alone). Mean nearest-neighbour
distance reconstruction → truth / truth → reconstruction in units of the
pair's bounding box, averaged over the three pairs, beside one global exact
transport (POT ``ot.emd``, 6,000-point subsamples). Seed 3 is the default
run's seedling. Writes ``benchmarks/output/skeleton_choice.md``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from otmorph.config import validate_config  # noqa: E402
from otmorph.plants.correspondence import correspond  # noqa: E402
from otmorph.plants.evaluate import global_exact_pairs, nearest_distances  # noqa: E402
from otmorph.plants.interpolate import interpolate  # noqa: E402
from otmorph.plants.skeleton_choice import choose_skeleton  # noqa: E402
from otmorph.synthetic.plants import PlantModel, synthetic_scan  # noqa: E402
from tests.plants.organ_cases import reconstruction  # noqa: E402

DAYS = [0.0, 1.0, 2.0, 3.0]
GLOBAL_POINTS = 6000


def _segment_settings() -> dict:
    config = validate_config(
        {"plants": {"p": {"scans": [{"path": "a.ply", "time": 0}, {"path": "b.ply", "time": 1}]}}}
    )
    return config["plants"]["p"]["segment"]


def run_seed(seed: int) -> dict:
    scans = [
        synthetic_scan(PlantModel(DAYS, preset="ci", seed=seed), i, labels="none").points
        for i in range(len(DAYS))
    ]
    halves = PlantModel(list(np.arange(0.0, 3.01, 0.5)), preset="ci", seed=seed)
    choice = choose_skeleton(scans, "z", _segment_settings())
    errors: dict[str, list] = {}
    for i in range(len(scans) - 1):
        truth = synthetic_scan(halves, 2 * i + 1, labels="none").true_points
        scale = 1.0 / float(np.ptp(np.concatenate([scans[i], scans[i + 1], truth]), axis=0).max())

        def distances(middle, truth=truth, scale=scale):
            return (
                float(nearest_distances(middle, truth).mean() * scale),
                float(nearest_distances(truth, middle).mean() * scale),
            )

        pairs = global_exact_pairs(scans[i], scans[i + 1], GLOBAL_POINTS)
        errors.setdefault("global", []).append(distances(interpolate(pairs, 0.5)))
        for skeleton, segmentations in choice.segmentations.items():
            first, second = segmentations[i], segmentations[i + 1]
            result = correspond(
                scans[i],
                first,
                scans[i + 1],
                second,
                walk_options={"open_junctions": skeleton == "level_sets"},
            )
            middle = reconstruction(scans[i], first, scans[i + 1], second, result.matches, 0.5)
            errors.setdefault(skeleton, []).append(distances(middle))
    means = {name: np.mean(values, axis=0).tolist() for name, values in errors.items()}
    nearer = min(("spanning_tree", "level_sets"), key=lambda name: sum(means[name]))
    return {"seed": seed, "chosen": choice.skeleton, "nearer": nearer, **means}


def table(rows) -> str:
    lines = [
        "| seed | chosen | nearer the truth | spanning tree | level sets | one global OT |",
        "|---:|---|---|---|---|---|",
    ]
    for row in rows:
        cells = [f"{row[name][0]:.4f} / {row[name][1]:.4f}" for name in
                 ("spanning_tree", "level_sets", "global")]  # fmt: skip
        lines.append(f"| {row['seed']} | {row['chosen']} | {row['nearer']} | {' | '.join(cells)} |")
    right = sum(row["chosen"] == row["nearer"] for row in rows)
    lines += ["", f"auto chose the skeleton nearer the truth in {right} of {len(rows)} plants."]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[3, 11, 12, 13, 14, 15, 16])
    arguments = parser.parse_args()
    rows = []
    for seed in arguments.seeds:
        rows.append(run_seed(seed))
        print(rows[-1], flush=True)
    text = table(rows)
    print(text)
    output = ROOT / "benchmarks" / "output"
    output.mkdir(parents=True, exist_ok=True)
    (output / "skeleton_choice.md").write_text(text + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
