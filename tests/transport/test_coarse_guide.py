"""The coarse-guided support and the dual bound: near the global optimum, certified."""

import numpy as np
import ot
import pytest

from otmorph.transport import (
    guided_positions,
    knn_support,
    sparse_network_simplex,
    sparse_sinkhorn,
    squared_euclidean_lower_bound,
)
from otmorph.transport._coarse_guide import coarse_transport, voxel_clusters


def _grown_stem(rng, n, m):
    """A stem of n points against the same stem grown to twice its length (m points).

    Every point of the grown half's mass has to come from the far end of the old
    stem, farther than any k nearest neighbours reach.
    """
    x = np.column_stack([rng.normal(0, 0.02, (n, 2)), rng.uniform(0, 1, n)])
    y = np.column_stack([rng.normal(0, 0.02, (m, 2)), rng.uniform(0, 2, m)])
    return x, y


def _dense_optimum(x, y):
    return ot.emd2(np.full(len(x), 1 / len(x)), np.full(len(y), 1 / len(y)), ot.dist(x, y))


def test_the_guided_support_reaches_the_optimum_where_the_raw_one_cannot(rng):
    x, y = _grown_stem(rng, 900, 1200)
    optimum = _dense_optimum(x, y)
    # one solve each, no refinement of the support
    raw = sparse_network_simplex(x, y, guide="none", max_gap=None)
    guided = sparse_network_simplex(x, y, coarse_clusters=200, max_gap=None)
    assert raw.cost > 1.5 * optimum  # the mass of the grown half rides the feasibility edges
    assert guided.cost == pytest.approx(optimum, rel=0.02)
    for result in (raw, guided):
        # the certificate brackets the true optimum
        assert result.diagnostics["lower_bound"] <= optimum * (1 + 1e-9) <= result.cost * (1 + 1e-9)
        gap = (result.cost - result.diagnostics["lower_bound"]) / result.cost
        assert result.diagnostics["optimality_gap"] == pytest.approx(gap)
    assert guided.diagnostics["optimality_gap"] < 0.02 < raw.diagnostics["optimality_gap"]
    # Sinkhorn takes the same support
    entropic = sparse_sinkhorn(x, y, coarse_clusters=200, tol=1e-4, max_iter=100000)
    assert entropic.converged and entropic.cost < raw.cost


def test_with_as_many_clusters_as_points_the_coarse_problem_is_the_exact_one(rng):
    x, y = _grown_stem(rng, 120, 150)
    uniform_x, uniform_y = np.full(120, 1 / 120), np.full(150, 1 / 150)
    guided = guided_positions(x, y, uniform_x, uniform_y, clusters=150)
    plan = ot.emd(uniform_x, uniform_y, ot.dist(x, y))
    np.testing.assert_allclose(guided, plan @ y / uniform_x[:, None], atol=1e-12)


def test_the_bound_is_tight_at_the_optimal_dual_and_below_it_for_any_potential(rng):
    x, y = rng.normal(size=(70, 3)), rng.normal(size=(90, 3)) + 0.5
    a, b = np.full(70, 1 / 70), np.full(90, 1 / 90)
    optimum, log = ot.emd2(a, b, ot.dist(x, y), log=True)
    assert squared_euclidean_lower_bound(x, y, a, b, log["v"]) == pytest.approx(optimum, rel=1e-9)
    for potential in (np.zeros(90), rng.normal(size=90)):
        assert squared_euclidean_lower_bound(x, y, a, b, potential) <= optimum + 1e-12
    with pytest.raises(ValueError, match="potential_y"):
        squared_euclidean_lower_bound(x, y, a, b, np.zeros(89))


def test_voxel_clusters_respect_the_cap_and_keep_the_mass(rng):
    points = rng.uniform(0, 1, (5000, 3)) * [1.0, 1.0, 0.01]  # a thin sheet
    masses = rng.uniform(0.5, 1.5, 5000)
    labels, centres, weights = voxel_clusters(points, masses, 300)
    assert 150 <= len(centres) <= 300
    assert set(np.unique(labels)) == set(range(len(centres)))
    np.testing.assert_allclose(weights.sum(), masses.sum())
    np.testing.assert_allclose(weights, np.bincount(labels, masses))
    np.testing.assert_allclose(
        centres[labels[0]] * weights[labels[0]],
        (masses[labels == labels[0], None] * points[labels == labels[0]]).sum(axis=0),
    )
    with pytest.raises(ValueError, match="clusters"):
        guided_positions(points, points, masses, masses, clusters=0)
    # one place, one cluster
    labels, centres, weights = voxel_clusters(np.ones((50, 3)), np.full(50, 0.02), 10)
    assert (labels == 0).all() and centres.shape == (1, 3) and weights == pytest.approx([1.0])


def test_bad_guides_are_refused_by_name(rng):
    x, y = _grown_stem(rng, 40, 50)
    with pytest.raises(ValueError, match="guide: expected one of"):
        sparse_network_simplex(x, y, guide="fine")
    with pytest.raises(ValueError, match="guide: expected shape"):
        knn_support(x, y, guide=x[:, :2])


@pytest.mark.parametrize("guide", ["none", "coarse"])
def test_pricing_refines_any_support_to_the_certified_optimum(rng, guide):
    """Even the raw kNN support (50 % above the optimum) is refined to within max_gap."""
    x, y = _grown_stem(rng, 900, 1200)
    optimum = _dense_optimum(x, y)
    once = sparse_network_simplex(x, y, guide=guide, coarse_clusters=200, max_gap=None)
    refined = sparse_network_simplex(x, y, guide=guide, coarse_clusters=200, max_gap=0.02)
    exact = sparse_network_simplex(x, y, guide=guide, coarse_clusters=200, max_gap=0.0)
    for result in (refined, exact):
        diagnostics = result.diagnostics
        assert diagnostics["lower_bound"] <= optimum * (1 + 1e-9)
        assert optimum <= result.cost * (1 + 1e-9)
        assert diagnostics["optimality_gap"] <= 0.02
        assert diagnostics["first_round_gap"] == pytest.approx(once.diagnostics["optimality_gap"])
        # marginals met on the grown support
        plan = result.plan.toarray()
        np.testing.assert_allclose(plan.sum(axis=1), 1 / 900, atol=1e-12)
        np.testing.assert_allclose(plan.sum(axis=0), 1 / 1200, atol=1e-12)
        assert (plan >= 0).all()
    assert refined.cost <= once.cost * (1 + 1e-12)
    assert refined.cost <= optimum * 1.02
    # priced to the end: the optimum over all pairs, certified to rounding
    assert exact.cost == pytest.approx(optimum, rel=1e-9)
    assert exact.diagnostics["optimality_gap"] < 1e-9
    assert exact.diagnostics["refinement"] == "optimal over all pairs"
    if guide == "none":
        assert once.diagnostics["optimality_gap"] > 0.02 and refined.diagnostics["rounds"] > 1
        assert refined.diagnostics["refinement"] == "within max_gap"
        # out of solves: stopped, and said so
        stopped = sparse_network_simplex(x, y, guide="none", max_gap=0.0, max_rounds=2)
        assert stopped.diagnostics["refinement"] == "stopped at max_rounds"
        assert stopped.diagnostics["rounds"] == 2


def test_priced_pairs_are_exactly_those_below_zero_reduced_cost(rng):
    from otmorph.transport._dual_bound import violated_edges

    x, y = rng.normal(size=(40, 3)), rng.normal(size=(50, 3))
    f, g = rng.normal(size=40), rng.normal(size=50)
    reduced = ot.dist(x, y) - f[:, None] - g[None, :]
    # with every pair tried from both sides, the violated set is complete
    found = violated_edges(x, y, f, g, per_point=50)
    expected = np.argwhere(reduced < 0)
    np.testing.assert_array_equal(found, expected)
    # with fewer per point: a subset, always of violated pairs
    few = violated_edges(x, y, f, g, per_point=2)
    assert len(few) and (reduced[few[:, 0], few[:, 1]] < 0).all()


def test_the_coarse_dual_carried_to_the_points_is_the_exact_dual_where_clusters_are_points(rng):
    # every cloud no larger than the cluster cap: the coarse problem is the exact one, and
    # the c-transform of its dual on P is an optimal dual on Q (the bound reaches the optimum)
    x, y = _grown_stem(rng, 120, 150)
    a, b = np.full(120, 1 / 120), np.full(150, 1 / 150)
    optimum = _dense_optimum(x, y)
    exact = coarse_transport(x, y, a, b, clusters=150)
    assert exact.spread == 0.0
    bound = squared_euclidean_lower_bound(x, y, a, b, exact.target_potential(y))
    assert bound == pytest.approx(optimum, rel=1e-9)
    # coarser clusters: still a valid bound, looser, and the spread says by how much scale
    coarse = coarse_transport(x, y, a, b, clusters=20)
    assert 0 < coarse.spread < 0.05
    assert squared_euclidean_lower_bound(x, y, a, b, coarse.target_potential(y)) <= optimum
    np.testing.assert_allclose(
        coarse.guided_positions(x), guided_positions(x, y, a, b, clusters=20), atol=0
    )
