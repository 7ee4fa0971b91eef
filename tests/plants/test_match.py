"""Segment matching: all three cases of thesis §4.3.3, growth and decay, virtual segments."""

import numpy as np
import pytest

from otmorph.plants.match import match_segments
from otmorph.plants.segment import hierarchy_from_labels, segment_thin_structures
from otmorph.plants.virtual import decay_target, growth_source
from otmorph.synthetic.plants import PlantModel, synthetic_scan

TIMES = [0.0, 1.0, 2.0, 3.0]


def _part(scan, segmentation, segment):
    return int(np.bincount(scan.true_labels[segmentation.members(segment)]).argmax())


def _check_complete(matches, segmentation_p, segmentation_q):
    sources = [s for m in matches if m.kind in ("matched", "decay") for s in m.source]
    targets = [t for m in matches if m.kind in ("matched", "growth") for t in m.target]
    assert sorted(sources) == list(range(segmentation_p.count))
    assert sorted(targets) == list(range(segmentation_q.count))


@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5])
def test_inconsistent_labels_pair_the_true_parts_without_error(seed):
    model = PlantModel(TIMES, preset="ci", seed=seed, decay=True)
    scans = [synthetic_scan(model, index, labels="inconsistent") for index in range(4)]
    segmentations = [hierarchy_from_labels(scan.points, scan.labels) for scan in scans]
    for index in range(3):
        p, q = scans[index], scans[index + 1]
        sp, sq = segmentations[index], segmentations[index + 1]
        matches = match_segments(p.points, sp, q.points, sq, by="shape", merge=False)
        _check_complete(matches, sp, sq)
        parts_p, parts_q = set(np.unique(p.true_labels)), set(np.unique(q.true_labels))
        for match in matches:
            if match.kind == "matched":
                assert [_part(p, sp, s) for s in match.source] == [
                    _part(q, sq, t) for t in match.target
                ]
            elif match.kind == "growth":
                (target,) = match.target
                assert _part(q, sq, target) not in parts_p  # a part born in between
            else:
                (source,) = match.source
                assert _part(p, sp, source) not in parts_q  # the lost leaf
        kinds = [match.kind for match in matches]
        assert kinds.count("growth") == len(parts_q - parts_p)
        assert kinds.count("decay") == len(parts_p - parts_q)


def test_consistent_labels_match_by_value_with_growth_and_decay():
    model = PlantModel(TIMES, preset="ci", seed=2, decay=True)
    p, q = synthetic_scan(model, 2), synthetic_scan(model, 3)
    sp, sq = hierarchy_from_labels(p.points, p.labels), hierarchy_from_labels(q.points, q.labels)
    matches = match_segments(p.points, sp, q.points, sq, by="labels")
    _check_complete(matches, sp, sq)
    for match in matches:
        if match.kind == "matched":
            assert sp.source_labels[match.source[0]] == sq.source_labels[match.target[0]]
    grown = {int(sq.source_labels[m.target[0]]) for m in matches if m.kind == "growth"}
    lost = {int(sp.source_labels[m.source[0]]) for m in matches if m.kind == "decay"}
    assert grown == set(np.unique(q.labels)) - set(np.unique(p.labels))
    assert lost == set(np.unique(p.labels)) - set(np.unique(q.labels)) and len(lost) == 1
    # a grown leaf's anchor is the P segment of its branch (or of the stem)
    for match in matches:
        if match.kind == "growth":
            parent = model.parts[int(sq.source_labels[match.target[0]])].parent
            anchor_labels = {int(sp.source_labels[a]) for a in match.anchor}
            assert anchor_labels <= {parent, 0}


def test_equal_counts_with_consistent_labels_is_identity():
    model = PlantModel([0.0, 1.0], preset="ci", seed=1)
    p, q = synthetic_scan(model, 0), synthetic_scan(model, 1)
    q_labels = np.where(np.isin(q.labels, np.unique(p.labels)), q.labels, 0)
    sp = hierarchy_from_labels(p.points, p.labels)
    sq = hierarchy_from_labels(q.points, q_labels)
    matches = match_segments(p.points, sp, q.points, sq, by="labels")
    assert all(m.kind == "matched" and m.source == m.target for m in matches)


def test_unlabelled_matching_follows_the_parts():
    model = PlantModel([0.0, 1.5, 3.0, 4.5], preset="ci", seed=3)
    scans = [synthetic_scan(model, index, labels="none") for index in range(4)]
    segmentations = [
        segment_thin_structures(scan.points, bifurcation_length=0.15) for scan in scans
    ]
    for index in range(3):
        p, q = scans[index], scans[index + 1]
        sp, sq = segmentations[index], segmentations[index + 1]
        matches = match_segments(p.points, sp, q.points, sq, by="shape", merge=True)
        _check_complete(matches, sp, sq)
        agreeing = total = 0
        for match in matches:
            if match.kind != "matched":
                continue
            labels_p = np.concatenate([p.true_labels[sp.members(s)] for s in match.source])
            labels_q = np.concatenate([q.true_labels[sq.members(t)] for t in match.target])
            agreeing += np.isin(labels_p, np.unique(labels_q)).sum()
            total += len(labels_p)
        # measured 0.91–1.00 of P's matched points land on a group holding their true part
        assert agreeing / total > 0.85


def test_growth_source_takes_the_nearest_anchor_points(rng):
    points_p = rng.normal(size=(200, 3))
    grown = np.array([[5.0, 0.0, 0.0]])
    chosen = growth_source(points_p, np.arange(100), grown, 10)
    assert len(chosen) == 10 and chosen.max() < 100
    distances = np.linalg.norm(points_p[:100] - grown, axis=1)
    np.testing.assert_array_equal(np.sort(distances[chosen]), np.sort(distances)[:10])
    assert len(growth_source(points_p, np.arange(5), grown, 30)) == 5


def test_decay_falls_to_the_floor_or_stays(rng):
    lost = rng.normal(size=(20, 3)) + 10.0
    fallen = decay_target(lost, floor=-2.0, up_axis="y")
    assert (fallen[:, 1] == -2.0).all()
    np.testing.assert_array_equal(fallen[:, [0, 2]], lost[:, [0, 2]])
    np.testing.assert_array_equal(decay_target(lost, -2.0, mode="fade"), lost)
    with pytest.raises(ValueError, match="mode"):
        decay_target(lost, 0.0, mode="vanish")
