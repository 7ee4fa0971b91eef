"""The crossing price's best group shifts: sampled (the workflow's) against the exact transport.

Usage: ``.venv/bin/python benchmarks/group_shifts.py`` after
``benchmarks/evaluate_tomato.py`` (it reads that run's segments and matches in
``benchmarks/output/tomato4d``).

For every tomato4d scan pair whose crossable groups a crossing pays between,
the groups are solved alone at the defaults (as ``ot_solve`` does), and the
best shifts of their potentials are found twice: on an even stride of at
most ``SHIFT_SAMPLE`` points of P (:func:`_best_group_shifts`, what the
workflow does) and by the exact points-to-groups transport over all of P
(POT's network simplex on |P| × G, what it did until stop 45). The table
gives the seconds of each and the value of the joint dual each gives (the
groups' potentials shifted; the larger, the tighter the bound).

Writes ``benchmarks/output/group_shifts.md``.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RUN = ROOT / "benchmarks" / "output" / "tomato4d" / "results" / "plants" / "tomato"
OUTPUT = ROOT / "benchmarks" / "output" / "group_shifts.md"
PAIRS = ("000_001", "001_002", "002_003", "000_002", "001_003")


def main() -> None:
    from otmorph.io.artifacts import read_npz
    from otmorph.plants import segment_transport
    from otmorph.stages.transport import crossing_price, match_problems
    from otmorph.transport import ThreadShare, solve_exact

    if not (RUN / "match").is_dir():
        raise SystemExit(f"{RUN / 'match'}: not found; run benchmarks/evaluate_tomato.py first")
    lines = [
        "| scans | points of P × groups | sampled s | exact s | sampled value | exact value |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    settings = segment_transport.TransportSettings()
    sampled_shifts = segment_transport._best_group_shifts
    for pair in PAIRS:
        first, second = pair.split("_")
        segment_p = read_npz(RUN / "segment" / f"scan_{first}.npz")
        segment_q = read_npz(RUN / "segment" / f"scan_{second}.npz")
        summary = json.loads((RUN / "match" / f"{pair}.json").read_text(encoding="utf-8"))
        problems = match_problems(
            segment_p, segment_q, summary, read_npz(RUN / "match" / f"{pair}.npz"), "fade"
        )
        joint = [number for number, problem in enumerate(problems) if problem.crossable]
        if len(joint) < 2:
            continue
        points_p, points_q = segment_p["points"], segment_q["points"]
        share = ThreadShare(2)
        alone = [
            segment_transport._solve_one(points_p, points_q, problems[n], settings, n, share, False)
            for n in joint
        ]
        found = []

        def both(costs, masses, group_mass, found=found):
            started = time.perf_counter()
            shifts = sampled_shifts(costs, masses, group_mass)
            middle = time.perf_counter()
            _, on_groups = solve_exact(masses, group_mass, costs).potentials
            found.append((costs.shape, middle - started, time.perf_counter() - middle))
            for value in (shifts, -on_groups):
                dual = np.sum(masses * np.min(costs + value, axis=1)) - np.sum(group_mass * value)
                found.append(float(dual))
            return shifts

        sources = [np.asarray(problems[n].source_points) for n in joint]
        targets = [np.asarray(problems[n].target_points) for n in joint]
        sizes_p = np.array([len(source) for source in sources])
        sizes_q = np.array([len(target) for target in targets])
        group_mass = 0.5 * (sizes_p / sizes_p.sum() + sizes_q / sizes_q.sum())
        segment_transport._best_group_shifts = both
        try:
            segment_transport._group_duals(
                [points_p[source] for source in sources],
                [points_q[target] for target in targets],
                [solved[2] for solved in alone],
                group_mass,
                crossing_price(summary, settings),
            )
        finally:
            segment_transport._best_group_shifts = sampled_shifts
        if not found:
            lines.append(f"| {pair} | no crossing pays | | | | |")
            continue
        (shape, sampled_s, exact_s), sampled, exact = found
        lines.append(
            f"| {pair} | {shape[0]:,} × {shape[1]} | {sampled_s:.2f} | {exact_s:.2f} | "
            f"{sampled:.6f} | {exact:.6f} |"
        )
        print(lines[-1], flush=True)
    OUTPUT.parent.mkdir(parents=True, exist_ok=True)
    OUTPUT.write_text("\n".join(lines) + "\n", encoding="utf-8")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
