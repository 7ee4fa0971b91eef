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
