"""Sparse Sinkhorn: marginals, approach to the exact value, feasibility, warnings, determinism."""

import warnings

import numpy as np
import ot
import pytest

from otmorph.transport import (
    InfeasibleSupportError,
    SinkhornNotConvergedWarning,
    knn_support,
    round_plan,
    solve_exact,
    sparse_sinkhorn,
    support_is_feasible,
)


def _helix(rng, n, scale=1.0):
    t = np.linspace(0, 6, n)
    base = np.column_stack([np.cos(t), np.sin(t), t / 5])
    return (
        base + rng.normal(0, 0.03, (n, 3)),
        base[rng.permutation(n)] * scale + rng.normal(0, 0.03, (n, 3)),
    )


def test_plan_meets_marginals_on_the_sparse_support(rng):
    x, y = _helix(rng, 300)
    result = sparse_sinkhorn(x, y, tol=1e-6)
    assert result.converged and result.marginal_error <= 1e-6
    plan = result.plan.tocsr()
    assert plan.shape == (300, 300) and plan.nnz == result.diagnostics["support_edges"]
    assert (plan.data >= 0).all()
    np.testing.assert_allclose(np.asarray(plan.sum(axis=1)).ravel(), 1 / 300, atol=1e-6)
    np.testing.assert_allclose(np.asarray(plan.sum(axis=0)).ravel(), 1 / 300, atol=1e-6)
    pairs = round_plan(plan)
    assert set(pairs.source) == set(range(300)) and len(pairs.source) <= 600


def test_entropic_value_approaches_the_exact_value(rng):
    x = rng.normal(size=(40, 2))
    y = rng.normal(size=(50, 2)) + 0.5
    weights_x, weights_y = np.full(40, 1 / 40), np.full(50, 1 / 50)
    exact = solve_exact(weights_x, weights_y, ot.dist(x, y)).value
    gaps = []
    for epsilon in (0.2, 0.05, 0.02):
        result = sparse_sinkhorn(x, y, k=50, epsilon=epsilon, tol=1e-6, max_iter=100000)
        assert result.converged
        gaps.append(result.cost - exact)
    # the entropic plan costs more than the exact one, and less so as ε → 0
    assert gaps[0] > gaps[1] > gaps[2] > -1e-5
    assert gaps[2] < 0.03 * exact, (gaps, exact)


def test_an_infeasible_support_is_caught(rng):
    # two tight clusters of 30 and 10 points against 10 and 30: with k = 1 and no extra
    # edges the big cluster cannot send its mass anywhere but to the small one
    x = np.concatenate([rng.normal(0, 0.01, (30, 3)), rng.normal(0, 0.01, (10, 3)) + 5.0])
    y = np.concatenate([rng.normal(0, 0.01, (10, 3)), rng.normal(0, 0.01, (30, 3)) + 5.0])
    support = knn_support(x, y, k=1, make_feasible=False)
    uniform = np.full(40, 1 / 40)
    assert support_is_feasible(support, uniform, uniform) is False
    with pytest.raises(InfeasibleSupportError, match="no plan on the"):
        sparse_sinkhorn(x, y, k=1, make_feasible=False, guide="none")
    # the coarse guide sends 20 points' worth of each big cluster towards the other side
    # before the neighbours are taken, so here k = 1 is feasible without extra edges
    guided = sparse_sinkhorn(x, y, k=1, make_feasible=False, tol=1e-5, max_iter=100000)
    assert guided.converged and guided.diagnostics["added_edges"] == 0
    augmented = knn_support(x, y, k=1)
    assert augmented.added_edges > 0 and support_is_feasible(augmented, uniform, uniform)
    assert sparse_sinkhorn(x, y, k=1, tol=1e-5, max_iter=100000).converged


def test_non_convergence_warns_with_figures(rng):
    x, y = _helix(rng, 200)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = sparse_sinkhorn(x, y, tol=1e-9, max_iter=20)
    assert not result.converged
    messages = [str(w.message) for w in caught if w.category is SinkhornNotConvergedWarning]
    assert messages and "marginal error" in messages[0] and "after 20 iterations" in messages[0]


def test_deterministic(rng):
    x, y = _helix(rng, 150)
    first, second = sparse_sinkhorn(x, y), sparse_sinkhorn(x, y)
    assert first.plan.data.tobytes() == second.plan.data.tobytes()
    assert first.iterations == second.iterations


def test_support_is_the_union_of_both_knn_graphs(rng):
    x, y = rng.normal(size=(60, 3)), rng.normal(size=(80, 3))
    support = knn_support(x, y, k=3, make_feasible=False)
    edges = set(zip(support.rows.tolist(), support.columns.tolist(), strict=True))
    from scipy.spatial import cKDTree

    _, forward = cKDTree(y).query(x, k=3)
    _, backward = cKDTree(x).query(y, k=3)
    expected = {(i, int(j)) for i in range(60) for j in forward[i]}
    expected |= {(int(i), j) for j in range(80) for i in backward[j]}
    assert edges == expected
    np.testing.assert_allclose(
        support.costs, np.sum((x[support.rows] - y[support.columns]) ** 2, axis=1)
    )


def test_bad_input(rng):
    with pytest.raises(ValueError, match="x: expected a non-empty"):
        sparse_sinkhorn(np.zeros((0, 3)), np.zeros((4, 3)))
    with pytest.raises(ValueError, match="epsilon: expected > 0"):
        sparse_sinkhorn(rng.normal(size=(5, 3)), rng.normal(size=(5, 3)), epsilon=-1.0)
    with pytest.raises(ValueError, match="a: weights must be non-negative"):
        sparse_sinkhorn(
            rng.normal(size=(3, 3)), rng.normal(size=(3, 3)), a=np.array([0.5, 0.6, -0.1])
        )


def test_non_uniform_masses_keep_the_input_order(rng):
    x, y = _helix(rng, 200)
    a = rng.random(200) + 0.5
    b = rng.random(200) + 0.5
    a, b = a / a.sum(), b / b.sum()
    result = sparse_sinkhorn(x, y, a=a, b=b, tol=1e-7, max_iter=100000)
    assert result.converged
    np.testing.assert_allclose(np.asarray(result.plan.sum(axis=1)).ravel(), a, atol=1e-7)
    np.testing.assert_allclose(np.asarray(result.plan.sum(axis=0)).ravel(), b, atol=1e-7)
    # the plan is on pairs that are near in the input order's coordinates
    coo = result.plan.tocoo()
    heavy = coo.data > 0.5 * coo.data.max()
    assert np.linalg.norm(x[coo.row[heavy]] - y[coo.col[heavy]], axis=1).max() < 0.5


def test_threads_do_not_change_the_result(rng, monkeypatch):
    from otmorph.transport import _sinkhorn

    monkeypatch.setattr(_sinkhorn, "PARALLEL_EDGES", 0)  # thread even a small support
    x, y = _helix(rng, 400)
    alone, threaded = sparse_sinkhorn(x, y), sparse_sinkhorn(x, y, threads=3)
    assert alone.iterations == threaded.iterations
    np.testing.assert_array_equal(alone.plan.toarray(), threaded.plan.toarray())
    with pytest.raises(ValueError, match="threads"):
        sparse_sinkhorn(x, y, threads=0)


def test_the_taylor_relaxation_is_the_power_near_one_and_the_power_beyond(rng):
    from otmorph.transport._sinkhorn import TAYLOR_STEP, _scaling_update

    scaling = rng.uniform(0.5, 2.0, 4000)
    marginal = np.full(4000, 1 / 4000)
    steps = np.concatenate([rng.uniform(-TAYLOR_STEP, TAYLOR_STEP, 2000), [0.0] * 10])
    steps = np.concatenate([steps, rng.uniform(0.2, 3.0, 1990) * rng.choice([-0.3, 1.0], 1990)])
    product = marginal / (scaling * (1 + steps))  # a / (K v) = u (1 + δ)
    for omega in (1.3, 1.9, 1.99):
        power = _scaling_update(scaling, marginal, product, omega)
        series = _scaling_update(scaling, marginal, product, omega, taylor=True)
        near = np.abs(steps) <= TAYLOR_STEP
        assert np.max(np.abs(series[near] / power[near] - 1)) < 1e-4
        assert np.array_equal(series[~near], power[~near])
        # the fixed point is kept exactly: a scaling that fits its marginal stays
        assert np.allclose(series[steps == 0], scaling[steps == 0], rtol=1e-14, atol=0)
        assert (series > 0).all()


def test_the_accelerated_iterations_converge_to_the_same_plan(rng):
    from otmorph.transport._sinkhorn import _epsilon_stages, _Kernel, _run_stages

    x = rng.normal(size=(600, 3))
    y = x * 1.3 + rng.normal(0, 0.05, size=(600, 3)) + 0.4
    support = knn_support(x, y, k=15)
    a, b = np.full(600, 1 / 600), np.full(600, 1 / 600)
    # the smaller ε is a sixth of the tomato4d segments' (0.008 of the median edge cost)
    for factor, tol in ((0.05, 1e-5), (0.005, 1e-4)):
        epsilon = factor * float(np.median(support.costs))
        stages = _epsilon_stages(float(support.costs.max()), epsilon)
        plans = {}
        for accelerated in (False, True):
            with _Kernel.on_support(support, 1) as kernel:
                run = _run_stages(
                    kernel, a, b, np.zeros(600), np.zeros(600), stages, tol, 50000, accelerated
                )
            assert run.error <= tol and run.stages[-1]["relaxation"] > 1.0
            plans[accelerated] = np.exp(
                (run.f[support.rows] + run.g[support.columns] - support.costs) / epsilon
            )
        assert np.abs(plans[True] - plans[False]).sum() < 10 * tol


def test_a_run_that_goes_straight_on_behaves_as_one_uninterrupted_run():
    """With the checks of the run before, ω is estimated where one long run would estimate it."""
    from otmorph.transport._sinkhorn import _Kernel, _run_stages

    rng = np.random.default_rng(3)
    turns = [rng.uniform(0, 6 * np.pi, 1500) for _ in range(2)]
    x = np.column_stack([np.cos(turns[0]), np.sin(turns[0]), turns[0] / 6])
    y = np.column_stack([1.1 * np.cos(turns[1]), 1.1 * np.sin(turns[1]), turns[1] / 5.5])
    a = b = np.full(1500, 1 / 1500)
    support = knn_support(x, y, k=15)
    epsilon = 0.02 * float(np.median(support.costs))
    zeros = np.zeros(1500)
    with _Kernel.on_support(support, 1) as kernel:
        whole = _run_stages(kernel, a, b, zeros, zeros, [epsilon], 1e-3, 50000, True)
        # stopped after 150 iterations, before ω is estimated (at 200), then on to 1e-3
        first = _run_stages(kernel, a, b, zeros, zeros, [epsilon], 1e-3, 150, True)
        assert first.stages[-1]["relaxation"] == 1.0 and 0 < len(first.checks[0]) < 20
        rest = _run_stages(
            kernel, a, b, first.f, first.g, [epsilon], 1e-3, 50000, True, 1.0, first.checks
        )
    assert rest.error <= 1e-3
    assert abs(first.iterations + rest.iterations - whole.iterations) <= 0.01 * whole.iterations


def _relaxed_rate(plain_rate, omega):
    """The slowest eigenvalue of the over-relaxed iteration by Young's relation (real branch)."""
    # (λ + ω − 1)² = λ ω² θ with s = √λ: s² − ω √θ s + (ω − 1) = 0, the larger root
    half = omega * np.sqrt(plain_rate) / 2
    return (half + np.sqrt(half**2 - (omega - 1))) ** 2


def test_a_relaxation_below_the_optimum_is_raised_to_it():
    from otmorph.transport._sinkhorn import (
        CHECK_EVERY,
        MAX_ACCELERATED_RELAXATION,
        RAISE_WINDOW,
        _raised_relaxation,
    )

    # the last optimum (1.9937) lies above the plain iterations' cap of 1.99
    for plain_rate in (0.99, 0.999, 0.9999, 0.99999):
        optimum = 2 / (1 + np.sqrt(1 - plain_rate))
        for omega in (1.2, 1.6, optimum - 0.01):
            rate = _relaxed_rate(plain_rate, omega)
            history = list(0.05 * rate ** (CHECK_EVERY * np.arange(RAISE_WINDOW + 3)))
            raised = _raised_relaxation(history, omega)
            assert raised == pytest.approx(min(optimum, MAX_ACCELERATED_RELAXATION), abs=1e-6)
            # too few checks at this ω: unchanged
            assert _raised_relaxation(history[: RAISE_WINDOW - 1], omega) == omega


def test_a_relaxation_is_not_raised_on_an_oscillating_error_and_never_lowered():
    from otmorph.transport._sinkhorn import RAISE_WINDOW, _raised_relaxation

    swinging = [0.01 * 0.9**k * (1.5 if k % 2 else 1.0) for k in range(RAISE_WINDOW)]
    assert _raised_relaxation(swinging, 1.5) == 1.5
    # a monotone decay at rate ω − 1 (ω above the optimum): the estimate is ω itself
    for omega in (1.5, 1.9):
        history = list(0.01 * (omega - 1) ** (10 * np.arange(RAISE_WINDOW)))
        assert _raised_relaxation(history, omega) == pytest.approx(omega, abs=1e-9)
    growing = [0.01 * 1.01**k for k in range(RAISE_WINDOW)]
    assert _raised_relaxation(growing, 1.7) == 1.7


def test_a_rescaled_kernel_takes_the_log_domain_update(rng):
    from otmorph.transport._sinkhorn import _Kernel, _plain_update

    x, y = rng.normal(size=(300, 3)), rng.normal(size=(400, 3))
    support = knn_support(x, y, k=10)
    a, b = np.full(300, 1 / 300), np.full(400, 1 / 400)
    epsilon = 0.2 * float(np.median(support.costs))
    f, g = rng.normal(0, epsilon, 300), rng.normal(0, epsilon, 400)
    with _Kernel.on_support(support, 1) as kernel:
        exact_f, exact_g = kernel.absorb(f, g, epsilon, np.log(a), np.log(b))
        exact = kernel.matrix[0].toarray()
        kernel.rescale(f, g, epsilon)
        u, v = _plain_update(kernel, a, b)
        scaled = (kernel.matrix[0].multiply(u[:, None]).multiply(v[None, :])).toarray()
    np.testing.assert_allclose(scaled, exact, rtol=1e-9, atol=0)
    np.testing.assert_allclose(f + epsilon * np.log(u), exact_f, rtol=0, atol=1e-12)
    np.testing.assert_allclose(g + epsilon * np.log(v), exact_g, rtol=0, atol=1e-12)
    # the columns are fitted exactly, as by the log-domain update
    assert np.allclose(scaled.sum(axis=0), b, rtol=1e-12)
