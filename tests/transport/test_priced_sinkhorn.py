"""Priced sparse Sinkhorn: its certificate brackets POT's exact optimum, its plan is usable."""

import itertools

import numpy as np
import ot
import pytest

from otmorph.transport import _sinkhorn as sinkhorn_module
from otmorph.transport import (
    c_transform,
    priced_sinkhorn,
    round_plan,
    squared_euclidean_lower_bound,
)
from otmorph.transport._priced_sinkhorn import feasible_plan_cost
from otmorph.transport._support import knn_support


def _grown_stem(rng, n, m):
    """A stem of n points against the same stem grown to twice its length (m points)."""
    x = np.column_stack([rng.normal(0, 0.02, (n, 2)), rng.uniform(0, 1, n)])
    y = np.column_stack([rng.normal(0, 0.02, (m, 2)), rng.uniform(0, 2, m)])
    return x, y


def _turned_leaf(rng, n, m):
    """A blade against the same blade turned by 0.4 rad, widened and resampled."""
    u, v = rng.uniform(-1, 1, n), rng.uniform(0, 1, n)
    x = np.column_stack([0.3 * u * np.sin(np.pi * v), v, 0.05 * v**2])
    u, v = rng.uniform(-1, 1, m), rng.uniform(0, 1, m)
    y = np.column_stack([0.4 * u * np.sin(np.pi * v), v, 0.05 * v**2])
    turn = np.array([[np.cos(0.4), -np.sin(0.4), 0], [np.sin(0.4), np.cos(0.4), 0], [0, 0, 1]])
    return x, y @ turn.T


CASES = {"grown stem": _grown_stem, "turned leaf": _turned_leaf}


@pytest.mark.parametrize(
    ("case", "guide"),
    [("grown stem", "coarse"), ("turned leaf", "coarse"), ("turned leaf", "none")],
)
def test_the_certificate_brackets_the_exact_optimum(rng, case, guide):
    x, y = CASES[case](rng, 700, 900)
    a, b = np.full(700, 1 / 700), np.full(900, 1 / 900)
    optimum = ot.emd2(a, b, ot.dist(x, y), numItermax=10**7)
    result = priced_sinkhorn(x, y, guide=guide, coarse_clusters=200)
    diagnostics = result.diagnostics
    lower, upper = diagnostics["lower_bound"], diagnostics["upper_bound"]
    # the bound never exceeds the optimum, the feasible plan never costs less
    assert lower <= optimum * (1 + 1e-9)
    assert optimum <= upper * (1 + 1e-9)
    assert diagnostics["optimality_gap"] == pytest.approx((upper - lower) / upper)
    assert diagnostics["optimality_gap"] < 0.02
    # the plan handed on (marginals met to 1e-3) costs what the certificate allows
    assert result.cost == pytest.approx(optimum, rel=0.02)
    assert diagnostics["converged"] and result.marginal_error <= 1e-3
    plan = result.plan.toarray()
    assert (plan >= 0).all()
    assert np.abs(plan.sum(axis=1) - a).sum() + np.abs(plan.sum(axis=0) - b).sum() <= 1e-3
    # every point keeps a partner in the rounded pairs
    pairs = round_plan(result.plan)
    assert set(pairs.source) == set(range(700)) and set(pairs.target) == set(range(900))


def test_pricing_adds_the_pairs_the_raw_support_lacks(rng):
    """The raw kNN support of a turned leaf costs 1.4x the optimum; pricing finds the pairs."""
    x, y = _turned_leaf(rng, 700, 900)
    optimum = ot.emd2(np.full(700, 1 / 700), np.full(900, 1 / 900), ot.dist(x, y))
    priced = priced_sinkhorn(x, y, guide="none")
    unpriced = priced_sinkhorn(x, y, guide="none", max_rounds=0)
    assert unpriced.diagnostics["priced_edges"] == 0
    assert unpriced.diagnostics["refinement"] == "not refined"
    # no ε can follow: polished although its gap was seen beforehand to miss max_gap
    assert unpriced.marginal_error <= 1e-3 and unpriced.diagnostics["converged"]
    assert priced.diagnostics["priced_edges"] > 0 and priced.diagnostics["rounds"] > 2
    assert priced.diagnostics["refinement"] in (
        "within max_gap",
        "no pair prices below zero",
        "settled",
    )
    assert priced.cost < 1.02 * optimum < 1.2 * optimum < unpriced.cost
    # and each certificate says so
    assert (
        priced.diagnostics["optimality_gap"] < 0.02 < 0.2 < unpriced.diagnostics["optimality_gap"]
    )
    # a gap it cannot reach: at most max_rounds priced runs per ε, then ε is halved
    stopped = priced_sinkhorn(x, y, guide="none", max_rounds=1, max_gap=0.0)
    assert stopped.diagnostics["refinement"] == "stopped at max_rounds"
    priced_per_epsilon = {}
    for run in stopped.diagnostics["round_log"]:
        priced = int("priced" in run)
        priced_per_epsilon[run["epsilon"]] = priced_per_epsilon.get(run["epsilon"], 0) + priced
    assert set(priced_per_epsilon.values()) == {1}  # one pricing round per ε, no more
    levels = stopped.diagnostics["epsilon_levels"]
    assert len(levels) == 5  # the first ε and four halvings
    assert all(
        later["epsilon"] == earlier["epsilon"] / 2 for earlier, later in itertools.pairwise(levels)
    )
    # an ε whose gap, certified before the polish, misses max_gap is not polished; the last is
    assert [level["upper_bound"] is None for level in levels] == [True] * 4 + [False]
    assert all(level["estimated_gap"] > 0 for level in levels)
    assert stopped.marginal_error <= 1e-3 and stopped.diagnostics["converged"]
    # the best lower bound of any round is kept; the final plan is certified once more
    lowers = [level["lower_bound"] for level in levels]
    assert lowers == sorted(lowers) and stopped.diagnostics["lower_bound"] >= lowers[-1]


@pytest.mark.parametrize("guide", ["coarse", "none"])
def test_a_gap_out_of_reach_ends_on_the_last_polished_plan(rng, guide):
    """Pairs priced after the last run are left out (they once broke the returned plan)."""
    x, y = _turned_leaf(rng, 700, 900)
    a, b = np.full(700, 1 / 700), np.full(900, 1 / 900)
    optimum = ot.emd2(a, b, ot.dist(x, y), numItermax=10**7)
    result = priced_sinkhorn(x, y, max_gap=0.0, guide=guide, coarse_clusters=200)
    diagnostics = result.diagnostics
    assert diagnostics["refinement"] in ("settled", "no pair prices below zero")
    assert diagnostics["converged"] and result.marginal_error <= 1e-3
    assert result.plan.nnz <= diagnostics["support_edges"]
    plan = result.plan.toarray()
    assert np.abs(plan.sum(axis=1) - a).sum() + np.abs(plan.sum(axis=0) - b).sum() <= 1e-3
    assert (
        diagnostics["lower_bound"]
        <= optimum * (1 + 1e-9)
        <= diagnostics["upper_bound"] * (1 + 2e-9)
    )
    assert result.cost == pytest.approx(float(np.sum(plan * ot.dist(x, y))), rel=1e-9)


def test_the_feasible_plan_cost_is_the_cost_of_a_plan_that_meets_its_marginals(rng):
    x, y = rng.normal(size=(60, 3)), rng.normal(size=(80, 3))
    a, b = np.full(60, 1 / 60), np.full(80, 1 / 80)
    support = knn_support(x, y, k=80)  # every pair
    exact = ot.emd(a, b, ot.dist(x, y))
    values = exact[support.rows, support.columns]
    # a plan meeting its marginals costs what it costs
    assert feasible_plan_cost(x, y, a, b, support, values) == pytest.approx(
        float(np.sum(exact * ot.dist(x, y))), rel=1e-12
    )
    # a perturbed plan is repaired to a feasible one, never cheaper than the optimum
    perturbed = values * rng.uniform(0.5, 1.5, len(values))
    assert feasible_plan_cost(x, y, a, b, support, perturbed) >= ot.emd2(a, b, ot.dist(x, y))


def test_the_result_does_not_depend_on_the_thread_count(rng, monkeypatch):
    monkeypatch.setattr(sinkhorn_module, "PARALLEL_EDGES", 0)  # thread even this small problem
    x, y = _turned_leaf(rng, 500, 600)
    one = priced_sinkhorn(x, y, threads=1)
    three = priced_sinkhorn(x, y, threads=3)
    assert one.plan.data.tobytes() == three.plan.data.tobytes()
    assert one.diagnostics == three.diagnostics


def test_bad_settings_are_refused_by_name(rng):
    x, y = _grown_stem(rng, 30, 40)
    with pytest.raises(ValueError, match="pricing_tol"):
        priced_sinkhorn(x, y, pricing_tol=0)
    with pytest.raises(ValueError, match="max_rounds"):
        priced_sinkhorn(x, y, max_rounds=-1)


@pytest.mark.parametrize("case", sorted(CASES))
def test_the_first_epsilon_is_small_enough_for_the_gap_asked_for(rng, case):
    """ε from max_gap and the coarse cost: the gap is met at the first ε, and looser is faster."""
    x, y = CASES[case](rng, 700, 900)
    optimum = ot.emd2(np.full(700, 1 / 700), np.full(900, 1 / 900), ot.dist(x, y))
    first = {}
    for max_gap in (0.05, 0.02, 0.01):
        result = priced_sinkhorn(x, y, max_gap=max_gap, coarse_clusters=200)
        levels = result.diagnostics["epsilon_levels"]
        assert len(levels) == 1, levels  # no halving was needed
        assert result.diagnostics["optimality_gap"] <= max_gap
        assert result.diagnostics["lower_bound"] <= optimum * (1 + 1e-9)
        first[max_gap] = levels[0]["epsilon"]
    assert first[0.05] > first[0.02] > first[0.01]


def test_local_pricing_searches_at_a_loose_error_and_certifies_at_pricing_tol(rng):
    """Runs between local pricing rounds stop at SEARCH_TOL while a round adds pairs; the
    certificate and the plan come from runs to pricing_tol and tol."""
    from otmorph.transport._priced_sinkhorn import SEARCH_TOL, SETTLED_SHARE

    x, y = _turned_leaf(rng, 700, 900)
    result = priced_sinkhorn(x, y, guide="none", pricing_tol=1e-2)
    log = result.diagnostics["round_log"]
    searched = [run for run in log if run["tolerance"] == SEARCH_TOL]
    # the raw support lacks pairs: the first runs search, stopping early, and add pairs
    assert searched and log[0] is searched[0]
    assert all(1e-2 < run["marginal_error"] <= SEARCH_TOL for run in searched)
    for run, following in itertools.pairwise(log):
        if run["tolerance"] == SEARCH_TOL:
            # a round adding more than SETTLED_SHARE searches on; a settled one (its pairs
            # kept) goes on to pricing_tol at the same ε
            settled = run["priced"] <= SETTLED_SHARE * run["edges"]
            assert following["tolerance"] == (1e-2 if settled else SEARCH_TOL)
            assert following["epsilon"] == run["epsilon"]
            assert following["edges"] == run["edges"] + run["priced"]
    # no search run is certified; every certified run went to pricing_tol or tol
    certified = [run for run in log if "lower_bound" in run]
    assert certified and all(run["tolerance"] in (1e-2, 1e-3) for run in certified)
    assert result.diagnostics["optimality_gap"] < 0.02 and result.marginal_error <= 1e-3


def test_a_start_from_a_solved_problems_potentials_is_certified_and_checked(rng):
    x, y = _turned_leaf(rng, 700, 900)
    first = priced_sinkhorn(x, y)
    optimum = ot.emd2(np.full(700, 1 / 700), np.full(900, 1 / 900), ot.dist(x, y))
    # the pair returned is the certified one: feasible over all pairs, its value the bound
    a, b = np.full(700, 1 / 700), np.full(900, 1 / 900)
    f, g = first.potential_x, first.potential_y
    assert (f[:, None] + g[None, :] <= ot.dist(x, y) + 1e-12).all()
    assert np.sum(a * f) + np.sum(b * g) == pytest.approx(first.diagnostics["lower_bound"])
    bound = squared_euclidean_lower_bound(x, y, a, b, g)
    assert first.diagnostics["lower_bound"] <= bound <= optimum * (1 + 1e-9)
    start = (c_transform(x, y, first.potential_y), first.potential_y)
    again = priced_sinkhorn(x, y, start=start)
    lower, upper = again.diagnostics["lower_bound"], again.diagnostics["upper_bound"]
    assert lower <= optimum * (1 + 1e-9) <= upper * (1 + 2e-9)
    assert again.diagnostics["optimality_gap"] <= 0.02
    assert again.iterations <= first.iterations  # warm, at the final ε from the start
    with pytest.raises(ValueError, match=r"start: expected shapes \(700,\) and \(900,\)"):
        priced_sinkhorn(x, y, start=(np.zeros(700), np.zeros(899)))
