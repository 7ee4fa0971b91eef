"""skeleton: auto — the flow agreement and the skeleton it chooses for a sequence."""

import numpy as np
import pytest

from otmorph.plants.correspondence import correspond
from otmorph.plants.evaluate import nearest_distances
from otmorph.plants.global_flow import coarse_global_plan, segment_flow
from otmorph.plants.skeleton_choice import choose_skeleton, flow_agreement
from otmorph.synthetic.organs import organ_scan, organ_truth
from otmorph.synthetic.plants import PlantModel, synthetic_scan
from tests.plants.organ_cases import DENSITY, NOISE, reconstruction, touching_then_apart

SEGMENT = {
    "k": 15,
    "bifurcation_length": 0.15,
    "bifurcation_unit": "height",
    "voxel_fraction": 0.02,
    "min_segment_fraction": 0.01,
    "level_width": 0.04,
    "bifurcation_rule": "main_axis",
}


def test_flow_agreement_is_the_share_one_pairing_of_segments_carries():
    assert flow_agreement(np.diag([0.2, 0.3, 0.5])[[2, 0, 1]]) == pytest.approx(1.0)
    # an even spread over S × S segments: 1 / S
    assert flow_agreement(np.full((4, 4), 3.0)) == pytest.approx(0.25)
    assert flow_agreement(np.full((4, 2), 3.0)) == pytest.approx(0.25)
    # one pairing: a segment split in two on the other date keeps only its larger half
    assert flow_agreement(np.array([[0.3, 0.2, 0.0], [0.0, 0.0, 0.5]])) == pytest.approx(0.8)
    # mass units do not matter
    flow = np.random.default_rng(0).random((3, 5))
    assert flow_agreement(flow) == pytest.approx(flow_agreement(7.0 * flow))
    for bad in (np.zeros((2, 2)), -np.ones((2, 2)), np.ones(3)):
        with pytest.raises(ValueError, match="flow"):
            flow_agreement(bad)


def test_the_segment_flow_holds_the_whole_plan_and_its_marginals():
    rng = np.random.default_rng(1)
    points_p, points_q = rng.random((700, 3)), rng.random((900, 3)) + 0.1
    plan = coarse_global_plan(points_p, points_q, max_points=300)
    assert plan.mass.sum() == pytest.approx(1.0) and (plan.mass > 0).all()
    segments_p, segments_q = rng.integers(0, 4, 700), rng.integers(0, 6, 900)
    flow = segment_flow(plan, segments_p, 4, segments_q, 6)
    assert flow.shape == (4, 6) and flow.sum() == pytest.approx(1.0)
    # each row holds its points' plan mass (uniform on the evenly taken points)
    taken = np.unique(plan.source_points)
    shares = np.bincount(segments_p[taken], minlength=4) / len(taken)
    np.testing.assert_allclose(flow.sum(axis=1), shares, atol=1e-12)
    # another draw takes other points (every 3rd of 700 from the 2nd on)
    other = coarse_global_plan(points_p, points_q, max_points=300, offset=0.5)
    assert not set(np.unique(other.source_points)) & set(taken)
    assert other.mass.sum() == pytest.approx(1.0)
    with pytest.raises(ValueError, match="offset"):
        coarse_global_plan(points_p, points_q, offset=1.0)


def _distances(middle, truth):
    return nearest_distances(middle, truth).mean() + nearest_distances(truth, middle).mean()


def _held_out_errors(points_p, points_q, truth):
    """Per skeleton: the segment-wise animation's distance to the truth at t = 0.5."""
    choice = choose_skeleton([points_p, points_q], "z", SEGMENT)
    errors = {}
    for skeleton, (segmentation_p, segmentation_q) in choice.segmentations.items():
        result = correspond(
            points_p,
            segmentation_p,
            points_q,
            segmentation_q,
            walk_options={"open_junctions": skeleton == "level_sets"},
        )
        middle = reconstruction(
            points_p, segmentation_p, points_q, segmentation_q, result.matches, 0.5
        )
        errors[skeleton] = _distances(middle, truth)
    return choice, errors


def test_touching_leaves_get_level_sets_and_their_animation_is_nearer_the_truth():
    organs = touching_then_apart()
    points_p, _ = organ_scan(organs, 0.0, DENSITY, NOISE, 5)
    points_q, _ = organ_scan(organs, 1.0, DENSITY, NOISE, 6)
    choice, errors = _held_out_errors(points_p, points_q, organ_truth(organs, 0.5, DENSITY))
    assert choice.skeleton == "level_sets", choice.report()
    assert errors["level_sets"] < errors["spanning_tree"], errors
    report = choice.report()
    draws = [report["agreement"][name]["draws"] for name in ("level_sets", "spanning_tree")]
    assert all(mine > theirs for mine, theirs in zip(*draws, strict=True))
    assert len(report["agreement"]["level_sets"]["pairs"]) == 1


def test_a_branching_plant_keeps_its_axes_whole_on_the_spanning_tree():
    model = PlantModel([0.0, 1.5, 3.0], preset="ci", seed=12)
    scans = [synthetic_scan(model, index, labels="none") for index in range(3)]
    choice, errors = _held_out_errors(scans[0].points, scans[2].points, scans[1].true_points)
    assert choice.skeleton == "spanning_tree", choice.report()
    assert errors["spanning_tree"] < errors["level_sets"], errors


def test_a_sequence_needs_two_scans():
    with pytest.raises(ValueError, match="scans"):
        choose_skeleton([np.zeros((10, 3))], "z", SEGMENT)


def test_the_stage_records_a_configured_skeleton_and_auto_needs_an_unlabelled_choice(tmp_path):
    from otmorph.io.artifacts import read_json, write_npz
    from otmorph.stages.plants import choose_sequence_skeleton, resolved_skeleton

    model = PlantModel([0.0, 1.0], preset="ci", seed=4)
    scans = [synthetic_scan(model, index, labels="none").points for index in range(2)]
    aligned = tmp_path / "aligned.npz"
    write_npz(aligned, {f"points_{index:03d}": points for index, points in enumerate(scans)})
    for labels, skeleton, expected in (
        ("none", "level_sets", {"skeleton": "level_sets", "chosen_by": "config"}),
        ("column", "auto", {"skeleton": None, "chosen_by": "labels"}),
    ):
        summary = tmp_path / f"{labels}.json"
        choose_sequence_skeleton(aligned, labels, "z", {**SEGMENT, "skeleton": skeleton}, summary)
        assert read_json(summary) == expected
    automatic = tmp_path / "auto.json"
    choose_sequence_skeleton(aligned, "none", "z", {**SEGMENT, "skeleton": "auto"}, automatic)
    chosen = read_json(automatic)["skeleton"]
    assert resolved_skeleton("auto", automatic) == chosen
    assert resolved_skeleton("level_sets", None) == "level_sets"
    with pytest.raises(ValueError, match=r"segment\.skeleton: auto"):
        resolved_skeleton("auto", None)
    with pytest.raises(ValueError, match=r"column\.json"):
        resolved_skeleton("auto", tmp_path / "column.json")
