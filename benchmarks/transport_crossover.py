"""Where the network simplex stops being the faster solver: the measurement behind ``auto_points``.

Usage: ``.venv/bin/python benchmarks/transport_crossover.py [--fractions 0.25 0.5 0.75 1]
[--segment-limit 40000]``.

Two measurements, both solvers at their defaults (the network simplex on the
guided kNN support with ``max_gap`` 2 %, so it prices its support and solves
again; ``priced_sinkhorn`` certified to 2 %), one thread each, in this
process, one after the other:

* subsamples: two problems, each solved at random subsamples of the given
  fractions: the synthetic ``large`` pair's largest segment problem (its
  stem, Gaussian pre-alignment applied as the transport stage does) and
  tomato4d days 1 → 3 as whole clouds (where ``../shared/data/tomato4d`` is
  present);
* segment problems: every matched problem of up to ``--segment-limit``
  points (both sides) of the synthetic ``large`` pair (the workflow's
  correspondence) and of tomato4d's five scan pairs (read from
  ``benchmarks/evaluate_tomato.py``'s run in ``benchmarks/output/tomato4d``,
  where present), smallest first.

Writes ``benchmarks/output/transport_crossover.md``: points, seconds and
certified gap of both, and their ratio.
"""

from __future__ import annotations

import argparse
import functools
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
TOMATO = ROOT.parent / "shared" / "data" / "tomato4d"
OUTPUT = ROOT / "benchmarks" / "output" / "transport_crossover.md"


@functools.cache
def _large_pair():
    """The synthetic ``large`` pair's two clouds and their segmentations, made once a run."""
    from otmorph.plants.segment import segment_thin_structures
    from otmorph.synthetic.plants import PlantModel, synthetic_scan

    model = PlantModel([0.0, 1.0], preset="large", seed=1)
    clouds = [synthetic_scan(model, index, labels="none").points for index in (0, 1)]
    segmentations = [
        segment_thin_structures(cloud, voxel_fraction=0.02, min_segment_fraction=0.01)
        for cloud in clouds
    ]
    return clouds, segmentations


def large_pair_stem() -> tuple[np.ndarray, np.ndarray]:
    """The largest matched problem of the synthetic ``large`` pair (the walk), pre-aligned."""
    from otmorph.plants.match import match_segments
    from otmorph.plants.segment_transport import gaussian_prealignment

    clouds, segmentations = _large_pair()
    matches = match_segments(
        clouds[0], segmentations[0], clouds[1], segmentations[1], merge=True, rescue_factor=2.0
    )
    sides = [
        (segmentations[0].group_members(m.source), segmentations[1].group_members(m.target))
        for m in matches
        if m.kind == "matched"
    ]
    source, target = max(sides, key=lambda side: len(side[0]) + len(side[1]))
    x, y = clouds[0][source], clouds[1][target]
    return gaussian_prealignment(x, y), y


def tomato_days_one_and_three() -> tuple[np.ndarray, np.ndarray] | None:
    from otmorph.io.scans import load_scan

    if not TOMATO.is_dir():
        return None
    return tuple(
        load_scan(TOMATO / name).points.astype(np.float64) for name in ("03-06.xyz", "03-08.ply")
    )


def large_pair_problems() -> list[tuple[np.ndarray, np.ndarray]]:
    """Every matched problem of the synthetic ``large`` pair (``correspond``), pre-aligned."""
    from otmorph.plants.correspondence import correspond
    from otmorph.plants.segment_transport import gaussian_prealignment

    clouds, segmentations = _large_pair()
    found = []
    for match in correspond(clouds[0], segmentations[0], clouds[1], segmentations[1]).matches:
        if match.kind == "matched":
            x = clouds[0][segmentations[0].group_members(match.source)]
            y = clouds[1][segmentations[1].group_members(match.target)]
            found.append((gaussian_prealignment(x, y), y))
    return found


def segment_problems(limit: float, smallest: int = 0) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """(case, x, y) of every matched problem of ``smallest`` to ``limit`` points, smallest first."""
    from transport_solvers import RESULTS, problems

    found = [("large pair", x, y) for x, y in large_pair_problems()]
    for pair in ("000_001", "001_002", "002_003", "000_002", "001_003"):
        if (RESULTS / f"match/{pair}.json").exists():
            found += [(f"tomato4d {pair}", x, y) for x, y in problems(pair)]
    found = [case for case in found if smallest <= len(case[1]) + len(case[2]) <= limit]
    return sorted(found, key=lambda case: (len(case[1]) + len(case[2]), case[0]))


def _compared(name, label, x, y) -> str:
    """One table row: both solvers on (x, y), one thread each."""
    from otmorph.transport import priced_sinkhorn, sparse_network_simplex

    started = time.perf_counter()
    exact = sparse_network_simplex(x, y)
    exact_s = time.perf_counter() - started
    started = time.perf_counter()
    priced = priced_sinkhorn(x, y, threads=1)
    priced_s = time.perf_counter() - started
    return (
        f"| {name} | {label} | {len(x) + len(y):,} | "
        f"{exact_s:.1f} ({exact.diagnostics['optimality_gap']:.1%}) | "
        f"{priced_s:.1f} ({priced.diagnostics['optimality_gap']:.1%}) | "
        f"{exact_s / priced_s:.2f} |"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fractions", nargs="+", type=float, default=[0.25, 0.5, 0.75, 1.0])
    parser.add_argument("--segment-limit", type=int, default=40_000)
    arguments = parser.parse_args()
    cases = {"large pair, stem problem": large_pair_stem()}
    tomato = tomato_days_one_and_three()
    if tomato is not None:
        cases["tomato4d days 1 → 3, whole clouds"] = tomato
    rng = np.random.default_rng(0)
    lines = [
        "| problem | fraction | points | network simplex s (gap) | priced_sinkhorn s (gap) | "
        "network simplex / priced |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for name, (x, y) in cases.items():
        for fraction in arguments.fractions:
            xs = x[np.sort(rng.permutation(len(x))[: int(fraction * len(x))])]
            ys = y[np.sort(rng.permutation(len(y))[: int(fraction * len(y))])]
            line = _compared(name, f"{fraction:g}", xs, ys)
            print(line, flush=True)
            lines.append(line)
    lines += [
        "",
        "| segment problem | sizes | points | network simplex s (gap) | priced_sinkhorn s (gap) | "
        "network simplex / priced |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for name, x, y in segment_problems(arguments.segment_limit):
        line = _compared(name, f"{len(x):,} × {len(y):,}", x, y)
        print(line, flush=True)
        lines.append(line)
    OUTPUT.parent.mkdir(parents=True, exist_ok=True)
    OUTPUT.write_text("\n".join(lines) + "\n", encoding="utf-8")
    print(f"wrote {OUTPUT.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
