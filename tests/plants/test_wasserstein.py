"""W2 between segments: exact values, and the quantised approximation's error."""

import numpy as np
import ot
import pytest

from otmorph.plants.wasserstein import GroupDistances, wasserstein2
from otmorph.synthetic.plants import PlantModel, synthetic_scan


def test_translation_moves_w2_by_its_length(rng):
    points = rng.normal(size=(150, 3))
    result = wasserstein2(points, points + np.array([3.0, 4.0, 0.0]))
    assert result.exact
    np.testing.assert_allclose(result.distance, 5.0, rtol=1e-12)


def test_exact_agrees_with_pot(rng):
    first, second = rng.normal(size=(90, 3)), rng.normal(size=(120, 3)) + 1.0
    expected = np.sqrt(ot.emd2(np.full(90, 1 / 90), np.full(120, 1 / 120), ot.dist(first, second)))
    np.testing.assert_allclose(wasserstein2(first, second).distance, expected, rtol=1e-12)


def test_quantised_error_is_small_and_within_its_bound():
    model = PlantModel([0.0, 2.0, 3.0, 5.0], preset="ci", seed=1)
    earlier, later = synthetic_scan(model, 2), synthetic_scan(model, 3)
    errors = []
    for part_p, part_q in ((0, 0), (2, 2), (1, 3), (0, 2)):
        first = earlier.points[earlier.true_labels == part_p]
        second = later.points[later.true_labels == part_q]
        exact = wasserstein2(first, second, max_points=5000)
        approximate = wasserstein2(first, second, max_points=200)
        assert exact.exact and not approximate.exact
        error = abs(approximate.distance - exact.distance)
        assert error <= approximate.error_bound
        errors.append(error / exact.distance)
    # measured: at most 0.7 % (0.06 mm on an 8.4 mm distance)
    assert max(errors) < 0.02, errors


def test_group_distances_reuse_each_groups_quantisation_within_the_bound():
    """The matching's cached W2: exact below max_points, else within √3 · cell of the exact."""
    model = PlantModel([0.0, 2.0, 3.0, 5.0], preset="ci", seed=1)
    earlier, later = synthetic_scan(model, 2), synthetic_scan(model, 3)
    groups = GroupDistances((earlier.points, later.points), max_points=200)
    pairs = ((0, 0), (2, 2), (1, 3), (0, 2), (0, 3))
    first_values = []
    for part_p, part_q in pairs:
        indices = (
            np.flatnonzero(earlier.true_labels == part_p),
            np.flatnonzero(later.true_labels == part_q),
        )
        exact = wasserstein2(earlier.points[indices[0]], later.points[indices[1]], 5000)
        cached = groups.distance((part_p, part_q), indices)
        assert exact.exact and not cached.exact
        assert abs(cached.distance - exact.distance) <= cached.error_bound
        assert abs(cached.distance - exact.distance) < 0.02 * exact.distance
        first_values.append(cached.distance)
    measures = len(groups._measures)
    again = [
        groups.distance(
            (p, q),
            (np.flatnonzero(earlier.true_labels == p), np.flatnonzero(later.true_labels == q)),
        ).distance
        for p, q in pairs
    ]
    assert again == first_values and len(groups._measures) == measures  # nothing recomputed
    small = (np.arange(50), np.arange(60))
    np.testing.assert_allclose(
        groups.distance(("a", "b"), small).distance,
        wasserstein2(earlier.points[:50], later.points[:60]).distance,
        rtol=1e-12,
    )


def test_bad_input():
    with pytest.raises(ValueError, match="first: expected a non-empty"):
        wasserstein2(np.zeros((0, 3)), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="finite"):
        wasserstein2(np.full((3, 3), np.nan), np.zeros((3, 3)))
