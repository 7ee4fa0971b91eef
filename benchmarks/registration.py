"""Registration of scans from independent sessions: a suite of plants under random rigid motions.

Usage::

    .venv/bin/python benchmarks/registration.py [--motions 4] [--only NAME] [--skip-tomato]

Each case is a pair of consecutive scans of one growing plant whose true
relative pose is known (the generator's frame; tomato4d's scans share one
frame). The later scan is moved by the identity (scans in one frame) and by
``--motions`` random rigid motions (uniform rotations, shifts of about two
plant sizes, seeded), and :func:`otmorph.plants.align.align_pair` registers it
onto the earlier one with the workflow's defaults. Each alignment is:

* ``right``: accepted, within 10° and 5 % of the diagonal (mean displacement
  of the points) of the truth;
* ``wrong``: accepted but farther off: the silent failure the acceptance
  figures and the upright test are there to prevent;
* ``stopped``: rejected (the align job stops with the figures, or warns with
  ``on_failure: warn``).

Cases: the ci preset (four seeds, scans 1 → 2 and 2 → 3), the organ plants of
:mod:`benchmarks.correspondence` (rosette, drooping, touching, parts; organ
times 0 → 0.5 and 0.5 → 1), each organ plant again with a pot and its soil in
both scans, tomato4d's day pairs (subsampled to 40,000 points) where
``../shared/data/tomato4d`` is present. tomato4d's scans share one frame:
its README says so, the base anchors of consecutive days lie 2.0–3.0 mm
apart across the vertical as given, and the skeleton graphs its source
repository (PRBonn/4d_plant_registration) publishes beside the same scans,
in their coordinates, put the stem's foot of days 1 and 3 2.3 mm apart and
the tip of the cotyledon both days show 2.8 mm apart across the vertical.
They overlap only 0.33–0.50 there (the cotyledons swing, new leaves
unfold), so the true pose is the given frame, as for the synthetic cases.
And, last, a plant of this suite's own whose three top leaves nod and swing
about the stem while a fourth unfolds (organ times 0 → 0.5 and 0.5 → 1,
with and without a pot): organs swinging in one set-up, as tomato4d's, with
a known truth. Beside each case, at the true pose, the overlap that
:func:`align_pair` scores
(mean of the shares of either scan within 5 % of the diagonal of the other;
it accepts from 0.5) and the upright test's margin (profile distance
reversed − as aligned; positive: judged upright).

Writes ``benchmarks/output/registration.md`` (the table) and ``.json``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.correspondence import _drooping, _parts, _rosette, _touching  # noqa: E402
from otmorph.io.scans import load_scan  # noqa: E402
from otmorph.plants.align import align_pair, apply_transform  # noqa: E402
from otmorph.plants.rotation_search import near_share  # noqa: E402
from otmorph.synthetic.organs import Organ, organ_scan  # noqa: E402
from otmorph.synthetic.plants import PlantModel, synthetic_scan  # noqa: E402

OUTPUT = ROOT / "benchmarks" / "output"
TOMATO_POINTS = 40_000
MAX_DISTANCE_FRACTION = 0.05  # align_pair's default
RIGHT_DEGREES = 10.0
RIGHT_DIAGONALS = 0.05


def with_pot(points: np.ndarray, rng, share=0.3, radius=0.25, depth=0.15) -> np.ndarray:
    """``points`` standing in a pot: a cylinder wall below the base and a soil disc at its top."""
    height = float(np.ptp(points[:, 2]))
    lowest = points[np.argsort(points[:, 2])[: max(5, len(points) // 100)]].mean(axis=0)
    count = int(share * len(points))
    wall, soil = count // 2, count - count // 2
    angle = rng.uniform(0, 2 * np.pi, wall)
    wall_points = np.column_stack(
        [
            radius * height * np.cos(angle),
            radius * height * np.sin(angle),
            rng.uniform(-depth * height, 0, wall),
        ]
    )
    radial = radius * height * np.sqrt(rng.uniform(0, 1, soil))
    angle = rng.uniform(0, 2 * np.pi, soil)
    soil_points = np.column_stack(
        [radial * np.cos(angle), radial * np.sin(angle), rng.normal(0, 0.002 * height, soil)]
    )
    return np.vstack([points, np.vstack([wall_points, soil_points]) + lowest])


def cases(skip_tomato: bool) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """(name, earlier, later) pairs in their true relative pose."""
    pairs = []
    for seed in (1, 2, 3, 4):
        model = PlantModel([0.0, 2.0, 3.0, 5.0], preset="ci", seed=seed)
        scans = [synthetic_scan(model, index, labels="none").points for index in range(4)]
        for first in (1, 2):
            name = f"ci seed {seed}, scans {first} → {first + 1}"
            pairs.append((name, *scans[first : first + 2]))
    rng = np.random.default_rng(0)
    for name, organs in (
        ("rosette", _rosette(5)),
        ("drooping", _drooping(6)),
        ("touching", _touching(7)),
        ("parts", _parts(8)),
    ):
        pairs += organ_pairs(name, organs, rng)
    directory = ROOT.parent / "shared" / "data" / "tomato4d"
    if not skip_tomato and directory.is_dir():
        files = {0: "03-05.xyz", 1: "03-06.xyz", 3: "03-08.ply", 5: "03-10.ply"}
        days = {}
        for day, name in files.items():
            points = load_scan(directory / name).points
            if len(points) > TOMATO_POINTS:
                keep = np.sort(rng.choice(len(points), TOMATO_POINTS, replace=False))
                points = points[keep]
            days[day] = points
        for first, second in ((0, 1), (1, 3), (3, 5)):
            pairs.append((f"tomato4d days {first} → {second}", days[first], days[second]))
    # last, so that the cases above keep their seeds: one set-up, leaves that nod and swing
    pairs += organ_pairs("nodding", _nodding(9), rng)
    return pairs


def organ_pairs(name: str, organs: list[Organ], rng) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """Organ times 0 → 0.5 and 0.5 → 1, bare and in a pot (its soil drawn from ``rng``)."""
    pairs = []
    for pot in (False, True):
        for first, second in ((0.0, 0.5), (0.5, 1.0)):
            earlier = organ_scan(organs, first, 60, 0.02, seed=1)[0]
            later = organ_scan(organs, second, 60, 0.02, seed=2)[0]
            if pot:
                earlier, later = with_pot(earlier, rng), with_pot(later, rng)
            label = f"{name}{' in a pot' if pot else ''}, t {first} → {second}"
            pairs.append((label, earlier, later))
    return pairs


def _nodding(seed: int) -> list[Organ]:
    """A young plant whose three top leaves nod (sleep movement) and swing about the stem."""
    rng = np.random.default_rng([seed, 31])
    organs = [Organ("stem", "stem", length=(2.5, 3.0), width=0.25, elevation=(1.5, 1.5))]
    for index in range(3):
        azimuth = 2.1 * index + rng.normal(0, 0.2)
        swing = rng.uniform(0.8, 1.3) * rng.choice([-1, 1])
        organs.append(
            Organ(
                f"leaf{index}",
                "leaf",
                parent="stem",
                attach=0.9 + 0.05 * index,
                length=(rng.uniform(4.5, 5.0), rng.uniform(5.5, 6.0)),
                width=0.3,
                elevation=(rng.uniform(0.3, 0.5), rng.uniform(-0.4, -0.1)),
                azimuth=(azimuth, azimuth + swing),
            )
        )
    organs.append(
        Organ("new", "leaf", parent="stem", length=(0.0, 2.0), elevation=(1.0, 1.0), birth=0.3)
    )
    return organs


def motions(count: int, size: float, seed: int) -> list[np.ndarray]:
    """The identity, then ``count`` random rigid motions (4, 4), shifts of about 2 × ``size``."""
    rng = np.random.default_rng(seed)
    result = [np.eye(4)]
    for rotation in Rotation.random(count, random_state=rng).as_matrix():
        transform = np.eye(4)
        transform[:3, :3] = rotation
        transform[:3, 3] = rng.normal(0, 2 * size / np.sqrt(3), 3)
        result.append(transform)
    return result


def run(motion_count: int, only: str | None, skip_tomato: bool) -> list[dict]:
    rows = []
    try:  # absent before the upright test existed (to run this on older commits)
        from otmorph.plants.height_profile import upright_test
    except ImportError:
        upright_test = None

    for case_index, (name, earlier, later) in enumerate(cases(skip_tomato)):
        if only and only not in name:
            continue
        diagonal = float(np.linalg.norm(np.ptp(earlier, axis=0)))
        tree_earlier, tree_later = cKDTree(earlier), cKDTree(later)
        reach = MAX_DISTANCE_FRACTION * diagonal  # align_pair's correspondence distance
        true_overlap = 0.5 * (
            near_share(later, tree_earlier, reach) + near_share(earlier, tree_later, reach)
        )
        margin = None
        if upright_test is not None:
            test = upright_test(later, earlier, np.array([0.0, 0.0, 1.0]))
            margin = test.reversed - test.as_aligned
        counts = {"right": 0, "wrong": 0, "stopped": 0}
        errors, times = [], []
        for motion in motions(motion_count, diagonal, seed=case_index):
            moved = apply_transform(later, motion)
            started = time.perf_counter()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                result = align_pair(moved, earlier)
            times.append(time.perf_counter() - started)
            recovered = result.transform @ motion  # the truth: the identity
            cosine = (np.trace(recovered[:3, :3]) - 1) / 2
            angle = float(np.degrees(np.arccos(np.clip(cosine, -1, 1))))
            shift = float(np.linalg.norm(apply_transform(later, recovered) - later, axis=1).mean())
            if not result.accepted:
                outcome = "stopped"
            elif angle <= RIGHT_DEGREES and shift <= RIGHT_DIAGONALS * diagonal:
                outcome = "right"
            else:
                outcome = "wrong"
            counts[outcome] += 1
            errors.append({"outcome": outcome, "angle_deg": angle, "shift": shift / diagonal})
        row = {
            "case": name,
            "points": [len(earlier), len(later)],
            **counts,
            "upright_margin": margin,
            "true_pose_overlap": true_overlap,
            "median_seconds": float(np.median(times)),
            "alignments": errors,
        }
        rows.append(row)
        print(
            f"{name}: right {counts['right']}, wrong {counts['wrong']}, stopped "
            f"{counts['stopped']} ({row['median_seconds']:.1f} s each)",
            flush=True,
        )
    return rows


def table(rows: list[dict]) -> str:
    lines = [
        "| case | points | right | wrong | stopped | overlap at the true pose | upright margin "
        "there | s each |",
        "|---|---|---:|---:|---:|---:|---:|---:|",
    ]
    for row in rows:
        margin = "—" if row["upright_margin"] is None else f"{row['upright_margin']:+.3f}"
        lines.append(
            f"| {row['case']} | {row['points'][0]:,} → {row['points'][1]:,} | {row['right']} | "
            f"{row['wrong']} | {row['stopped']} | {row['true_pose_overlap']:.2f} | {margin} | "
            f"{row['median_seconds']:.1f} |"
        )
    totals = {key: sum(row[key] for row in rows) for key in ("right", "wrong", "stopped")}
    lines.append(
        f"| **all {len(rows)} cases** | | **{totals['right']}** | **{totals['wrong']}** | "
        f"**{totals['stopped']}** | | | |"
    )
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--motions", type=int, default=4, help="random motions per case")
    parser.add_argument("--only", help="run the cases whose name contains this")
    parser.add_argument("--skip-tomato", action="store_true")
    parser.add_argument("--output", default=str(OUTPUT / "registration"), help="path stem")
    arguments = parser.parse_args()
    rows = run(arguments.motions, arguments.only, arguments.skip_tomato)
    text = table(rows)
    stem = Path(arguments.output)
    stem.parent.mkdir(parents=True, exist_ok=True)
    stem.with_suffix(".md").write_text(text)
    stem.with_suffix(".json").write_text(json.dumps(rows, indent=1) + "\n")
    print(text)


if __name__ == "__main__":
    main()
