"""Coarse alignment: recovery of known rigid motions, rejection, reproducibility."""

import warnings

import numpy as np
import pytest

from otmorph.errors import NumericalWarning
from otmorph.plants.align import align_pair, apply_transform, base_anchor, local_origin
from otmorph.synthetic.organs import Organ, organ_scan
from otmorph.synthetic.plants import PlantModel, synthetic_scan

TIMES = [0.0, 2.0, 3.0, 5.0]


def _turn(degrees):
    angle = np.radians(degrees)
    return np.array(
        [[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1.0]]
    )


def _rotation_error_deg(rotation):
    return np.degrees(np.arccos(np.clip((np.trace(rotation) - 1) / 2, -1, 1)))


@pytest.fixture(scope="module")
def model():
    return PlantModel(TIMES, preset="ci", seed=1)


@pytest.mark.parametrize("degrees", [35.0, 170.0, -100.0])
def test_recovers_a_far_rigid_motion_of_the_same_plant(model, degrees):
    target = synthetic_scan(model, 2).points
    other = PlantModel(TIMES, preset="ci", seed=1)  # same plant, a second sampling
    source = synthetic_scan(other, 2).points[::2] + np.random.default_rng(1).normal(
        0, 0.3, (len(target[::2]), 3)
    )
    moved = source @ _turn(degrees).T + [2000.0, -1500.0, 300.0]  # metres away, turned
    result = align_pair(moved, target)
    assert result.accepted
    back = apply_transform(moved, result.transform)
    assert _rotation_error_deg(result.transform[:3, :3] @ _turn(degrees)) < 0.5
    assert np.linalg.norm(back - source, axis=1).mean() < 0.5  # mm, noise is 0.3


def test_growth_between_scans_still_aligns_coarsely(model):
    earlier, later = synthetic_scan(model, 1).points, synthetic_scan(model, 2).points
    moved = later @ _turn(60).T + [800.0, 900.0, 0.0]
    result = align_pair(moved, earlier)
    assert result.accepted and result.fitness > 0.7  # the new parts have no correspondence
    assert _rotation_error_deg(result.transform[:3, :3] @ _turn(60)) < 5.0
    offset = apply_transform(moved, result.transform) - later
    assert np.linalg.norm(offset, axis=1).mean() < 5.0  # mm, on a 100 mm plant


def test_transform_is_reproducible_bit_for_bit(model):
    source = synthetic_scan(model, 2).points @ _turn(20).T + [100.0, 0, 0]
    target = synthetic_scan(model, 1).points
    first, second = align_pair(source, target), align_pair(source, target)
    assert first.transform.tobytes() == second.transform.tobytes()


def test_divergent_result_is_rejected_with_figures(model):
    target = synthetic_scan(model, 1).points
    blob = np.random.default_rng(0).normal(size=(500, 3)) * 30.0 + [0, 0, 50]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = align_pair(blob, target)
    assert not result.accepted
    messages = [str(w.message) for w in caught if issubclass(w.category, NumericalWarning)]
    assert messages and "ICP rejected on every route (up-axis turns, global search)" in messages[0]
    assert "fitness" in messages[0] and "coverage" in messages[0] and "RMSE" in messages[0]
    # the fallback moves the blob's base onto the plant's base (same band for both)
    band = 0.05 * np.ptp(target[:, 2])
    np.testing.assert_allclose(
        base_anchor(apply_transform(blob, result.transform), "z", band),
        base_anchor(target, "z", band),
        atol=1e-9,
    )


def test_a_scan_in_other_units_is_rejected_not_crashed(model):
    # 1000× larger: ICP's result matches fewer than 3 points, so no Kabsch refit runs and
    # the transform open3d returned (read-only) is what gets its base shifted
    target = synthetic_scan(model, 1).points
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = align_pair(target * 1000.0, target)
    assert not result.accepted
    assert any(issubclass(w.category, NumericalWarning) for w in caught)
    assert np.isfinite(result.transform).all()


def test_bad_input():
    with pytest.raises(ValueError, match=r"source: expected a non-empty \(n ≥ 3, 3\)"):
        align_pair(np.zeros((2, 3)), np.zeros((10, 3)))


@pytest.mark.parametrize(
    ("low", "high", "origin"),
    [
        ([-0.3, -0.4, 0.0], [0.3, 0.2, 1.2], [0.0, 0.0, 0.0]),  # around zero: nothing moves
        (
            [512345.03, 5412345.51, 210.09],
            [512345.43, 5412345.91, 210.59],
            [512345.2, 5412345.7, 210.3],
        ),
        ([0.1, 0.2, 0.0], [0.101, 0.2015, 0.002], [0.1, 0.2, 0.001]),  # a 2.6 mm plant
        ([-7.8, -16.1, 0.1], [47.2, 9.7, 75.5], [10.0, 0.0, 30.0]),
    ],
)
def test_local_origin_is_round_and_near_the_plant(low, high, origin):
    points = np.array([low, high])
    found = local_origin(points)
    np.testing.assert_allclose(found, origin, rtol=0, atol=1e-9)
    diagonal = np.linalg.norm(np.subtract(high, low))
    assert np.all(np.abs(points - found) <= 1.5 * diagonal)
    assert not np.any(np.signbit(found) & (found == 0))  # no negative zeros in artifacts


def _motions(count, seed):
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(seed)
    rotations = Rotation.random(count, random_state=rng).as_matrix()
    return [(rotation, rng.normal(0.0, 500.0, 3)) for rotation in rotations]  # mm


# Measured 16 of 16 within 2.3° and 1.7 mm (plants about 100 mm tall); the test allows one miss.
RANDOM_MOTION_CASES = [(seed, pair) for seed in (1, 2, 3, 4) for pair in ((1, 2), (2, 3))]


def test_random_rigid_motions_with_growth_are_undone():
    recovered = []
    for case, (seed, (earlier_index, later_index)) in enumerate(RANDOM_MOTION_CASES):
        plant = PlantModel(TIMES, preset="ci", seed=seed)
        earlier = synthetic_scan(plant, earlier_index).points
        later = synthetic_scan(plant, later_index).points  # grown: new organs, longer ones
        for rotation, shift in _motions(2, seed=100 + case):
            result = align_pair(later @ rotation.T + shift, earlier)
            angle = _rotation_error_deg(result.transform[:3, :3] @ rotation)
            back = apply_transform(later @ rotation.T + shift, result.transform)
            offset = np.linalg.norm(back - later, axis=1).mean()
            recovered.append(result.accepted and angle < 3.0 and offset < 3.0)
    assert sum(recovered) >= len(recovered) - 1, recovered


def test_a_tilted_turn_is_found_by_the_global_search(model):
    # the case: 120° about a tilted axis and 0.7 m away; the up-axis turns cannot
    earlier, later = synthetic_scan(model, 1).points, synthetic_scan(model, 2).points
    axis = np.array([1.0, 0.5, 1.0]) / 1.5
    from scipy.spatial.transform import Rotation

    rotation = Rotation.from_rotvec(axis * np.radians(120)).as_matrix()
    moved = later @ rotation.T + [500.0, 400.0, 300.0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NumericalWarning)  # the turns alone are rejected
        turns_only = align_pair(moved, earlier, global_search=False)
    result = align_pair(moved, earlier)
    assert result.accepted and result.route == "global search"
    assert _rotation_error_deg(result.transform[:3, :3] @ rotation) < 3.0
    assert _rotation_error_deg(turns_only.transform[:3, :3] @ rotation) > 30.0
    assert result.starts > turns_only.starts == 8


def test_scans_in_one_frame_keep_the_up_axis_route(model):
    earlier, later = synthetic_scan(model, 1).points, synthetic_scan(model, 2).points
    result = align_pair(later @ _turn(45).T + [100.0, 0.0, 0.0], earlier)
    assert result.accepted and result.route == "up-axis turns"  # the global search ties
    assert _rotation_error_deg(result.transform[:3, :3] @ _turn(45)) < 3.0


def _swinging_seedling(seed: int) -> list[Organ]:
    """A seedling whose two cotyledons swing about the stem from t = 0 to 1, a leaf unfolding."""
    rng = np.random.default_rng([seed, 21])
    organs = [Organ("stem", "stem", length=(3.0, 3.6), width=0.25, elevation=(1.45, 1.5))]
    azimuth = rng.uniform(0, 2 * np.pi)
    swing = rng.uniform(0.8, 1.4) * rng.choice([-1, 1])
    for index, (start, turn) in enumerate(((azimuth, swing), (azimuth + np.pi, -0.3 * swing))):
        elevation = (rng.uniform(0.0, 0.3), rng.uniform(-0.3, 0.5))
        organs.append(
            Organ(
                f"cotyledon{index}",
                "leaf",
                parent="stem",
                attach=1.0,
                length=(4.5, 5.2),
                width=0.35,
                elevation=elevation,
                azimuth=(start, start + turn),
                curvature=0.25,
            )
        )
    organs.append(
        Organ(
            "leaf",
            "leaf",
            parent="stem",
            length=(0.0, 3.0),
            elevation=(0.9, 0.9),
            azimuth=(azimuth + np.pi / 2,) * 2,
            birth=0.2,
        )
    )
    return organs


# Without the base rule these were accepted 74° and 145° off (global search, tilted axes);
# seeds 1, 2 and 8 of 0-11 stay 27-178° off, turned about the stem, which the rule allows.
@pytest.mark.parametrize("seed", [4, 6])
def test_scans_sharing_a_frame_keep_it_where_the_fit_tilts_the_plant(seed):
    organs = _swinging_seedling(seed)
    earlier = organ_scan(organs, 0.0, 60, 0.02, seed=1)[0]
    later = organ_scan(organs, 1.0, 60, 0.02, seed=2)[0]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = align_pair(later, earlier)
    assert result.accepted and result.route == "given frame"
    np.testing.assert_array_equal(result.transform, np.eye(4))
    message = " ".join(str(w.message) for w in caught if issubclass(w.category, NumericalWarning))
    assert "kept the given frame" in message and "align: none" in message


def test_a_turn_about_the_base_is_still_found(model):
    # one set-up, the pot turned on its spot: the bases lie together, the turn is real
    earlier, later = synthetic_scan(model, 1).points, synthetic_scan(model, 2).points
    base = base_anchor(later, "z")
    turned = (later - base) @ _turn(90).T + base
    result = align_pair(turned, earlier)
    assert result.accepted and result.route != "given frame"
    assert _rotation_error_deg(result.transform[:3, :3] @ _turn(90)) < 3.0


def test_no_rigid_motion_lays_a_ball_on_a_plant(model):
    plant = synthetic_scan(model, 2).points
    ball = np.random.default_rng(3).normal(size=(2000, 3))
    ball = 50.0 * ball / np.linalg.norm(ball, axis=1, keepdims=True) + [0, 0, 50]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = align_pair(ball, plant)
    assert not result.accepted
    assert 0.5 * (result.fitness + result.coverage) < 0.5
    assert any("ICP rejected on every route" in str(w.message) for w in caught)
