"""Candidate matchings chosen by the motion they imply; the failure modes of the walk alone."""

import itertools

import numpy as np
import pytest

import otmorph.plants.correspondence as correspondence_module
from otmorph.io.segmentation import segmentation_arrays, segmentation_from_arrays
from otmorph.plants.correspondence import MatchingCost, correspond
from otmorph.plants.evaluate import global_exact_pairs, nearest_distances
from otmorph.plants.interpolate import interpolate
from otmorph.plants.match import match_segments
from otmorph.plants.segment import (
    Segmentation,
    hierarchy_from_labels,
    segment_thin_structures,
)
from otmorph.synthetic.plants import PlantModel, synthetic_scan
from tests.plants.organ_cases import (
    drooping_below_base,
    labelled_pair,
    pair_names,
    reconstruction,
    touching_then_apart,
)
from tests.plants.wide_leaves import seedling, two_wide_leaves

LABELLED = {"merge": False, "rescue_factor": 0.0}


def _complete(matches, segmentation_p, segmentation_q):
    sources = sorted(s for m in matches if m.kind in ("matched", "decay") for s in m.source)
    targets = sorted(t for m in matches if m.kind in ("matched", "growth") for t in m.target)
    return sources == list(range(segmentation_p.count)) and targets == list(
        range(segmentation_q.count)
    )


def _all_pairs_true(names):
    return all(p == q for p, q in names["matched"]) and not names["growth"] and not names["decay"]


def test_a_drooping_old_leaf_that_became_the_lowest_part_does_not_wreck_the_matching():
    (points_p, segmentation_p), (points_q, segmentation_q) = labelled_pair(drooping_below_base(), 3)
    # the failure: the roots (lowest parts) differ, and the walk pairs them
    assert segmentation_p.label_names[segmentation_p.root] == "base"
    assert segmentation_q.label_names[segmentation_q.root] == "old"
    walk = match_segments(
        points_p, segmentation_p, points_q, segmentation_q, merge=False, rescue_factor=0.0
    )
    assert not _all_pairs_true(pair_names(walk, segmentation_p, segmentation_q))
    result = correspond(points_p, segmentation_p, points_q, segmentation_q, walk_options=LABELLED)
    assert result.chosen == "assignment"
    assert result.scores["assignment"]["cost"] < result.scores["walk"]["cost"]
    assert _all_pairs_true(pair_names(result.matches, segmentation_p, segmentation_q))
    assert _complete(result.matches, segmentation_p, segmentation_q)


def test_a_leaf_that_touched_another_is_paired_with_itself_when_it_hangs_elsewhere():
    (points_p, segmentation_p), (points_q, segmentation_q) = labelled_pair(touching_then_apart(), 3)
    names_p, names_q = segmentation_p.label_names, segmentation_q.label_names
    c_p, c_q = names_p.index("C"), names_q.index("C")
    # the failure: C hangs from A on the first date, from the stem on the second
    assert names_p[segmentation_p.parents[c_p]] == "A"
    assert names_q[segmentation_q.parents[c_q]] == "stem"
    walk = match_segments(
        points_p, segmentation_p, points_q, segmentation_q, merge=False, rescue_factor=0.0
    )
    walk_names = pair_names(walk, segmentation_p, segmentation_q)
    assert (["C"], []) in walk_names["decay"] and ([], ["C"]) in walk_names["growth"]
    result = correspond(points_p, segmentation_p, points_q, segmentation_q, walk_options=LABELLED)
    assert _all_pairs_true(pair_names(result.matches, segmentation_p, segmentation_q))


def test_parts_named_alike_are_matched_by_name_whatever_their_numbers():
    # sorted file names put R10 between R1 and R2: every later part gets another number
    rng = np.random.default_rng(4)
    names_p = ["R0", "R1", "R2", "R3"]
    names_q = sorted(["R0", "R1", "R10", "R2", "R3"])
    centres = {name: np.array([3.0 * i, 0.0, i]) for i, name in enumerate(["R0", "R1", "R2", "R3"])}
    centres["R10"] = np.array([1.5, 3.0, 5.0])

    def scan(names):
        points = np.concatenate([centres[n] + rng.normal(0, 0.3, (60, 3)) for n in names])
        codes = np.repeat(np.arange(len(names)), 60)
        return points, hierarchy_from_labels(points, codes, names=names, root="R2")

    (points_p, segmentation_p), (points_q, segmentation_q) = scan(names_p), scan(names_q)
    assert segmentation_p.label_names[segmentation_p.root] == "R2"
    assert segmentation_q.label_names[segmentation_q.root] == "R2"
    # names survive the artifact
    again = segmentation_from_arrays(segmentation_arrays(segmentation_q))
    assert again.label_names == segmentation_q.label_names
    result = correspond(
        points_p, segmentation_p, points_q, segmentation_q, by="labels", walk_options=LABELLED
    )
    names = pair_names(result.matches, segmentation_p, segmentation_q)
    assert sorted(names["matched"]) == [([n], [n]) for n in names_p]
    assert names["growth"] == [([], ["R10"])]
    assert result.chosen == "labels"
    # numbers alone (the old behaviour: the index in sorted file names) pair R2 with R10
    numbered = match_segments(
        points_p,
        hierarchy_from_labels(points_p, segmentation_p.point_segments),
        points_q,
        hierarchy_from_labels(points_q, segmentation_q.point_segments),
        by="labels",
        merge=False,
    )
    pairs = {m.source: m.target for m in numbered if m.kind == "matched"}
    assert names_p[2] == "R2" and names_q[pairs[(2,)][0]] == "R10"


def test_a_root_label_that_no_part_has_is_refused_by_name():
    points = np.random.default_rng(0).normal(size=(40, 3))
    with pytest.raises(ValueError, match=r"root: expected the name of a label.*'R9'"):
        hierarchy_from_labels(points, np.repeat([0, 1], 20), names=["R1", "R2"], root="R9")
    with pytest.raises(ValueError, match="names: expected a name for every label value"):
        hierarchy_from_labels(points, np.repeat([0, 3], 20), names=["R1", "R2"])


def test_wide_leaves_cut_into_strips_are_reconstructed_better_than_by_the_walk():
    # two wide blades that turn by 0.5 rad and grow by half while the plant is scanned
    points_p, _ = seedling(1, two_wide_leaves(turn=0.0, grown=1.0))
    points_q, _ = seedling(2, two_wide_leaves(turn=0.5, grown=1.5))
    truth, _ = seedling(3, two_wide_leaves(turn=0.25, grown=1.25))
    segmentations = [
        segment_thin_structures(p, voxel_fraction=0.02, min_segment_fraction=0.01)
        for p in (points_p, points_q)
    ]
    assert min(s.count for s in segmentations) > 3  # the blades are cut into strips
    walk = match_segments(points_p, segmentations[0], points_q, segmentations[1])
    result = correspond(points_p, segmentations[0], points_q, segmentations[1])
    assert result.chosen != "walk"
    errors = {}
    for name, matches in (("walk", walk), ("chosen", result.matches)):
        middle = reconstruction(
            points_p, segmentations[0], points_q, segmentations[1], matches, 0.5
        )
        errors[name] = (
            nearest_distances(middle, truth).mean(),
            nearest_distances(truth, middle).mean(),
        )
    assert errors["chosen"][0] < errors["walk"][0]
    assert errors["chosen"][1] < errors["walk"][1]


@pytest.mark.parametrize("seed", [12, 15])
def test_segments_along_axes_beat_one_global_transport_where_the_thesis_cut_does_not(seed):
    """A branching plant whose stem lengthens and grows new branches, scans 0 and 2 of 3.

    The thesis cut ends the stem at every junction, and the junctions move up the
    lengthening stem, so the stem pieces of two dates are not the same pieces: the
    segment-wise animation is farther from the held-out truth than one global
    transport. Whole axes are the same on both dates. (Over seeds 11-18 the axes
    beat the global transport on both distances in 5 of 8 plants, the thesis cut in 2.)
    """
    model = PlantModel([0.0, 1.5, 3.0], preset="ci", seed=seed)
    scans = [synthetic_scan(model, index, labels="none") for index in range(3)]
    points_p, points_q, truth = scans[0].points, scans[2].points, scans[1].true_points

    def distances(middle):
        return nearest_distances(middle, truth).mean(), nearest_distances(truth, middle).mean()

    baseline = distances(interpolate(global_exact_pairs(points_p, points_q, 2000), 0.5))
    errors = {}
    for rule in ("main_axis", "thesis"):
        segmentations = [
            segment_thin_structures(points, bifurcation_rule=rule)
            for points in (points_p, points_q)
        ]
        result = correspond(points_p, segmentations[0], points_q, segmentations[1])
        errors[rule] = distances(
            reconstruction(
                points_p, segmentations[0], points_q, segmentations[1], result.matches, 0.5
            )
        )
    assert errors["main_axis"][0] < baseline[0] and errors["main_axis"][1] < baseline[1], errors
    assert not (errors["thesis"][0] < baseline[0] and errors["thesis"][1] < baseline[1]), errors


def test_the_criterion_of_a_scan_against_itself_is_zero_and_growth_costs_more_than_staying():
    (points, segmentation), _ = labelled_pair(drooping_below_base(), 5)
    scorer = MatchingCost(points, segmentation, points, segmentation)
    identity = [
        match
        for match in correspond(
            points, segmentation, points, segmentation, walk_options=LABELLED
        ).matches
    ]
    score = scorer.score(identity)
    assert score["transport"] == pytest.approx(0.0, abs=1e-12)
    assert score["growth"] == score["decay"] == 0.0
    # growing a part from the other scan's nearest points costs more than keeping it
    assert scorer.virtual(1, (0,))[0] > scorer.matched_cost((0,), (0,))
    masses = [scorer.mass(0, (s,)) for s in range(segmentation.count)]
    assert sum(masses) == pytest.approx(1.0, rel=0.05)  # cells of one grid, shared borders


def test_one_matching_in_any_order_costs_the_same_to_the_last_bit():
    # so two candidates that found the same matching tie exactly, and the earlier one wins
    (points_p, segmentation_p), (points_q, segmentation_q) = labelled_pair(touching_then_apart(), 3)
    scorer = MatchingCost(points_p, segmentation_p, points_q, segmentation_q)
    matches = correspond(
        points_p, segmentation_p, points_q, segmentation_q, walk_options=LABELLED
    ).matches
    assert len(matches) >= 4
    costs = {scorer.score(order)["cost"] for order in itertools.permutations(matches)}
    assert len(costs) == 1


def test_both_scans_weigh_surface_in_one_unit_so_an_unchanged_part_keeps_its_mass():
    (points, segmentation), _ = labelled_pair(drooping_below_base(), 5)
    # Q: the same plant and a new part as large as its first segment, far off
    new_part = points[segmentation.point_segments == 0] + np.array([0.0, 5.0, 0.0])
    points_q = np.concatenate([points, new_part])
    segmentation_q = Segmentation(
        np.concatenate([segmentation.point_segments, np.full(len(new_part), segmentation.count)]),
        np.append(segmentation.parents, segmentation.root),
        segmentation.root,
        segmentation.virtual_root,
        np.append(segmentation.source_labels, -1),
    )
    scorer = MatchingCost(points, segmentation, points_q, segmentation_q)
    for part in range(segmentation.count):
        # per-scan shares would make every old part of Q smaller than itself in P
        assert scorer.mass(1, (part,)) == scorer.mass(0, (part,)) > 0
    assert scorer.mass(1, (segmentation.count,)) == pytest.approx(scorer.mass(0, (0,)), rel=0.05)
    assert scorer.matched_cost((0,), (0,)) == pytest.approx(0.0, abs=1e-12)


def test_a_pair_far_costlier_than_one_global_transport_falls_back_to_it(monkeypatch):
    (points_p, segmentation_p), (points_q, segmentation_q) = labelled_pair(drooping_below_base(), 3)
    monkeypatch.setattr(correspondence_module, "GLOBAL_FALLBACK_RATIO", 1e-6)
    result = correspond(points_p, segmentation_p, points_q, segmentation_q, walk_options=LABELLED)
    assert result.fallback and result.chosen == "global"
    assert len(result.matches) == 1
    assert result.matches[0].source == tuple(range(segmentation_p.count))
    assert result.matches[0].target == tuple(range(segmentation_q.count))
    report = result.report()
    assert report["fell_back_to_global"] and report["ratio_to_global"] == result.ratio > 1e-6


def test_bad_arguments_are_refused_by_name():
    (points_p, segmentation_p), (points_q, segmentation_q) = labelled_pair(drooping_below_base(), 3)
    with pytest.raises(ValueError, match="by: expected"):
        correspond(points_p, segmentation_p, points_q, segmentation_q, by="size")
    with pytest.raises(ValueError, match="candidates: expected"):
        correspond(points_p, segmentation_p, points_q, segmentation_q, candidates=("guess",))
    with pytest.raises(ValueError, match="growth_points: expected"):
        correspond(points_p, segmentation_p, points_q, segmentation_q, growth_points=0)
    with pytest.raises(ValueError, match="points_q: expected"):
        MatchingCost(points_p, segmentation_p, points_q[:-1], segmentation_q)
