"""Exact OT: network simplex vs CBC, marginals, basic solutions, bad weights."""

import numpy as np
import ot
import pytest

from otmorph.transport import solve_exact


def _problem(rng, n, m):
    a = rng.random(n) + 0.1
    b = rng.random(m) + 0.1
    a, b = a / a.sum(), b / b.sum()
    return a, b, ot.dist(rng.normal(size=(n, 3)), rng.normal(size=(m, 3)))


@pytest.mark.parametrize(("n", "m"), [(7, 7), (12, 9), (30, 25)])
def test_network_simplex_and_cbc_agree(rng, n, m):
    a, b, cost = _problem(rng, n, m)
    simplex = solve_exact(a, b, cost)
    cbc = solve_exact(a, b, cost, solver="cbc")
    assert abs(simplex.value - cbc.value) <= 1e-7 * abs(simplex.value)
    for result in (simplex, cbc):
        assert (result.plan >= 0).all()
        np.testing.assert_allclose(result.plan.sum(axis=1), a, rtol=0, atol=1e-12)
        np.testing.assert_allclose(result.plan.sum(axis=0), b, rtol=0, atol=1e-12)
        assert result.marginal_error < 1e-12
    assert np.count_nonzero(simplex.plan) <= n + m - 1  # a basic (vertex) solution
    # the network simplex's duals: feasible, and their value is the optimum (strong duality)
    u, v = simplex.potentials
    assert (u[:, None] + v[None, :] <= cost + 1e-12).all()
    assert np.sum(a * u) + np.sum(b * v) == pytest.approx(simplex.value, rel=1e-12)
    assert cbc.potentials is None
    np.testing.assert_allclose(simplex.value, ot.emd2(a, b, cost), rtol=1e-12)


def test_identity_cost_zero_and_deterministic(rng):
    points = rng.normal(size=(40, 3))
    weights = np.full(40, 1 / 40)
    first = solve_exact(weights, weights, ot.dist(points, points))
    second = solve_exact(weights, weights, ot.dist(points, points))
    assert first.value == 0.0
    np.testing.assert_array_equal(first.plan, np.eye(40) / 40)
    assert first.plan.tobytes() == second.plan.tobytes()


@pytest.mark.parametrize(
    ("a", "b", "message"),
    [
        ([0.5, -0.1, 0.6], [0.5, 0.5], "a: weights must be non-negative"),
        ([0.5, np.nan], [0.5, 0.5], "a: weights must be finite"),
        ([0.5, 0.5], [0.5, 0.6], "totals must agree"),
        ([], [1.0], "a: expected a non-empty"),
        ([0.0, 0.0], [0.0, 0.0], "positive total"),
    ],
)
def test_bad_weights_are_refused(a, b, message):
    cost = np.zeros((max(len(a), 1), len(b)))
    with pytest.raises(ValueError, match=message):
        solve_exact(np.array(a), np.array(b), cost)


def test_bad_cost_and_solver():
    a = b = np.array([0.5, 0.5])
    with pytest.raises(ValueError, match=r"cost: expected shape \(2, 2\)"):
        solve_exact(a, b, np.zeros((2, 3)))
    with pytest.raises(ValueError, match="cost: entries must be finite"):
        solve_exact(a, b, np.array([[0.0, np.inf], [1.0, 0.0]]))
    with pytest.raises(ValueError, match="solver: expected one of"):
        solve_exact(a, b, np.zeros((2, 2)), solver="glpk")
