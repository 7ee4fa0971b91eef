import numpy as np
import pytest

from otmorph.plants.evaluate import adjusted_rand_index, contingency_table, global_exact_pairs


def test_adjusted_rand_index_properties(rng):
    truth = rng.integers(0, 5, 1000)
    assert adjusted_rand_index(truth, truth) == 1.0
    assert adjusted_rand_index(truth, (truth + 3) * 7) == 1.0  # renaming does not matter
    assert abs(adjusted_rand_index(truth, rng.integers(0, 5, 1000))) < 0.02
    # a known value: two of four points moved
    assert adjusted_rand_index([0, 0, 1, 1], [0, 1, 0, 1]) == pytest.approx(-0.5)
    with pytest.raises(ValueError, match="truth, predicted"):
        adjusted_rand_index(np.zeros(3), np.zeros(4))


def test_nearest_neighbour_statistics_measure_a_known_offset(rng):
    from otmorph.plants.evaluate import nearest_neighbour_statistics

    grid = np.stack(np.meshgrid(*[np.arange(5.0)] * 3), axis=-1).reshape(-1, 3)
    same = nearest_neighbour_statistics(grid, grid.copy())
    assert same["reconstruction_to_reference"] == {"mean": 0.0, "std": 0.0, "max": 0.0}
    shifted = nearest_neighbour_statistics(grid + np.array([0.0, 0.0, 0.2]), grid, scale=0.5)
    for direction in shifted.values():
        assert direction["mean"] == pytest.approx(0.1) and direction["max"] == pytest.approx(0.1)
    with pytest.raises(ValueError, match="scale"):
        nearest_neighbour_statistics(grid, grid, scale=0.0)


def test_contingency_table_counts_points_per_class_pair():
    table = contingency_table(["b", "a", "a", "b", "b"], [7, 7, 3, 3, 3])
    np.testing.assert_array_equal(table, [[1, 1], [2, 1]])  # rows a, b; columns 3, 7
    with pytest.raises(ValueError, match="truth, predicted"):
        contingency_table([1, 2], [1])


def test_the_global_baseline_moves_every_point_and_pairs_a_translation_with_itself(rng):
    points_p = rng.normal(size=(60, 3))
    points_q = points_p[::-1] + np.array([0.01, 0.0, 0.0])
    pairs = global_exact_pairs(points_p, points_q, count=100)
    # all points taken (fewer than count), each P point sent to its own translate
    assert len(pairs) == 60
    np.testing.assert_allclose(pairs.end - pairs.start, np.tile([0.01, 0.0, 0.0], (60, 1)))
    smaller = global_exact_pairs(points_p, rng.normal(size=(90, 3)), count=40)
    assert len(np.unique(smaller.start, axis=0)) == 40 and len(np.unique(smaller.end, axis=0)) == 40
    with pytest.raises(ValueError, match="count"):
        global_exact_pairs(points_p, points_q, count=0)
    with pytest.raises(ValueError, match="points_q"):
        global_exact_pairs(points_p, points_q[:, :2], count=10)


def test_differences_by_match_sum_to_the_difference_and_find_the_match_that_is_off(rng):
    from otmorph.plants.evaluate import differences_by_match, nearest_neighbour_statistics

    # two organs 10 apart; the segment-wise reconstruction has organ 1 (match 4) off by 0.5,
    # the baseline has both in place but organ 0 (match 2) off by 0.2
    organ = rng.normal(size=(300, 3)) * 0.3
    apart, off, slightly_off = np.array([[10.0, 0, 0], [10.0, 0.5, 0], [0, 0.2, 0]])
    reference = np.concatenate([organ, organ + apart])
    segmentwise = np.concatenate([organ[:250], organ[50:] + off])
    matches = np.repeat([2, 4], [250, 250])
    baseline = np.concatenate([organ + slightly_off, organ[::2] + apart])
    found = differences_by_match(segmentwise, matches, baseline, reference, scale=0.5)
    assert [entry["match"] for entry in found] == [2, 4]
    overall = {
        name: nearest_neighbour_statistics(cloud, reference, 0.5)
        for name, cloud in (("segmentwise", segmentwise), ("baseline", baseline))
    }
    for distance in ("reconstruction_to_reference", "reference_to_reconstruction"):
        total = sum(entry[distance]["difference"] for entry in found)
        expected = overall["segmentwise"][distance]["mean"] - overall["baseline"][distance]["mean"]
        assert total == pytest.approx(expected, abs=1e-12)
    organ_0, organ_1 = found
    assert organ_0["reconstruction_to_reference"]["points"] == {"segmentwise": 250, "baseline": 300}
    assert organ_1["reconstruction_to_reference"]["points"] == {"segmentwise": 250, "baseline": 150}
    assert organ_0["reference_to_reconstruction"]["points"] == 300
    # match 4 is where the segment-wise reconstruction loses, match 2 where it wins
    for distance in ("reconstruction_to_reference", "reference_to_reconstruction"):
        assert organ_1[distance]["difference"] > 0 > organ_0[distance]["difference"]
        assert organ_1[distance]["segmentwise"] > organ_1[distance]["baseline"]
    with pytest.raises(ValueError, match="matches"):
        differences_by_match(segmentwise, matches[:3], baseline, reference)
    with pytest.raises(ValueError, match="scale"):
        differences_by_match(segmentwise, matches, baseline, reference, scale=0)
