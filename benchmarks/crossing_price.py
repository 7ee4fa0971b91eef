"""A price on mass that crosses between matched groups, measured before it is built.

Usage::

    .venv/bin/python benchmarks/crossing_price.py [--fresh | --second-fresh | --tomato]
        [--only NAME]

The segment-wise transport keeps every matched group's mass inside the
group: one wrong pairing cannot be undone by the transport. This measures
the soft form on the correspondence suite's cases (``correspondence.py``):
otmorph's own matching (workflow defaults) sets, per matched group g, the
mass ½ (p_g + q_g) on both sides (p_g, q_g: the group's shares of its scan's
points; a growth or decay group keeps its one side's share; both sides then
normalised), spread evenly over its points, and one exact transport (POT
``ot.emd``, at most 6,000 random points a scan, as the global baseline) runs
over the whole clouds with the cost |x − y|² + μ [the two points' groups
differ], μ = factor × λ (λ: the criterion's creation price, the global
transport's mean squared displacement). Factor ∞ (1e6 here) is the
segment-wise transport on these masses; growth and decay groups are then
fed by (or feed) the cheapest crossing, where the workflow grows them from
their l anchor points and fades lost parts. Reconstruction at the held-out
time and distances as in ``correspondence.py``. ``--workflow-growth``:
growth and decay as the workflow does them (their own pairs: grown from the
l anchor points, lost parts carried and faded), the crossing transport over
the matched groups only. Writes ``benchmarks/output/crossing_price.md``.
"""

from __future__ import annotations

import argparse

import numpy as np
import ot
from correspondence import (
    OUTPUT,
    fresh_cases,
    global_ot,
    measure,
    second_fresh_cases,
    segmentwise,
    tomato_cases,
)
from correspondence import all_cases as suite_cases

from otmorph.plants.interpolate import PointPairs, interpolate

FACTORS = (0.5, 1.0, 2.0, 1e6)
POINTS = 6000


def point_groups(segmentation, matches, side: int) -> np.ndarray:
    """(n,) int64: the match each point's segment belongs to (−1: none)."""
    groups = np.full(len(segmentation.point_segments), -1, dtype=np.int64)
    for number, match in enumerate(matches):
        for segment in match.source if side == 0 else match.target:
            groups[segmentation.point_segments == segment] = number
    return groups


def crossing_pairs(points_p, points_q, groups_p, groups_q, price, seed=0) -> PointPairs:
    """Exact transport with group-balanced masses and ``price`` per unit of crossing mass."""
    rng = np.random.default_rng(seed)
    chosen = [
        np.sort(rng.choice(len(points), min(POINTS, len(points)), replace=False))
        for points in (points_p, points_q)
    ]
    x, y = points_p[chosen[0]], points_q[chosen[1]]
    gp, gq = groups_p[chosen[0]], groups_q[chosen[1]]
    a, b = np.zeros(len(x)), np.zeros(len(y))
    for group in np.union1d(gp, gq):
        in_p, in_q = gp == group, gq == group
        share = in_p.mean() + in_q.mean()
        if in_p.any() and in_q.any():
            share /= 2
        a[in_p] = share / max(in_p.sum(), 1)
        b[in_q] = share / max(in_q.sum(), 1)
    cost = ot.dist(x, y) + price * (gp[:, None] != gq[None, :])
    plan = ot.emd(a / a.sum(), b / b.sum(), cost, numItermax=10**8)
    rows, columns = np.nonzero(plan > 1e-12)
    zeros = np.zeros(len(rows), dtype=np.int64)
    return PointPairs(x[rows], y[columns], zeros, zeros, zeros, np.zeros(len(rows), bool))


def crossing_reconstruction(case, t, groups, result, factor, workflow_pairs, workflow_growth):
    """The points at time t of the crossing transport (and of the workflow's growth and decay)."""
    price = factor * result.creation_cost
    if not workflow_growth:
        return interpolate(crossing_pairs(*case.points, *groups, price), t)
    matched = [n for n, m in enumerate(result.matches) if m.kind == "matched"]
    inside = [np.isin(g, matched) for g in groups]
    pairs = crossing_pairs(
        case.points[0][inside[0]],
        case.points[1][inside[1]],
        groups[0][inside[0]],
        groups[1][inside[1]],
        price,
    )
    others = ~np.isin(workflow_pairs.match, matched)
    return np.concatenate([interpolate(pairs, t), interpolate(workflow_pairs, t)[others]])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fresh", action="store_true")
    parser.add_argument("--second-fresh", action="store_true")
    parser.add_argument("--tomato", action="store_true")
    parser.add_argument("--only", default="")
    parser.add_argument("--workflow-growth", action="store_true")
    arguments = parser.parse_args()
    if arguments.fresh:
        cases = fresh_cases()
    elif arguments.second_fresh:
        cases = second_fresh_cases()
    elif arguments.tomato:
        cases = tomato_cases()
    else:
        cases = suite_cases()
    header = ["case", "one global OT", "otmorph"] + [f"μ = {f:g} λ" for f in FACTORS]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    wins = dict.fromkeys(header[2:], 0)
    counted = 0
    for case in cases:
        if arguments.only not in case.name or case.labels != "none":
            continue
        t0, t1, t2 = case.times
        t = (t1 - t0) / (t2 - t0)
        scale = 1.0 / float(np.max(np.ptp(np.concatenate([*case.points, case.truth]), axis=0)))
        workflow_pairs = []
        reconstruction, result, segmentations, _ = segmentwise(case, t, pairs_out=workflow_pairs)
        found = {"otmorph": measure(reconstruction, case.truth, scale)}
        groups = [point_groups(segmentations[i], result.matches, i) for i in (0, 1)]
        for factor in FACTORS:
            found[f"μ = {factor:g} λ"] = measure(
                crossing_reconstruction(
                    case, t, groups, result, factor, workflow_pairs[0], arguments.workflow_growth
                ),
                case.truth,
                scale,
            )
        baseline = measure(global_ot(case, t), case.truth, scale)
        counted += 1
        for name, pair in found.items():
            wins[name] += pair[0] < baseline[0] and pair[1] < baseline[1]
        cells = [baseline, *found.values()]
        line = f"| {case.name} | " + " | ".join(f"{p[0]:.4f} / {p[1]:.4f}" for p in cells) + " |"
        print(line, flush=True)
        lines.append(line)
    lines.append(
        f"| better than one global OT on both ({counted} cases) | | "
        + " | ".join(str(wins[name]) for name in header[2:])
        + " |"
    )
    print(lines[-1])
    OUTPUT.mkdir(parents=True, exist_ok=True)
    (OUTPUT / "crossing_price.md").write_text("\n".join(lines) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
