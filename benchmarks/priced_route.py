"""The priced route on every problem it takes: Sinkhorn iterations, seconds and certified gaps.

Usage: ``.venv/bin/python benchmarks/priced_route.py [--threads 2]``.

The problems: every matched problem of at least ``auto_points`` points (both
sides), the ones ``solver: auto`` sends to ``priced_sinkhorn``, of the
synthetic ``large`` pair (the workflow's correspondence) and of tomato4d's
five scan pairs (read from ``benchmarks/evaluate_tomato.py``'s run in
``benchmarks/output/tomato4d``, where present); the same ones as
``benchmarks/transport_crossover.py``'s segment table, from the other side of
the crossover. Each is solved at the defaults, one after the other in this
process. The iterations are the figure to compare between versions: they do
not depend on what else the machine is doing, the seconds do.

Writes ``benchmarks/output/priced_route.md``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUTPUT = ROOT / "benchmarks" / "output" / "priced_route.md"


def main() -> None:
    from transport_crossover import segment_problems

    from otmorph.plants.segment_transport import AUTO_POINTS
    from otmorph.transport import priced_sinkhorn

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, default=2)
    arguments = parser.parse_args()
    lines = [
        "| problem | sizes | Sinkhorn iterations | runs | s | certified gap | refinement |",
        "|---|---:|---:|---:|---:|---:|---|",
    ]
    iterations, seconds, widest = 0, 0.0, 0.0
    for name, x, y in segment_problems(float("inf"), smallest=AUTO_POINTS):
        started = time.perf_counter()
        result = priced_sinkhorn(x, y, threads=arguments.threads)
        elapsed = time.perf_counter() - started
        diagnostics = result.diagnostics
        iterations, seconds = iterations + result.iterations, seconds + elapsed
        widest = max(widest, diagnostics["optimality_gap"])
        line = (
            f"| {name} | {len(x):,} × {len(y):,} | {result.iterations:,} | "
            f"{diagnostics['rounds']} | {elapsed:.1f} | {diagnostics['optimality_gap']:.2%} | "
            f"{diagnostics['refinement']} |"
        )
        print(line, flush=True)
        lines.append(line)
    lines.append(f"| all | | {iterations:,} | | {seconds:.1f} | widest {widest:.2%} | |")
    OUTPUT.parent.mkdir(parents=True, exist_ok=True)
    OUTPUT.write_text("\n".join(lines) + "\n", encoding="utf-8")
    print(f"wrote {OUTPUT.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
