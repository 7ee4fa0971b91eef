"""The synthetic growing plant: determinism, growth, budding, decay, labels, truth."""

import numpy as np
import pytest

from otmorph.synthetic.plants import PLANT_PRESETS, PlantModel, _bezier, synthetic_scan

TIMES = [0.0, 2.0, 3.0, 5.0]


@pytest.fixture(scope="module")
def model():
    return PlantModel(TIMES, preset="ci", seed=1)


@pytest.fixture(scope="module")
def scans(model):
    return [synthetic_scan(model, index, labels="consistent") for index in range(len(TIMES))]


def test_deterministic_by_seed(model, scans):
    again = synthetic_scan(PlantModel(TIMES, preset="ci", seed=1), 2)
    np.testing.assert_array_equal(again.points, scans[2].points)
    other = synthetic_scan(PlantModel(TIMES, preset="ci", seed=2), 2)
    assert other.points.shape != scans[2].points.shape or not np.allclose(
        other.points, scans[2].points
    )


def test_ci_preset_sizes(scans):
    counts = [len(scan.points) for scan in scans]
    assert len(counts) >= 4 and max(counts) <= 5000
    assert len(set(counts)) == len(counts)  # every scan has its own count


def test_large_preset_is_the_thesis_scale():
    model = PlantModel([0.0, 1.0], preset="large", seed=0)
    assert [model.scan_point_count(0), model.scan_point_count(1)] == [77448, 326032]
    assert PLANT_PRESETS["large"].new_branches > PLANT_PRESETS["ci"].new_branches


def test_plant_lengthens_and_thickens(model):
    frames = [model._frames(time) for time in TIMES]
    stem_lengths = [frame[0]["length"] for frame in frames]
    stem_radii = [frame[0]["radius"] for frame in frames]
    assert np.all(np.diff(stem_lengths) > 0) and np.all(np.diff(stem_radii) > 0)
    branch = next(part.label for part in model.parts if part.kind == "branch")
    assert np.all(np.diff([frame[branch]["length"] for frame in frames]) > 0)


def test_new_parts_appear_between_scans(model, scans):
    for earlier, later, start, stop in zip(scans, scans[1:], TIMES, TIMES[1:], strict=False):
        new = set(np.unique(later.true_labels)) - set(np.unique(earlier.true_labels))
        assert new, f"nothing grew between {start} and {stop}"
        for label in new:
            assert start < model.parts[label].birth < stop


def test_hierarchy_is_a_tree_rooted_at_the_stem(model):
    hierarchy = model.hierarchy(TIMES[-1])
    assert hierarchy[0] == -1
    for label, parent in hierarchy.items():
        if label:
            assert parent in hierarchy
    kinds = {part.label: part.kind for part in model.parts}
    assert all(kinds[parent] in ("stem", "branch") for parent in hierarchy.values() if parent >= 0)


def test_decay_loses_one_part_before_the_last_scan():
    model = PlantModel(TIMES, preset="ci", seed=1, decay=True)
    before = set(np.unique(synthetic_scan(model, 2).true_labels))
    after = set(np.unique(synthetic_scan(model, 3).true_labels))
    lost = before - after
    assert len(lost) == 1
    (label,) = lost
    assert model.parts[label].kind == "leaf"
    assert TIMES[2] < model.parts[label].death < TIMES[3]


def test_inconsistent_labels_are_a_per_scan_permutation(model):
    mappings = []
    for index in range(len(TIMES)):
        scan = synthetic_scan(model, index, labels="inconsistent")
        pairs = set(zip(scan.true_labels.tolist(), scan.labels.tolist(), strict=True))
        assert len(pairs) == len({true for true, _ in pairs}) == len({seen for _, seen in pairs})
        mappings.append(dict(pairs))
    assert any(mapping != {label: label for label in mapping} for mapping in mappings)
    assert synthetic_scan(model, 0, labels="none").labels is None


def test_noise_free_samples_lie_on_the_surface(model):
    time = 2.5  # any time, not only scan times
    points, labels = model.surface_samples(time, 3000, rng=4)
    frame = model._frames(time)[0]
    stem = points[labels == 0]
    s = np.linspace(0.0, 1.0, 4001)
    centre = _bezier(frame, s)
    distances = np.linalg.norm(stem[:, None, :] - centre[None, :, :], axis=2)
    nearest = distances.argmin(axis=1)
    radius = frame["radius"] * (1.0 - 0.6 * s[nearest])
    np.testing.assert_allclose(distances.min(axis=1), radius, atol=0.02 * frame["radius"])


def test_scan_noise_and_density_differ_per_scan(model, scans):
    noise = np.concatenate([scan.points - scan.true_points for scan in scans])
    assert abs(noise.std() - model.preset.noise) < 0.05 * model.preset.noise
    shares = []
    for scan in scans:
        azimuth = np.arctan2(scan.true_points[:, 1], scan.true_points[:, 0])
        shares.append(np.histogram(azimuth, bins=4, range=(-np.pi, np.pi))[0] / len(azimuth))
    assert np.ptp(np.array(shares), axis=0).max() > 0.05


@pytest.mark.parametrize(
    ("times", "message"),
    [([0.0], "at least 2"), ([0.0, 1.0, 1.0], "strictly increasing"), ([1.0, np.nan], "finite")],
)
def test_bad_times(times, message):
    with pytest.raises(ValueError, match=message):
        PlantModel(times)
