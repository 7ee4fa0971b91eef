"""The height profile test: which way up a scan stands against its predecessor."""

import warnings

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from otmorph.plants.align import align_pair
from otmorph.plants.height_profile import (
    height_profile,
    profile_distance,
    upright_test,
)
from otmorph.synthetic.organs import Organ, organ_scan
from otmorph.synthetic.plants import PlantModel, synthetic_scan

UP = np.array([0.0, 0.0, 1.0])
UPSIDE_DOWN = np.diag([1.0, -1.0, -1.0])  # half a turn about x


def rising_rosette(seed: int) -> list[Organ]:
    """A short stem under six leaves that rise from flat to about 40° and turn as they grow."""
    rng = np.random.default_rng([seed, 21])
    organs = [Organ("stem", "stem", length=(1.5, 2.5), width=0.3, elevation=(1.57, 1.57))]
    for index in range(6):
        azimuth = 2 * np.pi * index / 6 + rng.normal(0, 0.15)
        organs.append(
            Organ(
                f"leaf{index}",
                "leaf",
                parent="stem",
                attach=0.7 + 0.3 * index / 6,
                length=(rng.uniform(4, 6), rng.uniform(7, 9)),
                width=0.4,
                elevation=(rng.uniform(0.0, 0.15), rng.uniform(0.6, 0.85)),
                azimuth=(azimuth, azimuth + rng.uniform(0.2, 0.4)),
                curvature=0.2,
            )
        )
    return organs


def rosette_pair(seed: int) -> tuple[np.ndarray, np.ndarray]:
    organs = rising_rosette(seed)
    return (
        organ_scan(organs, 0.0, 50, 0.02, seed=10 + seed)[0],
        organ_scan(organs, 1.0, 50, 0.02, seed=20 + seed)[0],
    )


def in_a_pot(points: np.ndarray, seed: int) -> np.ndarray:
    """A cylinder wall and a soil disc under the plant's lowest point."""
    rng = np.random.default_rng(seed)
    height = np.ptp(points[:, 2])
    bottom = points[np.argmin(points[:, 2])]
    angle = rng.uniform(0, 2 * np.pi, 800)
    wall = np.column_stack(
        [0.3 * height * np.cos(angle), 0.3 * height * np.sin(angle), rng.uniform(-0.2, 0, 800)]
    )
    radial = 0.3 * height * np.sqrt(rng.uniform(0, 1, 800))
    angle = rng.uniform(0, 2 * np.pi, 800)
    soil = np.column_stack([radial * np.cos(angle), radial * np.sin(angle), np.zeros(800)])
    wall[:, 2] *= height
    return np.vstack([points, wall + bottom, soil + bottom])


def grown_pairs():
    """(name, earlier, later) in their true relative pose: rosettes, ci plants, each potted too."""
    pairs = [(f"rosette {seed}", *rosette_pair(seed)) for seed in (1, 2, 3)]
    for seed in (3, 4):
        model = PlantModel([0.0, 2.0, 3.0, 5.0], preset="ci", seed=seed)
        pairs.append(
            (f"ci {seed}", synthetic_scan(model, 1).points, synthetic_scan(model, 3).points)
        )
    return pairs + [
        (f"{name} in a pot", in_a_pot(earlier, 1), in_a_pot(later, 2))
        for name, earlier, later in pairs
    ]


def test_profile_is_a_distribution_and_turning_over_reverses_it():
    points = rosette_pair(1)[1]
    profile = height_profile(points, UP)
    assert profile.mass.shape == profile.spread.shape == (10,)
    assert profile.mass.sum() == pytest.approx(1.0)
    assert np.all(profile.mass >= 0) and np.all(profile.spread >= 0)
    turned = height_profile(points @ UPSIDE_DOWN.T, UP)
    # the same slices read backwards (to the points on a slice boundary)
    assert profile_distance(turned, profile.reversed()) < 0.01
    assert profile_distance(profile, profile) == 0.0
    other = height_profile(rosette_pair(2)[0], UP)
    assert profile_distance(profile, other) == pytest.approx(profile_distance(other, profile))


def test_profile_does_not_depend_on_scale_or_place():
    points = rosette_pair(3)[0]
    moved = 7.5 * points + [100.0, -40.0, 3.0]
    first, second = height_profile(points, UP), height_profile(moved, 2 * UP)
    np.testing.assert_allclose(first.mass, second.mass)
    np.testing.assert_allclose(first.spread, second.spread, rtol=1e-9)


GROWN_PAIRS = grown_pairs()


@pytest.mark.parametrize(
    "name, earlier, later", GROWN_PAIRS, ids=[name for name, _, _ in GROWN_PAIRS]
)
def test_true_pose_is_upright_and_its_flip_is_not(name, earlier, later):
    for turn in (0.0, 1.3, 4.0):  # a turn about the up axis keeps the plant upright
        about_up = Rotation.from_rotvec(UP * turn).as_matrix()
        aligned = (later - later.mean(axis=0)) @ about_up.T
        assert upright_test(aligned, earlier, UP).upright, name
        assert not upright_test(aligned @ UPSIDE_DOWN.T, earlier, UP).upright, name


def test_bad_inputs_name_the_parameter():
    points = rosette_pair(1)[0]
    with pytest.raises(ValueError, match="up: expected a non-zero"):
        height_profile(points, np.zeros(3))
    with pytest.raises(ValueError, match="bins: expected ≥ 2"):
        height_profile(points, UP, bins=1)
    with pytest.raises(ValueError, match="second: expected a profile of 10 slices"):
        profile_distance(height_profile(points, UP), height_profile(points, UP, bins=5))


def test_rising_rosette_is_never_accepted_in_a_wrong_pose():
    """Leaves that rose from flat to 40° overlap their predecessor better upside down.

    Without the upright test, 3 of these 6 alignments were accepted 74–157° off;
    the true poses overlap too little (below 0.5) to be accepted, so each now
    stops with the figures, and in one frame the message names the route
    passed over for standing upside down.
    """
    wrong, named = [], 0
    for seed in (2, 3):
        earlier, later = rosette_pair(seed)
        motions = [np.eye(3), *Rotation.random(2, random_state=seed).as_matrix()]
        for rotation in motions:
            moved = later @ rotation.T + [3.0, -2.0, 1.0]
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                result = align_pair(moved, earlier)
            recovered = result.transform[:3, :3] @ rotation
            angle = np.degrees(np.arccos(np.clip((np.trace(recovered) - 1) / 2, -1, 1)))
            if result.accepted and angle > 10.0:
                wrong.append((seed, round(float(angle), 1)))
            if result.accepted:
                assert result.upright.upright
            elif result.passed_over is not None:
                named += 1
                message = " ".join(str(warning.message) for warning in caught)
                assert result.passed_over in message
                assert "stood upside down" in message and "as aligned" in message
    assert not wrong
    assert named >= 1
