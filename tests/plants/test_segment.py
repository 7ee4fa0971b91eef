"""Segmentation and hierarchies against the synthetic plant's known parts."""

import numpy as np
import pytest

from otmorph.plants.evaluate import adjusted_rand_index
from otmorph.plants.segment import hierarchy_from_labels, segment_thin_structures
from otmorph.synthetic.plants import (
    PlantModel,
    axis_labels,
    branch_cut_labels,
    synthetic_scan,
)
from tests.plants.wide_leaves import Leaf, seedling, two_wide_leaves

TIMES = [0.0, 1.5, 3.0, 4.5]


@pytest.fixture(scope="module", params=[1, 3])
def sequence(request):
    model = PlantModel(TIMES, preset="ci", seed=request.param)
    return model, [synthetic_scan(model, index) for index in range(len(TIMES))]


def _is_tree(segmentation):
    for segment in range(segmentation.count):
        seen, current = set(), segment
        while current != segmentation.root:
            assert current not in seen and current >= 0, "hierarchy has a cycle or orphan"
            seen.add(current)
            current = segmentation.parents[current]
    return segmentation.parents[segmentation.root] == -1


def test_labelled_hierarchy_is_the_true_one(sequence):
    model, scans = sequence
    for scan in scans:
        segmentation = hierarchy_from_labels(scan.points, scan.labels)
        assert _is_tree(segmentation)
        parts = segmentation.source_labels
        assert parts[segmentation.root] == 0  # the stem
        for segment, parent in enumerate(segmentation.parents):
            if parent >= 0:
                assert parts[parent] == model.parts[parts[segment]].parent


def test_virtual_root_and_named_root(sequence):
    _, scans = sequence
    scan = scans[2]
    virtual = hierarchy_from_labels(scan.points, scan.labels, root="virtual")
    assert virtual.virtual_root and len(virtual.members(virtual.root)) == 0
    assert set(virtual.parents) == {-1, virtual.root}
    named = hierarchy_from_labels(scan.points, scan.labels, root=2)
    assert named.source_labels[named.root] == 2 and _is_tree(named)


def test_segments_out_of_reach_are_hung_under_the_nearest(rng):
    points = np.concatenate(
        [rng.normal(0, 1, (100, 3)), rng.normal(0, 1, (100, 3)) + np.array([0, 0, 50])]
    )
    labels = np.repeat([0, 1], 100)
    segmentation = hierarchy_from_labels(points, labels, distance=0.5)
    assert segmentation.details["unreached_segments"] == 1
    assert segmentation.parents.tolist() == [-1, 0]


def test_thin_structure_segmentation_agrees_with_the_parts(sequence):
    model, scans = sequence
    for scan in scans:
        axes, thesis = (
            segment_thin_structures(
                scan.points, "z", k=15, bifurcation_length=0.15, bifurcation_rule=rule
            )
            for rule in ("main_axis", "thesis")
        )
        for segmentation in (axes, thesis):
            assert _is_tree(segmentation)
            root_part = np.bincount(scan.true_labels[segmentation.members(segmentation.root)])
            assert root_part.argmax() == 0  # rooted at the stem
            assert segmentation.details["bridged_components"] == 0
        scores = {
            (name, target): adjusted_rand_index(labels, segmentation.point_segments)
            for name, segmentation in (("axes", axes), ("thesis", thesis))
            for target, labels in (
                ("parts", scan.true_labels),
                ("cut", branch_cut_labels(model, scan)),
                ("axes", axis_labels(model, scan)),
            )
        }
        # Each rule finds its own partition: the thesis cuts the stem at every
        # bifurcation (measured ARI 0.61-0.79 against that cut), the main axis keeps
        # the stem whole and a branch with its leaf (0.77-0.88 against those axes).
        assert scores["thesis", "cut"] > 0.5 and scores["axes", "axes"] > 0.7, scores
        assert scores["axes", "axes"] > scores["thesis", "axes"] + 0.2, scores
        assert scores["thesis", "cut"] > scores["axes", "cut"] + 0.2, scores
        # Against the true parts the axes are nearer (0.55-0.63 against 0.32-0.46).
        assert scores["axes", "parts"] > scores["thesis", "parts"], scores
        assert axes.count < thesis.count
        assert axes.details["bifurcation_rule"] == "main_axis"


def test_threshold_in_units_or_height(sequence):
    _, scans = sequence
    points = scans[3].points
    height = np.ptp(points[:, 2])
    by_height = segment_thin_structures(points, bifurcation_length=0.15)
    by_units = segment_thin_structures(
        points, bifurcation_length=0.15 * height, bifurcation_unit="units"
    )
    np.testing.assert_array_equal(by_height.point_segments, by_units.point_segments)
    assert segment_thin_structures(points, bifurcation_length=0.05).count > by_height.count


def test_a_graph_that_falls_apart_is_bridged(rng):
    line = np.column_stack([np.zeros(200), np.zeros(200), np.linspace(0, 100, 200)])
    far_twig = np.column_stack([np.linspace(0, 40, 80) + 300, np.zeros(80), np.full(80, 60.0)])
    points = np.concatenate([line, far_twig]) + rng.normal(0, 0.05, (280, 3))
    segmentation = segment_thin_structures(
        points, k=5, bifurcation_length=10, bifurcation_unit="units"
    )
    assert segmentation.details["bridged_components"] == 1
    assert _is_tree(segmentation)
    assert segmentation.root == segmentation.point_segments[np.argmin(points[:, 2])]


def test_bad_parameters(rng):
    points = rng.normal(size=(50, 3))
    with pytest.raises(ValueError, match="bifurcation_unit"):
        segment_thin_structures(points, bifurcation_unit="percent")
    with pytest.raises(ValueError, match="k: expected ≥ 1"):
        segment_thin_structures(points, k=0)
    with pytest.raises(ValueError, match=r"labels: expected shape \(50,\)"):
        hierarchy_from_labels(points, np.zeros(10))
    with pytest.raises(
        ValueError, match="root: expected the name of a label of this scan, received 7"
    ):
        hierarchy_from_labels(points, np.zeros(50), root=7)


def test_voxel_graph_and_small_segment_merging(sequence):
    _, scans = sequence
    for scan in scans:
        segmentation = segment_thin_structures(
            scan.points, bifurcation_length=0.15, voxel_fraction=0.02, min_segment_fraction=0.01
        )
        assert _is_tree(segmentation)
        sizes = segmentation.sizes()
        others = np.delete(sizes, segmentation.root)
        assert (others >= 0.01 * len(scan.points)).all()
        assert segmentation.details["graph_nodes"] < len(scan.points)
        # measured on these plants: ARI 0.32–0.46 against the true parts
        assert adjusted_rand_index(scan.true_labels, segmentation.point_segments) > 0.28
        root_part = np.bincount(scan.true_labels[segmentation.members(segmentation.root)]).argmax()
        assert root_part == 0


def _majority_labels(segmentation, labels):
    return [
        int(np.bincount(labels[segmentation.members(s)]).argmax())
        for s in range(segmentation.count)
    ]


def test_level_sets_keep_wide_leaves_whole():
    """The MST fans out across a wide blade and cuts it into strips; geodesic level sets do not."""
    points, labels = seedling(7, two_wide_leaves())
    settings = {"voxel_fraction": 0.02, "min_segment_fraction": 0.01}
    strips = segment_thin_structures(points, **settings)
    whole = segment_thin_structures(points, skeleton="level_sets", **settings)
    assert strips.count > 10  # measured 22-24 (seeds 7-9)
    assert whole.count == 3 and _is_tree(whole)
    assert sorted(_majority_labels(whole, labels)) == [0, 1, 2]
    assert whole.parents[whole.root] == -1 and _majority_labels(whole, labels)[whole.root] == 0
    # The stem keeps the blades' first bands, where they still touch at the top (0.80-0.91).
    assert adjusted_rand_index(labels, whole.point_segments) > 0.75
    assert adjusted_rand_index(labels, strips.point_segments) < 0.45  # measured 0.32-0.36
    for segment in range(whole.count):
        if segment != whole.root:
            members = labels[whole.members(segment)]
            assert np.mean(members == np.bincount(members).argmax()) > 0.99
    assert whole.details["skeleton"] == "level_sets" and whole.details["tree_nodes"] > 3


def test_level_sets_single_out_a_new_leaf():
    points, labels = seedling(8, [*two_wide_leaves(turn=0.6), Leaf(0.65, 0.6 + np.pi / 2, 6, 3)])
    segmentation = segment_thin_structures(
        points, voxel_fraction=0.02, min_segment_fraction=0.01, skeleton="level_sets"
    )
    assert _is_tree(segmentation)
    majority = _majority_labels(segmentation, labels)
    assert sorted(set(majority)) == [0, 1, 2, 3]
    new = majority.index(3)
    assert np.mean(labels[segmentation.members(new)] == 3) > 0.95
    assert np.mean(segmentation.point_segments[labels == 3] == new) > 0.8


def test_level_set_parameters_are_checked(rng):
    points = rng.normal(size=(50, 3))
    with pytest.raises(ValueError, match="skeleton"):
        segment_thin_structures(points, skeleton="reeb")
    with pytest.raises(ValueError, match="level_width"):
        segment_thin_structures(points, skeleton="level_sets", level_width=0)


def test_the_main_axis_keeps_the_stem_whole_across_its_junctions():
    """A stem with two twigs: the thesis cuts it into three pieces, the main axis not at all."""
    stem = np.column_stack([np.zeros(101), np.zeros(101), np.linspace(0, 100, 101)])
    twigs = [
        np.column_stack([np.linspace(1, 25, 25), np.zeros(25), np.full(25, height)])
        for height in (30.0, 60.0)
    ]
    points = np.concatenate([stem, *twigs])
    twig = np.repeat([0, 1, 2], [101, 25, 25])
    settings = {"k": 4, "bifurcation_length": 10, "bifurcation_unit": "units", "voxel_fraction": 0}
    axes = segment_thin_structures(points, **settings)
    thesis = segment_thin_structures(points, bifurcation_rule="thesis", **settings)
    assert axes.count == 3 and thesis.count == 5
    # main axis: the whole stem is one segment, the root, parent of both twigs
    assert len(np.unique(axes.point_segments[twig == 0])) == 1
    assert axes.point_segments[0] == axes.root
    for label in (1, 2):
        (segment,) = np.unique(axes.point_segments[twig == label])
        assert axes.parents[segment] == axes.root
    # thesis: the stem ends at the first twig; the piece above it is the lower twig's sibling
    assert len(np.unique(thesis.point_segments[twig == 0])) == 3
    with pytest.raises(ValueError, match="bifurcation_rule"):
        segment_thin_structures(points, bifurcation_rule="longest")
