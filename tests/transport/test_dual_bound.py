"""The certified lower bound from a potential's c-transforms (weak duality)."""

import numpy as np
import ot
import pytest
from scipy.spatial.distance import cdist

from otmorph.transport import _dual_bound, squared_euclidean_lower_bound
from otmorph.transport._dual_bound import _lifted_neighbours, c_transform, certificate


def test_the_c_transform_is_the_brute_force_minimum(rng):
    points, others = rng.normal(size=(60, 3)), rng.normal(size=(45, 3))
    potential = rng.normal(size=45)
    brute = np.min(cdist(points, others, "sqeuclidean") - potential[None, :], axis=1)
    np.testing.assert_allclose(c_transform(points, others, potential), brute, rtol=1e-12)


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


@pytest.mark.parametrize("curvature", [-3.0, -0.6, 0.0, 0.5, 0.85, 1.4])
def test_the_lifted_query_finds_the_least_reduced_costs_under_scaling_and_shifting_potentials(
    rng, curvature
):
    # potentials of grown (curvature > 0), shrunk (< 0) and moved clouds, plus noise: the
    # quadratic trend the query takes out must leave the order of the pairs unchanged
    points = rng.normal(size=(120, 3)) * 30.0
    others = rng.normal(size=(150, 3)) * 20.0 + 15.0
    potential = curvature * np.sum(others**2, axis=1) + others @ rng.normal(size=3) * 40
    potential += rng.normal(size=150) * 50.0
    reduced = cdist(points, others, "sqeuclidean") - potential[None, :]
    found = _lifted_neighbours(points, others, potential, 3, detrend=True)
    least = np.sort(reduced, axis=1)[:, :3]
    scale = np.abs(reduced).max()
    np.testing.assert_allclose(np.take_along_axis(reduced, found, 1), least, atol=1e-9 * scale)
    brute = reduced.min(axis=1)
    for detrend in (False, True):
        values = c_transform(points, others, potential, detrend)
        np.testing.assert_allclose(values, brute, atol=1e-9 * scale)


@pytest.mark.parametrize("detrend", [False, True])
def test_grouped_columns_give_the_same_least_reduced_costs_and_bound(rng, detrend):
    # three groups as scaled one-hot columns (the crossing price's lift), a potential with a
    # large offset per group: queried apart, the same minima as the brute force
    groups_p, groups_q = rng.integers(0, 3, 90), rng.integers(0, 3, 110)
    lift = 0.7 * np.eye(3)
    x = np.hstack([rng.normal(size=(90, 3)), lift[groups_p]])
    y = np.hstack([rng.normal(size=(110, 3)) + 0.3, lift[groups_q]])
    potential = rng.normal(size=110) + 40.0 * groups_q
    reduced = cdist(x, y, "sqeuclidean") - potential[None, :]
    scale = np.abs(reduced).max()
    values, nearest = c_transform(x, y, potential, detrend, True, grouped_columns=3)
    np.testing.assert_allclose(values, reduced.min(axis=1), atol=1e-12 * scale)
    np.testing.assert_allclose(reduced[np.arange(90), nearest], values, atol=1e-12 * scale)
    found = _lifted_neighbours(x, y, potential, 4, detrend, grouped_columns=3)
    least = np.sort(reduced, axis=1)[:, :4]
    np.testing.assert_allclose(np.take_along_axis(reduced, found, 1), least, atol=1e-12 * scale)
    a, b = np.full(90, 1 / 90), np.full(110, 1 / 110)
    plain = squared_euclidean_lower_bound(x, y, a, b, potential)
    grouped = certificate(x, y, a, b, potential, detrend, grouped_columns=3).lower_bound
    assert grouped == pytest.approx(plain, rel=1e-12)
    assert grouped <= ot.emd2(a, b, cdist(x, y, "sqeuclidean")) * (1 + 1e-12)


@pytest.mark.parametrize("detrend", [False, True])
@pytest.mark.parametrize("count", [1, 3])
def test_a_point_s_own_group_first_prunes_the_others_and_keeps_the_minima(rng, detrend, count):
    # a lift wide against the clouds (most points' own group wins, so the other groups are
    # queried for few values), a group smaller than count, points of no group at all
    groups_p = rng.integers(0, 4, 300)
    groups_q = np.concatenate([rng.integers(0, 3, 247), [3, 3, 3]])[:250]
    groups_q[-2:] = 3  # group 3: two points
    lift = np.vstack([3.0 * np.eye(4), np.zeros((1, 4))])  # row 4: no group's code
    groups_p[:10] = 4
    x = np.hstack([rng.normal(size=(300, 3)), lift[groups_p]])
    y = np.hstack([1.2 * rng.normal(size=(250, 3)) + 0.2, lift[groups_q]])
    potential = 0.3 * np.sum(y[:, :3] ** 2, axis=1) + rng.normal(0, 0.1, 250) + groups_q
    reduced = cdist(x, y, "sqeuclidean") - potential[None, :]
    scale = np.abs(reduced).max()
    found = _lifted_neighbours(x, y, potential, count, detrend, grouped_columns=4)
    least = np.sort(reduced, axis=1)[:, :count]
    np.testing.assert_allclose(np.take_along_axis(reduced, found, 1), least, atol=1e-12 * scale)
    assert (np.diff(np.take_along_axis(reduced, found, 1), axis=1) >= -1e-12 * scale).all()


@pytest.mark.parametrize("detrend", [False, True])
@pytest.mark.parametrize("count", [1, 4])
def test_spatial_blocks_give_the_least_reduced_costs_of_one_tree(rng, monkeypatch, detrend, count):
    # a transport-like potential (a bent map: no one quadratic trend fits it) over others in
    # blocks of at most 37 points, one block smaller than count, queries beyond every block
    others = np.vstack([rng.normal(size=(600, 3)) * [40.0, 10.0, 5.0], [[0.0, 0.0, 0.0]] * 2])
    points = rng.normal(size=(400, 3)) * [50.0, 14.0, 8.0] + 3.0
    potential = 0.4 * np.sum(others**2, axis=1) + 30.0 * np.sin(others[:, 0] / 15.0) * others[:, 1]
    potential += rng.normal(0, 5.0, len(others))
    reduced = cdist(points, others, "sqeuclidean") - potential[None, :]
    scale = np.abs(reduced).max()
    monkeypatch.setattr(_dual_bound, "BLOCK_POINTS", 37)
    blocked = _dual_bound.lifted_tree(others, potential, detrend)
    assert isinstance(blocked, _dual_bound._BlockedLiftedTree)
    sizes = sorted(len(block) for block in blocked.blocks)
    assert sizes[-1] <= 37 and sum(sizes) == len(others)
    assert np.array_equal(np.sort(np.concatenate(blocked.blocks)), np.arange(len(others)))
    found = _lifted_neighbours(points, others, potential, count, detrend)
    least = np.sort(reduced, axis=1)[:, :count]
    np.testing.assert_allclose(np.take_along_axis(reduced, found, 1), least, atol=1e-12 * scale)
    values = c_transform(points, others, potential, detrend)
    np.testing.assert_allclose(values, reduced.min(axis=1), atol=1e-12 * scale)
    # with a bound below: the values not above it are found, the rest may be missing
    below = np.median(reduced, axis=1) - 0.9 * (np.median(reduced, axis=1) - reduced.min(axis=1))
    values, nearest = blocked.least(points, count, below)
    sure = least <= below[:, None]
    np.testing.assert_allclose(values[sure], least[sure], atol=1e-12 * scale)
    hit = nearest < len(others)
    np.testing.assert_allclose(
        values[hit], np.take_along_axis(reduced, np.where(hit, nearest, 0), 1)[hit],
        atol=1e-12 * scale,
    )  # fmt: skip


def test_blocks_and_one_tree_give_the_same_bound_on_a_grouped_problem(rng, monkeypatch):
    groups_p, groups_q = rng.integers(0, 3, 500), rng.integers(0, 3, 700)
    lift = 2.0 * np.eye(3)
    x = np.hstack([rng.normal(size=(500, 3)) * 10.0, lift[groups_p]])
    y = np.hstack([rng.normal(size=(700, 3)) * 12.0 + 1.0, lift[groups_q]])
    a, b = np.full(500, 1 / 500), np.full(700, 1 / 700)
    potential = 0.2 * np.sum(y[:, :3] ** 2, axis=1) + rng.normal(0, 2.0, 700) + 9.0 * groups_q
    whole = certificate(x, y, a, b, potential, True, grouped_columns=3).lower_bound
    monkeypatch.setattr(_dual_bound, "BLOCK_POINTS", 50)
    blocked = certificate(x, y, a, b, potential, True, grouped_columns=3).lower_bound
    assert blocked == pytest.approx(whole, rel=1e-12)
    assert blocked <= ot.emd2(a, b, cdist(x, y, "sqeuclidean")) * (1 + 1e-12)
