"""Exact transport on the kNN support: marginals, vertex plans, agreement with POT's dense emd."""

import numpy as np
import ot
import pytest

from otmorph.transport import (
    InfeasibleSupportError,
    knn_support,
    round_plan,
    sparse_network_simplex,
    sparse_sinkhorn,
)


def _clouds(rng, n, m):
    t = np.linspace(0, 6, n)
    x = np.column_stack([np.cos(t), np.sin(t), t / 5]) + rng.normal(0, 0.03, (n, 3))
    s = np.linspace(0, 6, m)
    y = np.column_stack([np.cos(s), np.sin(s), s / 5])[rng.permutation(m)]
    return x, y + rng.normal(0, 0.03, (m, 3))


def test_marginals_hold_and_the_plan_is_a_vertex(rng):
    x, y = _clouds(rng, 400, 300)
    result = sparse_network_simplex(x, y)
    plan = result.plan.tocsr()
    assert (plan.data > 0).all()
    assert plan.nnz <= 400 + 300 - 1
    np.testing.assert_allclose(np.asarray(plan.sum(axis=1)).ravel(), 1 / 400, atol=1e-12)
    np.testing.assert_allclose(np.asarray(plan.sum(axis=0)).ravel(), 1 / 300, atol=1e-12)
    assert result.marginal_error < 1e-12
    # the plan lies on the support and its cost is what it reports
    rows, columns = plan.nonzero()
    np.testing.assert_allclose(
        result.cost, np.sum(plan.data * np.sum((x[rows] - y[columns]) ** 2, axis=1)), rtol=1e-12
    )
    # the certified pair (input order): feasible over all pairs, its value the reported bound
    f, g = result.potential_x, result.potential_y
    cost = np.sum((x[:, None, :] - y[None, :, :]) ** 2, axis=2)
    assert (f[:, None] + g[None, :] <= cost + 1e-12).all()
    lower = result.diagnostics["lower_bound"]
    assert np.sum(f) / 400 + np.sum(g) / 300 == pytest.approx(lower, rel=1e-12)
    assert lower <= result.cost


def test_with_a_complete_support_it_is_the_dense_exact_optimum(rng):
    x, y = _clouds(rng, 60, 45)
    result = sparse_network_simplex(x, y, k=60)
    dense = ot.emd2(np.full(60, 1 / 60), np.full(45, 1 / 45), ot.dist(x, y))
    np.testing.assert_allclose(result.cost, dense, rtol=1e-10)


def test_sinkhorn_approaches_it_on_the_same_support(rng):
    x, y = _clouds(rng, 300, 300)
    exact = sparse_network_simplex(x, y).cost
    default = sparse_sinkhorn(x, y, tol=1e-6, max_iter=100000)
    sharper = sparse_sinkhorn(x, y, epsilon=default.epsilon / 4, tol=1e-4, max_iter=100000)
    assert default.converged and sharper.converged
    # same support, so the entropic plans cost more, and less so as ε shrinks
    assert exact < sharper.cost < default.cost


def test_duplicate_points_keep_their_zero_cost_edges(rng):
    x, _ = _clouds(rng, 200, 200)
    result = sparse_network_simplex(x, x.copy())
    assert result.cost == pytest.approx(0.0, abs=1e-15)
    pairs = round_plan(result.plan)
    np.testing.assert_array_equal(pairs.source, pairs.target)


def test_an_infeasible_support_is_refused(rng):
    x = np.concatenate([rng.normal(0, 0.01, (30, 3)), rng.normal(0, 0.01, (10, 3)) + 5.0])
    y = np.concatenate([rng.normal(0, 0.01, (10, 3)), rng.normal(0, 0.01, (30, 3)) + 5.0])
    with pytest.raises(InfeasibleSupportError, match="no plan on the"):
        sparse_network_simplex(x, y, k=1, make_feasible=False, guide="none")
    support = knn_support(x, y, k=1, make_feasible=False)
    with pytest.raises(InfeasibleSupportError):
        sparse_network_simplex(x, y, support=support)


def test_bad_input_names_the_parameter(rng):
    x, y = _clouds(rng, 20, 20)
    with pytest.raises(ValueError, match="y"):
        sparse_network_simplex(x, y[:, :2])
    with pytest.raises(ValueError, match="positive mass"):
        sparse_network_simplex(x, y, a=np.r_[0.0, np.full(19, 1 / 19)], b=np.full(20, 0.05))


def test_support_pairs_join_the_starting_support_in_input_order(rng):
    from otmorph.transport._cloud_problem import cloud_problem

    x, y = _clouds(rng, 300, 200)
    plain = cloud_problem(x, y, None, None, 5, True, "sqeuclidean")

    def held(problem):
        pairs = problem.order_x[problem.support.rows], problem.order_y[problem.support.columns]
        return set(zip(*pairs, strict=True))

    # pairs the kNN support lacks, and one it holds (kept once)
    candidates = zip(rng.integers(0, 300, 200), rng.integers(0, 200, 200), strict=True)
    wanted = [pair for pair in candidates if pair not in held(plain)][:20]
    wanted.append(next(iter(held(plain))))
    rows, columns = (np.array(side) for side in zip(*wanted, strict=True))
    grown = cloud_problem(x, y, None, None, 5, True, "sqeuclidean", support_pairs=(rows, columns))
    assert held(grown) == held(plain) | set(wanted)
    assert len(grown.support.rows) == len(plain.support.rows) + 20
    np.testing.assert_allclose(  # their costs are the points' own
        grown.support.costs,
        np.sum((grown.x[grown.support.rows] - grown.y[grown.support.columns]) ** 2, axis=1),
    )
    result = sparse_network_simplex(x, y, support_pairs=(rows, columns), max_gap=None)
    assert result.diagnostics["support_edges"] >= len(plain.support.rows)
    with pytest.raises(ValueError, match=r"support_pairs: expected rows in \[0, 300\)"):
        sparse_network_simplex(x, y, support_pairs=(np.array([300]), np.array([0])))
    with pytest.raises(ValueError, match="support_pairs: expected two index arrays"):
        sparse_network_simplex(x, y, support_pairs=(np.arange(3), np.arange(2)))
