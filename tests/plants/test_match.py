"""Segment matching: all three cases of thesis §4.3.3, growth and decay, virtual segments."""

import numpy as np
import pytest

from otmorph.plants.match import SegmentMatch, match_segments
from otmorph.plants.segment import hierarchy_from_labels, segment_thin_structures
from otmorph.plants.virtual import decay_target, growth_source, virtual_segments
from otmorph.synthetic.plants import PlantModel, synthetic_scan
from tests.plants.wide_leaves import Leaf, seedling, two_wide_leaves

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
    fallen = decay_target(lost, floor=-2.0, up_axis="y", mode="fall")
    assert (fallen[:, 1] == -2.0).all()
    np.testing.assert_array_equal(fallen[:, [0, 2]], lost[:, [0, 2]])
    np.testing.assert_array_equal(decay_target(lost, -2.0, mode="fade"), lost)
    with pytest.raises(ValueError, match="mode"):
        decay_target(lost, 0.0, mode="vanish")


def test_a_lost_leaf_moves_with_the_branch_it_hung_from(rng):
    # P: a stem and a branch with a leaf at its tip; Q: the stem, the branch risen
    # by 3 and the leaf lost. The leaf's end must follow the branch tip, not stay
    # where it was on P's date (it did before the carry: 3 below the tip).
    stem = np.column_stack([np.zeros(150), np.zeros(150), np.linspace(0, 10, 150)])
    branch = np.column_stack([np.linspace(0, 5, 100), np.zeros(100), np.full(100, 6.0)])
    leaf = np.column_stack([rng.uniform(5.5, 7.0, 60), rng.uniform(-1, 1, 60), np.full(60, 6.0)])
    points_p = np.concatenate([stem, branch, leaf]) + rng.normal(0, 0.01, (310, 3))
    points_q = np.concatenate([stem, branch + np.array([0.0, 0.0, 3.0])]) + rng.normal(
        0, 0.01, (250, 3)
    )
    segmentation_p = hierarchy_from_labels(points_p, np.repeat([0, 1, 2], [150, 100, 60]))
    segmentation_q = hierarchy_from_labels(points_q, np.repeat([0, 1], [150, 100]))
    matches = [
        SegmentMatch("matched", (0,), (0,), 0.0),
        SegmentMatch("matched", (1,), (1,), 3.0),
        SegmentMatch("decay", (2,), (), None, (1,)),
    ]
    lost = points_p[250:]
    for mode in ("fade", "fall"):
        virtual = virtual_segments(
            points_p, segmentation_p, points_q, segmentation_q, matches, 20, decay=mode
        )
        np.testing.assert_array_equal(virtual["decay_002_source"], np.arange(250, 310))
        end = virtual["decay_002_target"]
        # the branch moved by (0, 0, 3): its 20 points nearest the leaf, by its Gaussian map
        np.testing.assert_allclose(end[:, :2], lost[:, :2], atol=0.05)
        if mode == "fade":
            np.testing.assert_allclose(end[:, 2], lost[:, 2] + 3.0, atol=0.05)
        else:
            assert (end[:, 2] == points_q[:, 2].min()).all()


LEVEL_SETS = {"voxel_fraction": 0.02, "min_segment_fraction": 0.01, "skeleton": "level_sets"}


def _label(labels, segmentation, segments) -> int:
    """The true part holding most of the group's points."""
    return int(np.bincount(labels[segmentation.group_members(segments)]).argmax())


def _check_wide_leaf_matches(scan_p, scan_q, new_labels, segmentation_p=None, segmentation_q=None):
    """Match two wide-leaved seedlings on level sets and check the result.

    ``scan_p``, ``scan_q`` are (points, true labels); a scan's segmentation is
    its level sets unless given. Leaves must pair with themselves, stem or
    junction pieces with a stem piece, and only the parts ``new_labels`` grow.
    """
    (points_p, labels_p), (points_q, labels_q) = scan_p, scan_q
    if segmentation_p is None:
        segmentation_p = segment_thin_structures(points_p, **LEVEL_SETS)
    if segmentation_q is None:
        segmentation_q = segment_thin_structures(points_q, **LEVEL_SETS)
    matches = match_segments(
        points_p, segmentation_p, points_q, segmentation_q, rescue_factor=2.0, open_junctions=True
    )
    _check_complete(matches, segmentation_p, segmentation_q)
    assert not [m for m in matches if m.kind == "decay"]
    grown = [_label(labels_q, segmentation_q, m.target) for m in matches if m.kind == "growth"]
    assert sorted(grown) == sorted(new_labels)
    for match in matches:
        if match.kind != "matched":
            continue
        part = _label(labels_p, segmentation_p, match.source)
        if part == 0 or len(segmentation_p.children(match.source[0])) >= 2:
            # the stem, or a piece of it where leaves leave: some stem piece in Q
            assert any(
                _label(labels_q, segmentation_q, (t,)) == 0 or len(segmentation_q.children(t)) >= 2
                for t in match.target
            )
        else:
            assert part == _label(labels_q, segmentation_q, match.target)


@pytest.mark.parametrize("seed", [7, 8])
def test_a_new_leaf_beside_turned_wide_leaves_is_growth(seed):
    """Wide leaves turned by 34° between the scans, a new small leaf: leaves paired, new grows."""
    scan_p = seedling(seed, two_wide_leaves())
    scan_q = seedling(seed + 10, [*two_wide_leaves(turn=0.6), Leaf(0.65, 0.6 + np.pi / 2, 6, 3)])
    _check_wide_leaf_matches(scan_p, scan_q, [3])


@pytest.mark.parametrize("seed", [7, 8, 9])
def test_a_grown_turned_leaf_is_not_taken_for_a_new_small_one(seed):
    """Where a leaf was, a new small leaf now sits; the old leaf grew and turned by 57°.

    d_w alone pairs the old leaf with the new one nearby (and lets the grown
    leaf "grow" from nothing) for all three seeds; raised by the share of
    surface a pairing loses, it pairs the leaves as they are.
    """
    scan_p = seedling(seed, two_wide_leaves(grown=0.7))
    scan_q = seedling(seed + 10, [*two_wide_leaves(turn=1.0), Leaf(0.8, 0.0, 5, 2.5)])
    _check_wide_leaf_matches(scan_p, scan_q, [3])


@pytest.mark.parametrize("seed", [7, 8, 9])
def test_a_junction_is_opened_where_the_other_scan_has_none(seed):
    """P's two blades hang from a junction piece above a third leaf; Q's all leave the stem.

    Without opening, P's junction (with both blades below it) is paired with
    one of Q's blades and the other blade is lost (all three seeds).
    """
    scan_p = seedling(seed, [*two_wide_leaves(grown=0.8), Leaf(0.7, np.pi / 2, 5, 2.5)])
    scan_q = seedling(
        seed + 10,
        [*two_wide_leaves(turn=0.8), Leaf(0.7, np.pi / 2 + 0.8, 9, 4.5), Leaf(0.9, 4.2, 4, 2)],
    )
    segmentation_p = segment_thin_structures(scan_p[0], **LEVEL_SETS)
    assert any(len(segmentation_p.children(s)) >= 2 for s in range(1, segmentation_p.count))
    segmentation_q = hierarchy_from_labels(*scan_q)  # every leaf on the stem
    assert set(segmentation_q.parents.tolist()) == {-1, segmentation_q.root}
    _check_wide_leaf_matches(scan_p, scan_q, [4], segmentation_p, segmentation_q)
