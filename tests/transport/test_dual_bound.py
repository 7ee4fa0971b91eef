"""The certified lower bound from a potential's c-transforms (weak duality)."""

import numpy as np
import ot
import pytest
from scipy.spatial.distance import cdist

from otmorph.transport import squared_euclidean_lower_bound
from otmorph.transport._dual_bound import _c_transform


def test_the_c_transform_is_the_brute_force_minimum(rng):
    points, others = rng.normal(size=(60, 3)), rng.normal(size=(45, 3))
    potential = rng.normal(size=45)
    brute = np.min(cdist(points, others, "sqeuclidean") - potential[None, :], axis=1)
    np.testing.assert_allclose(_c_transform(points, others, potential), brute, rtol=1e-12)


def test_every_potential_bounds_the_optimum_from_below_and_the_optimal_one_reaches_it(rng):
    x, y = rng.normal(size=(50, 3)), rng.normal(size=(70, 3)) + 0.5
    a, b = rng.random(50), rng.random(70)
    a, b = a / a.sum(), b / b.sum()
    cost = cdist(x, y, "sqeuclidean")
    optimum, log = ot.emd2(a, b, cost, log=True)
    for _ in range(20):
        assert squared_euclidean_lower_bound(x, y, a, b, rng.normal(size=70) * 3) <= optimum
    assert squared_euclidean_lower_bound(x, y, a, b, log["v"]) == pytest.approx(optimum, rel=1e-9)
    # a constant added to the potential moves f and g oppositely: the bound is unchanged
    shifted = squared_euclidean_lower_bound(x, y, a, b, log["v"] + 7.0)
    assert shifted == pytest.approx(optimum, rel=1e-9)


def test_a_potential_of_the_wrong_length_is_refused(rng):
    x, y = rng.normal(size=(5, 3)), rng.normal(size=(6, 3))
    with pytest.raises(ValueError, match=r"potential_y: expected shape \(6,\), received \(5,\)"):
        squared_euclidean_lower_bound(x, y, np.full(5, 0.2), np.full(6, 1 / 6), np.zeros(5))
