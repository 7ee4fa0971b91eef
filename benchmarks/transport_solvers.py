"""Transport solvers side by side on the segment problems of real scans (issue 18's table).

Usage: ``.venv/bin/python benchmarks/transport_solvers.py [--pairs 001_002 002_003]``
after ``benchmarks/evaluate_tomato.py`` (it reads that run's segments and
matches in ``benchmarks/output/tomato4d``). Every matched problem of each scan
pair, Gaussian pre-alignment applied as the transport stage does, is solved by
the network simplex on the guided kNN support (the default, one solve) and by
``priced_sinkhorn`` (certified), and by POT's dense ``ot.emd2`` where its cost
matrix fits in 1 GB. Each solve runs in a fresh process (peak RSS is its own),
2 threads. Writes ``benchmarks/output/transport_solvers.md``: time, peak
memory, cost, certified lower bound and gap per problem, and the sums per pair.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import resource
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "output" / "tomato4d" / "results" / "plants" / "tomato"
OUTPUT = ROOT / "benchmarks" / "output" / "transport_solvers.md"
DENSE_LIMIT = 1.25e8  # entries of a dense cost matrix POT is given (1 GB of float64)
SOLVERS = ("network_simplex", "priced_sinkhorn", "pot_dense")


def problems(pair: str):
    """(x moved by the Gaussian pre-alignment, y) of every matched problem of one pair."""
    from otmorph.io.artifacts import read_npz
    from otmorph.plants.segment_transport import gaussian_prealignment
    from otmorph.stages.transport import match_problems

    source, target = pair.split("_")
    arrays_p = read_npz(RESULTS / f"segment/scan_{source}.npz")
    arrays_q = read_npz(RESULTS / f"segment/scan_{target}.npz")
    summary = json.loads((RESULTS / f"match/{pair}.json").read_text(encoding="utf-8"))
    virtual = read_npz(RESULTS / f"match/{pair}.npz")
    found = []
    for problem in match_problems(arrays_p, arrays_q, summary, virtual, "fall"):
        if problem.decay_target is not None:
            continue
        x = arrays_p["points"][problem.source_points]
        y = arrays_q["points"][problem.target_points]
        found.append((gaussian_prealignment(x, y), y))
    return found


def _solve(solver: str, x: np.ndarray, y: np.ndarray, answer) -> None:
    started = time.perf_counter()
    if solver == "network_simplex":
        from otmorph.transport import sparse_network_simplex

        result = sparse_network_simplex(x, y)
        figures = {"cost": result.cost, "lower": result.diagnostics["lower_bound"]}
        figures["upper"] = result.cost
    elif solver == "priced_sinkhorn":
        from otmorph.transport import priced_sinkhorn

        result = priced_sinkhorn(x, y, threads=2)
        diagnostics = result.diagnostics
        figures = {"cost": result.cost, "lower": diagnostics["lower_bound"]}
        figures.update(upper=diagnostics["upper_bound"], rounds=diagnostics["rounds"])
    else:
        import ot

        a, b = np.full(len(x), 1 / len(x)), np.full(len(y), 1 / len(y))
        cost = ot.emd2(a, b, ot.dist(x, y), numItermax=10**9)
        figures = {"cost": cost, "lower": cost, "upper": cost}
    figures["seconds"] = time.perf_counter() - started
    figures["peak_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    answer.send(figures)


def solve_in_fresh_process(solver, x, y) -> dict:
    receive, send = multiprocessing.Pipe(duplex=False)
    process = multiprocessing.get_context("spawn").Process(target=_solve, args=(solver, x, y, send))
    process.start()
    figures = receive.recv()
    process.join()
    return figures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", nargs="+", default=["001_002", "002_003"])
    arguments = parser.parse_args()
    if not RESULTS.is_dir():
        raise SystemExit(f"{RESULTS}: not found; run benchmarks/evaluate_tomato.py first")
    lines = [
        "| pair | problem (points) | solver | s | peak MiB | cost | upper bound | lower bound "
        "| gap |",
        "|---|---|---|---:|---:|---:|---:|---:|---:|",
    ]
    totals = {}
    for pair in arguments.pairs:
        for number, (x, y) in enumerate(problems(pair)):
            for solver in SOLVERS:
                if solver == "pot_dense" and len(x) * len(y) > DENSE_LIMIT:
                    continue
                figures = solve_in_fresh_process(solver, x, y)
                gap = (figures["upper"] - figures["lower"]) / figures["upper"]
                total = totals.setdefault((pair, solver), {"s": 0.0, "upper": 0.0, "gap": 0.0})
                total["s"] += figures["seconds"]
                total["upper"] += figures["upper"]
                total["gap"] = max(total["gap"], gap)
                lines.append(
                    f"| {pair} | {number}: {len(x):,} × {len(y):,} | {solver} | "
                    f"{figures['seconds']:.1f} | {figures['peak_mib']:.0f} | "
                    f"{figures['cost']:.6f} | {figures['upper']:.6f} | {figures['lower']:.6f} | "
                    f"{gap:.2%} |"
                )
                print(lines[-1], flush=True)
    lines += ["", "| pair | solver | seconds (sum) | summed upper bound | widest gap |"]
    lines.append("|---|---|---:|---:|---:|")
    for (pair, solver), total in totals.items():
        if solver == "pot_dense":
            continue
        lines.append(
            f"| {pair} | {solver} | {total['s']:.1f} | {total['upper']:.4f} | {total['gap']:.2%} |"
        )
    OUTPUT.parent.mkdir(parents=True, exist_ok=True)
    OUTPUT.write_text("\n".join(lines) + "\n", encoding="utf-8")
    print("\n".join(lines[-2 - len(totals) :]))
    print(f"wrote {OUTPUT}")


if __name__ == "__main__":
    main()
