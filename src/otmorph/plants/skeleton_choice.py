"""``skeleton: auto``: spanning tree or level sets for a whole sequence, by flow agreement.

Neither skeleton suits every plant. The spanning tree with the main-axis rule
keeps thin axes whole but cuts wide blades into strips, which two dates cut
differently; level sets keep blades whole but cut a lengthening stem into
bands that move up it. What the matching needs is segments that are the same
parts on both dates, and that can be measured without truth:

Criterion (flow agreement). For each pair of successive scans, one coarse
exact transport between the whole scans
(:func:`otmorph.plants.global_flow.coarse_global_plan`, independent of any
segmentation) is summed into the mass F_ij it sends from P segment i to Q
segment j. The segment-wise transport moves mass only within matched
segments, so what matters is how much of that flow one pairing can carry:

    agreement = max over one-to-one pairings σ of Σ_i F_iσ(i)

(an assignment problem, scipy's ``linear_sum_assignment``), 1 where the two
scans are cut into the same parts and the plan keeps each part's mass within
it. A blade cut into strips differently on two dates, or stem bands that
move up a lengthening stem, spread a segment's mass over several partners
and lose agreement.

Decision. The agreement is measured on ``len(SUBSAMPLE_OFFSETS)`` coarse
plans of other evenly taken subsamples (offsets within the step), and its
mean over the pairs compared draw by draw: the level sets replace the
thesis' spanning tree only where they agree better on every draw. Between
two similar segmentations the difference is of the order of the draws'
spread (ci plants: LS − ST from −0.006 to 0.04 across four draws), and there
the thesis' choice stands; blades cut into strips differ far beyond it
(touching leaves: 0.32-0.34 on every draw).
Agreement is also 1 for one segment per scan; both skeletons cut plants into
organ-sized parts, so the comparison is between two organ segmentations,
never against an uncut plant.

Measured (docs/benchmarks.md): on the leave-one-out suite
(``benchmarks/correspondence.py``) the choice is the skeleton whose animation
is nearer the truth in all 9 unlabelled synthetic cases (level sets for the
drooping and touching plants, the spanning tree for the rosette and the six
ci cases); between successive scans of seven branching ci plants, checked at
their midpoints, in 4 of 7 (it takes the level sets for three where the
spanning tree is nearer).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from itertools import pairwise

import numpy as np
from scipy.optimize import linear_sum_assignment

from otmorph.plants.global_flow import coarse_global_plan, segment_flow
from otmorph.plants.segment import SKELETONS, Segmentation, segment_with_settings

# The config's segment.skeleton values: auto (chosen per sequence here) or one skeleton.
SKELETON_SETTINGS = ("auto", *SKELETONS)
# Draws of the coarse plan: where its evenly taken subsample starts within the step.
SUBSAMPLE_OFFSETS = (0.0, 0.5, 0.25, 0.75)


@dataclass(frozen=True)
class SkeletonChoice:
    """The skeleton chosen for a sequence, with the figures that chose it.

    Attributes
    ----------
    skeleton : str
        One of :data:`otmorph.plants.segment.SKELETONS`.
    agreement : dict
        Per skeleton: ``pairs``, the flow agreement of every successive pair
        (mean over the draws); ``draws``, the mean over the pairs on each
        draw; ``mean``, the mean of both.
    segments : dict
        Per skeleton: the segment count of every scan.
    seconds : float
    segmentations : dict
        Per skeleton: the segmentation of every scan (not written out).
    """

    skeleton: str
    agreement: dict
    segments: dict
    seconds: float = 0.0
    segmentations: dict = field(default_factory=dict, repr=False)

    def report(self) -> dict:
        """The figures for the artifact (JSON-ready)."""
        return {
            "skeleton": self.skeleton,
            "chosen_by": "auto",
            "criterion": "mean over successive pairs of the largest Σ_i F_iσ(i) over one-to-one "
            "pairings σ, F the mass one coarse global transport sends from segment i to j; "
            "level_sets only where larger on every draw of the coarse plan's subsample",
            "agreement": self.agreement,
            "segments": self.segments,
        }


def flow_agreement(flow: np.ndarray) -> float:
    """Share of a segment flow that one one-to-one pairing of segments carries, at most.

    Parameters
    ----------
    flow : (S_P, S_Q) float64
        Non-negative, with positive sum.
    """
    flow = np.asarray(flow, dtype=np.float64)
    if flow.ndim != 2 or not flow.size:
        raise ValueError(f"flow: expected a non-empty (S_P, S_Q) array, received {flow.shape}")
    total = float(flow.sum())
    if not total > 0 or (flow < 0).any():
        raise ValueError(f"flow: expected non-negative masses with a positive sum, found {total}")
    flow = flow / total
    rows, columns = linear_sum_assignment(flow, maximize=True)
    return float(flow[rows, columns].sum())


def choose_skeleton(
    scans: list[np.ndarray], up_axis: str, settings: dict, on_pair=None
) -> SkeletonChoice:
    """The spanning tree, or the level sets where they agree better on every draw.

    Parameters
    ----------
    scans : list of (n_i, 3) float64
        The sequence's aligned scans, in time order (at least 2).
    up_axis : {"x", "y", "z"}
    settings : dict
        The sequence's ``segment`` config (its ``skeleton`` is ignored).
    on_pair : callable, optional
        Called as ``on_pair(pair_number, pair_count)`` after each pair (progress).

    Returns
    -------
    SkeletonChoice
    """
    if len(scans) < 2:
        raise ValueError(f"scans: expected at least 2 scans, received {len(scans)}")
    started = time.perf_counter()
    segmentations: dict[str, list[Segmentation]] = {
        skeleton: [
            segment_with_settings(points, up_axis, {**settings, "skeleton": skeleton})
            for points in scans
        ]
        for skeleton in SKELETONS
    }
    pairs = list(pairwise(range(len(scans))))
    # values[skeleton][pair, draw]
    values = {skeleton: np.zeros((len(pairs), len(SUBSAMPLE_OFFSETS))) for skeleton in SKELETONS}
    for number, (p, q) in enumerate(pairs):
        for draw, offset in enumerate(SUBSAMPLE_OFFSETS):
            plan = coarse_global_plan(scans[p], scans[q], offset=offset)
            for skeleton in SKELETONS:
                first, second = segmentations[skeleton][p], segmentations[skeleton][q]
                flow = segment_flow(
                    plan, first.point_segments, first.count, second.point_segments, second.count
                )
                values[skeleton][number, draw] = flow_agreement(flow)
        if on_pair is not None:
            on_pair(number + 1, len(pairs))
    draws = {skeleton: values[skeleton].mean(axis=0) for skeleton in SKELETONS}
    thesis, other = SKELETONS
    chosen = other if bool((draws[other] > draws[thesis]).all()) else thesis
    return SkeletonChoice(
        chosen,
        {
            skeleton: {
                "pairs": values[skeleton].mean(axis=1).tolist(),
                "draws": draws[skeleton].tolist(),
                "mean": float(values[skeleton].mean()),
            }
            for skeleton in SKELETONS
        },
        {skeleton: [s.count for s in segmentations[skeleton]] for skeleton in SKELETONS},
        time.perf_counter() - started,
        segmentations,
    )
