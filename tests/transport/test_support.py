"""The sparse kNN support (thesis §4.3.4): its edges, costs and the feasibility staircase."""

import numpy as np
import ot
import pytest
from scipy.spatial.distance import cdist

from otmorph.transport import knn_support, support_is_feasible
from otmorph.transport._support import morton_north_west_corner, morton_order, with_pairs


def _brute_neighbours(x, y, k):
    return np.argsort(cdist(x, y, "sqeuclidean"), axis=1, kind="stable")[:, :k]


@pytest.mark.parametrize(("n", "m", "k"), [(40, 55, 5), (30, 12, 15), (7, 9, 1)])
def test_support_is_the_union_of_both_knn_graphs_with_true_costs(rng, n, m, k):
    x, y = rng.normal(size=(n, 3)), rng.normal(size=(m, 3))
    support = knn_support(x, y, k=k, make_feasible=False)
    edges = set(zip(support.rows.tolist(), support.columns.tolist(), strict=True))
    expected = {(i, j) for i, row in enumerate(_brute_neighbours(x, y, min(k, m))) for j in row}
    expected |= {(i, j) for j, row in enumerate(_brute_neighbours(y, x, min(k, n))) for i in row}
    assert edges == expected and support.knn_edges == len(edges) and support.added_edges == 0
    keys = support.rows * m + support.columns
    assert np.all(np.diff(keys) > 0)  # sorted by (i, j), each pair once
    np.testing.assert_allclose(
        support.costs, np.sum((x[support.rows] - y[support.columns]) ** 2, axis=1), rtol=1e-14
    )
    euclidean = knn_support(x, y, k=k, make_feasible=False, cost="euclidean")
    np.testing.assert_allclose(euclidean.costs, np.sqrt(support.costs), rtol=1e-14)


def test_the_staircase_is_a_plan_and_makes_an_infeasible_support_feasible(rng):
    # two clusters in P of 30 and 10 points, in Q of 10 and 30: every kNN edge stays inside
    # its cluster, so 20 units of mass have nowhere to go
    x = np.concatenate([rng.normal(0, 0.1, (30, 3)), rng.normal(10, 0.1, (10, 3))])
    y = np.concatenate([rng.normal(0, 0.1, (10, 3)), rng.normal(10, 0.1, (30, 3))])
    a = b = np.full(40, 1 / 40)
    raw = knn_support(x, y, k=5, make_feasible=False)
    assert support_is_feasible(raw, a, b) is False
    feasible = knn_support(x, y, k=5)
    assert support_is_feasible(feasible, a, b) is True
    assert 0 < feasible.added_edges <= len(x) + len(y) - 1
    # the added edges alone carry a plan with both marginals (a north-west corner)
    rows, columns, masses = morton_north_west_corner(x, y, a, b)
    plan = ot.emd(a, b, np.where(_mask(rows, columns, 40, 40), 0.0, 1.0))
    np.testing.assert_allclose(plan[~_mask(rows, columns, 40, 40)], 0.0, atol=1e-15)
    # and its masses are that plan: every marginal met, nothing negative
    assert masses.min() >= 0
    np.testing.assert_allclose(np.bincount(rows, masses, 40), a, atol=1e-15)
    np.testing.assert_allclose(np.bincount(columns, masses, 40), b, atol=1e-15)


def _mask(rows, columns, n, m):
    mask = np.zeros((n, m), dtype=bool)
    mask[rows, columns] = True
    return mask


def test_feasibility_is_claimed_only_where_it_was_checked(rng):
    x, y = rng.normal(size=(10, 3)), rng.normal(size=(12, 3))
    support = knn_support(x, y, k=3)
    weights = rng.random(10)
    assert support_is_feasible(support, weights / weights.sum(), np.full(12, 1 / 12)) is None


def test_guide_positions_choose_the_neighbours_but_not_the_costs(rng):
    x, y, guide = (rng.normal(size=(25, 3)) for _ in range(3))
    guided = knn_support(x, y, k=3, make_feasible=False, guide=guide)
    by_guide = knn_support(guide, y, k=3, make_feasible=False)
    np.testing.assert_array_equal(guided.rows, by_guide.rows)
    np.testing.assert_array_equal(guided.columns, by_guide.columns)
    np.testing.assert_allclose(
        guided.costs, np.sum((x[guided.rows] - y[guided.columns]) ** 2, axis=1), rtol=1e-14
    )
    with pytest.raises(ValueError, match=r"guide: expected shape \(25, 3\)"):
        knn_support(x, y, guide=x[:, :2])
    with pytest.raises(ValueError, match="k: expected ≥ 1"):
        knn_support(x, y, k=0)


def test_morton_order_is_a_permutation_that_keeps_near_points_near(rng):
    points = rng.random((500, 3))
    order = morton_order(points, points.min(axis=0), points.max(axis=0))
    assert sorted(order.tolist()) == list(range(500))
    steps = np.linalg.norm(np.diff(points[order], axis=0), axis=1)
    shuffled = np.linalg.norm(np.diff(points, axis=0), axis=1)
    assert np.median(steps) < 0.5 * np.median(shuffled)


@pytest.mark.parametrize("dimensions", [3, 8, 40])
def test_morton_order_sorts_by_every_axis_whatever_the_dimension(rng, dimensions):
    """The 64-bit code shared between the axes (16 bits each up to 4): no axis shifted out."""
    for axis in (0, min(dimensions - 1, 63)):
        points = np.zeros((50, dimensions))
        points[:, axis] = rng.permutation(50)
        order = morton_order(points, points.min(axis=0), points.max(axis=0))
        bits = min(16, 64 // dimensions)  # 50 values need 6 bits to be sorted in full
        cells = np.floor(np.arange(50) / 49 * (2**bits - 1)).astype(int)
        np.testing.assert_array_equal(np.floor(points[order, axis] / 49 * (2**bits - 1)), cells)


def test_pairs_join_the_support_once_in_order_and_old_edges_keep_their_costs(rng):
    x, y = rng.normal(size=(30, 3)), rng.normal(size=(40, 3))
    support = knn_support(x, y, k=3, make_feasible=False)
    assert with_pairs(support, support.rows[::-1], support.columns[::-1], x, y) is support
    rows = np.concatenate([rng.integers(0, 30, 200), support.rows[:5]])
    columns = np.concatenate([rng.integers(0, 40, 200), support.columns[:5]])
    grown = with_pairs(support, rows, columns, x, y)
    keys = grown.rows * 40 + grown.columns
    assert np.all(np.diff(keys) > 0)  # still sorted by (i, j), each pair once
    expected = set(zip(support.rows.tolist(), support.columns.tolist(), strict=True))
    expected |= set(zip(rows.tolist(), columns.tolist(), strict=True))
    assert set(zip(grown.rows.tolist(), grown.columns.tolist(), strict=True)) == expected
    np.testing.assert_allclose(
        grown.costs, np.sum((x[grown.rows] - y[grown.columns]) ** 2, axis=1), rtol=1e-14
    )
    old = np.searchsorted(keys, support.rows * 40 + support.columns)
    np.testing.assert_array_equal(grown.costs[old], support.costs)
    assert (grown.knn_edges, grown.added_edges) == (support.knn_edges, support.added_edges)
