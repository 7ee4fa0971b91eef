"""Small organ plants for the correspondence tests, one per failure mode of the hierarchical walk.

Built with :mod:`otmorph.synthetic.organs`; the benchmark suite
(``benchmarks/correspondence.py``) has its own, larger plants.
"""

from __future__ import annotations

import numpy as np

from otmorph.io.segmentation import segmentation_arrays
from otmorph.plants.interpolate import interpolate
from otmorph.plants.segment import hierarchy_from_labels
from otmorph.plants.segment_transport import TransportSettings, transport_matches
from otmorph.plants.virtual import virtual_segments
from otmorph.stages.transport import match_problems
from otmorph.synthetic.organs import Organ, organ_scan

DENSITY = 40.0
NOISE = 0.02


def drooping_below_base() -> list[Organ]:
    """A base organ whose old leaf droops below it by t = 1 (the lowest part changes)."""
    organs = [Organ("base", "stem", length=(3.0, 3.5), width=0.4, elevation=(1.57, 1.57))]
    organs.append(
        Organ(
            "old",
            "leaf",
            parent="base",
            attach=0.15,
            length=(5.0, 5.5),
            width=0.3,
            elevation=(0.4, -0.7),
            azimuth=(0.0, 0.1),
            curvature=0.1,
        )
    )
    for index, azimuth in enumerate((1.6, 3.0, 4.4)):
        organs.append(
            Organ(
                f"leaf{index}",
                "leaf",
                parent="base",
                attach=0.5 + 0.2 * index,
                length=(3.0, 4.0),
                width=0.3,
                elevation=(0.5, 0.5),
                azimuth=(azimuth, azimuth + 0.1),
            )
        )
    return organs


def touching_then_apart() -> list[Organ]:
    """A floating leaf C (its stalk does not reach the stem) that lies on leaf A at t = 0 only."""
    organs = [Organ("stem", "stem", length=(8.0, 9.0), width=0.3, elevation=(1.57, 1.57))]
    organs.append(
        Organ(
            "A",
            "leaf",
            parent="stem",
            attach=0.3,
            length=(4.0, 4.5),
            width=0.3,
            elevation=(0.2, 0.2),
            azimuth=(0.0, 0.0),
            curvature=0.1,
        )
    )
    organs.append(
        Organ(
            "B",
            "leaf",
            parent="stem",
            attach=0.7,
            length=(4.0, 4.5),
            width=0.3,
            elevation=(0.3, 0.3),
            azimuth=(2.5, 2.5),
        )
    )
    # C's stalk stops short of the stem; at t = 0 its blade lies on A, at t = 1 it has lifted.
    organs.append(
        Organ(
            "C",
            "leaf",
            base=(0.45, -0.45, 3.3),
            length=(3.0, 3.3),
            width=0.3,
            elevation=(-0.12, 0.45),
            azimuth=(0.25, 0.25),
            curvature=0.05,
        )
    )
    return organs


def labelled_pair(organs, seed: int, shuffle: bool = True):
    """Scans at t = 0 and t = 1, each labelled by organ (numbered differently when ``shuffle``).

    Returns ``(points, segmentation)`` per scan; the segmentations carry the organ names.
    """
    scans = []
    for side, t in enumerate((0.0, 1.0)):
        points, names = organ_scan(organs, t, DENSITY, NOISE, seed + side)
        unique = np.unique(names)
        order = np.random.default_rng(seed + 10 * side).permutation(len(unique))
        codes = order[np.searchsorted(unique, names)] if shuffle else np.searchsorted(unique, names)
        label_names = [""] * len(unique)
        for name, code in zip(unique, (order if shuffle else range(len(unique))), strict=True):
            label_names[int(code)] = str(name)
        scans.append((points, hierarchy_from_labels(points, codes, names=label_names)))
    return scans


def pair_names(matches, segmentation_p, segmentation_q):
    """Matched groups as (P names, Q names), growth and decay as their names."""
    result = {"matched": [], "growth": [], "decay": []}
    for match in matches:
        names_p = sorted(segmentation_p.label_names[s] for s in match.source)
        names_q = sorted(segmentation_q.label_names[t] for t in match.target)
        result[match.kind].append((names_p, names_q))
    return result


def reconstruction(points_p, segmentation_p, points_q, segmentation_q, matches, t):
    """The segment-wise animation of ``matches`` at local time ``t`` (workflow defaults, no
    crossing between the matched groups: the matching alone is compared)."""
    virtual = virtual_segments(
        points_p, segmentation_p, points_q, segmentation_q, matches, 30, "z", "fall"
    )
    summary = {
        "by": "shape",
        "matches": [
            {"kind": m.kind, "source_segments": list(m.source), "target_segments": list(m.target)}
            for m in matches
        ],
    }
    problems = match_problems(
        segmentation_arrays(segmentation_p),
        segmentation_arrays(segmentation_q),
        summary,
        virtual,
        "fall",
    )
    pairs, _ = transport_matches(points_p, points_q, problems, TransportSettings())
    return interpolate(pairs, t)
