"""Plant structure on the synthetic ci plants, against the generator's truth.

Usage: ``.venv/bin/python benchmarks/evaluate_structure.py``. Prints, per
scan of the unlabelled ``seedling`` sequence (workflow defaults), the number
of segments and the adjusted Rand index against the true parts and against
the thesis-ideal cut (true parts with the stem cut where branches leave it);
and, for inconsistent labels over five seeds with decay, the matched pairs
whose true parts differ, and the growth and decay segments against the parts
that really appeared and disappeared.
"""

from __future__ import annotations

import numpy as np

from otmorph.plants.evaluate import adjusted_rand_index
from otmorph.plants.match import match_segments
from otmorph.plants.segment import hierarchy_from_labels, segment_thin_structures
from otmorph.synthetic.plants import PlantModel, branch_cut_labels, synthetic_scan


def main() -> None:
    model = PlantModel([0.0, 1.5, 3.0, 4.5], preset="ci", seed=3)  # config.yaml's seedling
    print("| scan | points | true parts | segments | ARI vs parts | ARI vs thesis-ideal cut |")
    print("|---:|---:|---:|---:|---:|---:|")
    for index in range(4):
        scan = synthetic_scan(model, index, labels="none")
        segmentation = segment_thin_structures(
            scan.points, voxel_fraction=0.02, min_segment_fraction=0.01
        )
        truth = adjusted_rand_index(scan.true_labels, segmentation.point_segments)
        ideal = adjusted_rand_index(branch_cut_labels(model, scan), segmentation.point_segments)
        print(
            f"| {index} | {len(scan.points)} | {len(np.unique(scan.true_labels))} | "
            f"{segmentation.count} | "
            f"{truth:.3f} | {ideal:.3f} |"
        )
    wrong = growth = decay = expected_growth = expected_decay = pairs = 0
    for seed in range(1, 6):
        model = PlantModel([0.0, 1.0, 2.0, 3.0], preset="ci", seed=seed, decay=True)
        scans = [synthetic_scan(model, index, labels="inconsistent") for index in range(4)]
        segmentations = [hierarchy_from_labels(scan.points, scan.labels) for scan in scans]
        for index in range(3):
            p, q, sp, sq = (
                scans[index],
                scans[index + 1],
                segmentations[index],
                segmentations[index + 1],
            )

            def part(scan, segmentation, segment):
                return int(np.bincount(scan.true_labels[segmentation.members(segment)]).argmax())

            # labelled parts: no rescue, as the workflow runs them
            matches = match_segments(p.points, sp, q.points, sq, merge=False, rescue_factor=0.0)
            for match in matches:
                if match.kind == "matched":
                    pairs += 1
                    wrong += [part(p, sp, s) for s in match.source] != [
                        part(q, sq, t) for t in match.target
                    ]
            growth += sum(match.kind == "growth" for match in matches)
            decay += sum(match.kind == "decay" for match in matches)
            expected_growth += len(set(np.unique(q.true_labels)) - set(np.unique(p.true_labels)))
            expected_decay += len(set(np.unique(p.true_labels)) - set(np.unique(q.true_labels)))
    print(
        f"\nInconsistent labels, 5 seeds × 3 pairs: {wrong} wrong of {pairs} matched pairs; "
        f"growth {growth} (true {expected_growth}), decay {decay} (true {expected_decay})."
    )


if __name__ == "__main__":
    main()
