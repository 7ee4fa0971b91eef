import numpy as np
import pytest

from otmorph.plants.evaluate import adjusted_rand_index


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
