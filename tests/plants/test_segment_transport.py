"""Transport within matched segments: coverage, pair counts, decay, thread independence."""

import numpy as np
import pytest

from otmorph.plants.segment_transport import (
    SHIFT_SAMPLE,
    MatchProblem,
    TransportSettings,
    _best_group_shifts,
    _group_duals,
    _solve_one,
    transport_matches,
)


def _scans(rng):
    """P: a stem (0–199) and a leaf (200–299); Q: the stem grown, the leaf moved, a new leaf."""
    stem_p = np.column_stack([rng.normal(0, 0.02, (200, 2)), np.linspace(0, 1, 200)])
    leaf_p = np.column_stack(
        [np.linspace(0, 0.4, 100), rng.normal(0, 0.02, (100, 1)), np.full(100, 0.8)]
    )
    stem_q = np.column_stack([rng.normal(0, 0.02, (260, 2)), np.linspace(0, 1.2, 260)])
    leaf_q = leaf_p[rng.permutation(100)][:90] + np.array([0.0, 0.0, 0.1])
    new_q = np.column_stack([np.full(80, 0.0), np.linspace(0, -0.4, 80), np.full(80, 1.1)])
    return np.concatenate([stem_p, leaf_p]), np.concatenate([stem_q, leaf_q, new_q])


def _problems(points_p):
    return [
        MatchProblem(np.arange(200), np.arange(260)),
        MatchProblem(np.arange(200, 300), np.arange(260, 350)),
        MatchProblem(np.arange(180, 200).repeat(2), np.arange(350, 430)),  # growth
    ]


@pytest.mark.parametrize("solver", ["network_simplex", "sinkhorn", "priced_sinkhorn"])
def test_every_point_is_used_and_pairs_stay_in_their_match(rng, solver):
    points_p, points_q = _scans(rng)
    problems = _problems(points_p)
    pairs, records = transport_matches(
        points_p, points_q, problems, TransportSettings(solver=solver)
    )
    assert set(pairs.source_point) == set(range(300))
    assert set(pairs.target_point) == set(range(430))
    for number, problem in enumerate(problems):
        mine = pairs.match == number
        assert set(pairs.source_point[mine]) <= set(problem.source_points)
        assert set(pairs.target_point[mine]) == set(problem.target_points)
        assert mine.sum() <= len(problem.source_points) + len(problem.target_points)
        assert records[number]["pairs"] == mine.sum()
    np.testing.assert_array_equal(pairs.start, points_p[pairs.source_point])
    np.testing.assert_array_equal(pairs.end, points_q[pairs.target_point])
    if solver == "network_simplex":
        # an exact plan's own entries: each stem point of P (mass 1/200) must split
        # between at least two of Q's (1/260 each), and a basic plan has < n + m entries
        stem = pairs.match == 0
        assert 2 * 200 <= stem.sum() < 200 + 260
    else:
        assert all(record["converged"] for record in records)
    if solver == "priced_sinkhorn":
        for record in records:
            assert record["lower_bound"] <= record["upper_bound"]
            assert 0 <= record["optimality_gap"] < 0.02


def test_a_lost_segment_moves_point_by_point_to_its_virtual_target(rng):
    points_p, points_q = _scans(rng)
    target = points_p[200:300].copy()
    target[:, 2] = 0.0
    problems = [
        MatchProblem(np.arange(200), np.arange(260)),
        MatchProblem(np.arange(200, 300), np.zeros(0, dtype=np.int64), target, fade=True),
    ]
    pairs, _ = transport_matches(points_p, points_q, problems, TransportSettings())
    lost = pairs.match == 1
    np.testing.assert_array_equal(pairs.source_point[lost], np.arange(200, 300))
    np.testing.assert_array_equal(pairs.end[lost], target)
    assert (pairs.target_point[lost] == -1).all() and pairs.fade[lost].all()
    assert not pairs.fade[~lost].any()


@pytest.mark.parametrize("solver", ["network_simplex", "sinkhorn", "priced_sinkhorn"])
def test_the_result_does_not_depend_on_the_thread_count(rng, solver):
    points_p, points_q = _scans(rng)
    # few iterations, so that Sinkhorn stops early and each record carries its message
    settings = TransportSettings(solver=solver, max_iterations=30)
    one, records_one = transport_matches(points_p, points_q, _problems(points_p), settings, 1)
    two, records_two = transport_matches(points_p, points_q, _problems(points_p), settings, 3)
    for name, value in one.arrays().items():
        np.testing.assert_array_equal(getattr(two, name), value)
    for first, second in zip(records_one, records_two, strict=True):
        first.pop("seconds"), second.pop("seconds")
        assert first == second
    if solver == "sinkhorn":
        assert all(
            not r["converged"] and r["warning"].startswith("sparse Sinkhorn did not converge")
            for r in records_one
        )
    if solver == "priced_sinkhorn":
        assert all(
            not r["converged"] and r["warning"].startswith("priced Sinkhorn stopped")
            for r in records_one
        )


def test_bad_problems_are_refused(rng):
    points_p, points_q = _scans(rng)
    with pytest.raises(ValueError, match="match 0: the target side holds no points"):
        transport_matches(
            points_p,
            points_q,
            [MatchProblem(np.arange(5), np.zeros(0, dtype=np.int64))],
            TransportSettings(),
        )
    with pytest.raises(ValueError, match="solver"):
        TransportSettings(solver="simplex")
    with pytest.raises(ValueError, match="guide"):
        TransportSettings(guide="fine")
    with pytest.raises(ValueError, match="coarse_clusters"):
        TransportSettings(coarse_clusters=0)
    with pytest.raises(ValueError, match="threads"):
        transport_matches(points_p, points_q, [], TransportSettings(), threads=0)


def test_refined_problems_are_certified_and_independent_of_the_thread_count(rng):
    """The thesis' raw support on a grown stem: refined until certified, the same bytes."""
    points_p, points_q = _scans(rng)
    problems = _problems(points_p)
    settings = TransportSettings(guide="none", prealign="none", max_gap=0.005)
    one, records_one = transport_matches(points_p, points_q, problems, settings, 1)
    two, records_two = transport_matches(points_p, points_q, problems, settings, 3)
    for name, value in one.arrays().items():
        np.testing.assert_array_equal(getattr(two, name), value)
    for first, second in zip(records_one, records_two, strict=True):
        first.pop("seconds"), second.pop("seconds")
        assert first == second
    single = TransportSettings(guide="none", prealign="none", max_gap=None)
    _, records_once = transport_matches(points_p, points_q, problems, single)
    for refined_record, once in zip(records_one, records_once, strict=True):
        if "cost" in once:  # the plan priced on a larger support never costs more
            assert refined_record["cost"] <= once["cost"] * (1 + 1e-12)
    refined = [r for r in records_one if r["rounds"] > 1]
    assert refined, "the raw support of the grown stem needs pricing"
    for record in records_one:
        assert record["optimality_gap"] <= 0.005
        assert "warning" not in record
    for record in refined:
        assert record["first_round_gap"] > 0.005 and record["priced_edges"] > 0


def test_auto_gives_large_problems_to_the_priced_route_and_says_which_solved_each(rng):
    from otmorph.plants.segment_transport import resolved_solver, solvers_used

    points_p, points_q = _scans(rng)
    problems = _problems(points_p)  # 460, 190 and 120 points
    settings = TransportSettings(auto_points=300)
    assert TransportSettings().solver == "auto"
    assert resolved_solver(settings, 200, 99) == "network_simplex"
    assert resolved_solver(settings, 200, 100) == "priced_sinkhorn"
    # the priced route starts from the coarse transport: on the raw support auto keeps NS
    raw = TransportSettings(auto_points=300, guide="none")
    assert resolved_solver(raw, 2000, 1000) == "network_simplex"
    for fixed in ("network_simplex", "sinkhorn", "priced_sinkhorn"):  # auto_points unused
        assert resolved_solver(TransportSettings(solver=fixed, auto_points=1), 5, 5) == fixed
    pairs, records = transport_matches(points_p, points_q, problems, settings)
    assert [record["solver"] for record in records] == [
        "priced_sinkhorn",
        "network_simplex",
        "network_simplex",
    ]
    assert 0 <= records[0]["optimality_gap"] < 0.02  # the priced route's certificate
    assert solvers_used(records, "auto") == "network_simplex + priced_sinkhorn"
    assert solvers_used(records[1:], "auto") == "network_simplex"
    assert solvers_used([{"match": 0, "kind": "decay"}], "auto") == "auto"
    # each problem solved as its solver alone solves it
    for number, solver in ((0, "priced_sinkhorn"), (1, "network_simplex")):
        alone, _ = transport_matches(
            points_p, points_q, [problems[number]], TransportSettings(solver=solver)
        )
        mine = pairs.match == number
        np.testing.assert_array_equal(alone.source_point, pairs.source_point[mine])
        np.testing.assert_array_equal(alone.target_point, pairs.target_point[mine])
    with pytest.raises(ValueError, match="auto_points"):
        TransportSettings(auto_points=0)


def _wrongly_paired(rng):
    """Two organs, L at x = 0 and R at x = 1 (100 points each, the same on both scans); in P
    the matching swapped their tips (the last 20 points of each), so that segment-wise each
    tip must travel to the other organ."""
    organ_l = np.column_stack([rng.normal(0, 0.02, (100, 2)), np.linspace(0, 1, 100)])
    organ_r = organ_l + np.array([1.0, 0.0, 0.0])
    points_p = np.concatenate([organ_l, organ_r])
    points_q = points_p + rng.normal(0, 0.005, (200, 3))
    group_p = [np.r_[0:80, 180:200], np.r_[100:180, 80:100]]
    group_q = [np.arange(100), np.arange(100, 200)]
    problems = [MatchProblem(p, q, crossable=True) for p, q in zip(group_p, group_q, strict=True)]
    return points_p, points_q, problems


@pytest.mark.parametrize("solver", ["network_simplex", "priced_sinkhorn"])
def test_a_crossing_price_undoes_one_wrong_pairing(rng, solver):
    points_p, points_q, problems = _wrongly_paired(rng)
    settings = TransportSettings(solver=solver)
    tip = lambda pairs: np.isin(pairs.source_point, np.r_[80:100, 180:200])  # noqa: E731
    alone, _ = transport_matches(points_p, points_q, problems, settings)
    # without the price the tips are carried to the other organ, an organ spacing away
    assert np.linalg.norm(alone.end - alone.start, axis=1)[tip(alone)].min() > 0.5
    crossed, records = transport_matches(points_p, points_q, problems, settings, 2, None, 0.1)
    moved = np.linalg.norm(crossed.end - crossed.start, axis=1)
    assert moved[tip(crossed)].max() < 0.2  # each stays on its organ
    assert set(crossed.source_point) == set(range(200))
    assert set(crossed.target_point) == set(range(200))
    # the pairs keep their source's match; each group kept all but its swapped tip
    np.testing.assert_array_equal(
        crossed.match, np.isin(crossed.source_point, problems[1].source_points)
    )
    joint = records[0]["crossing"]["transport"]
    assert joint["route"] == "one transport"  # the groups' potentials close a negative cycle
    assert joint["crossing"] == {"price": 0.1, "matches": [0, 1]}
    assert "transport" not in records[1]["crossing"]
    for record in records:
        assert record["crossing"]["kept"] == pytest.approx(0.8, abs=0.02)
        assert record["crossing"]["mass"] == pytest.approx(0.5)
        assert record["pairs"] == (crossed.match == record["match"]).sum()
    # the groups' shares of the cost add up to the joint transport's
    assert sum(record["cost"] for record in records) == pytest.approx(joint["cost"], rel=1e-9)
    again, _ = transport_matches(points_p, points_q, problems, settings, 1, None, 0.1)
    for name, value in crossed.arrays().items():  # the same bytes on one thread
        np.testing.assert_array_equal(getattr(again, name), value)


@pytest.mark.parametrize("solver", ["network_simplex", "priced_sinkhorn"])
@pytest.mark.parametrize("swapped", [True, False])
def test_the_crossing_transport_is_certified_against_the_exact_optimum(rng, solver, swapped):
    """Its cost lies within its certified gap of POT's optimum of |x − y|² + μ [groups differ]
    with the group-balanced masses, and the bound never exceeds that optimum: solved as one
    transport where the pairing is wrong, from the groups alone where it is right."""
    import ot

    points_p, points_q, problems = _wrongly_paired(rng)
    if not swapped:
        problems = [
            MatchProblem(problem.target_points, problem.target_points, crossable=True)
            for problem in problems
        ]
    price = 0.1
    # uneven groups, so that the masses ½ (p + q) differ between the sides' points
    problems[0] = MatchProblem(
        problems[0].source_points[10:], problems[0].target_points, crossable=True
    )
    group_p, group_q = np.full(200, -1), np.zeros(200, int)
    group_p[problems[0].source_points], group_p[problems[1].source_points] = 0, 1
    group_q[problems[1].target_points] = 1
    kept = group_p >= 0
    counts_p, counts_q = np.bincount(group_p[kept]), np.bincount(group_q)
    share = 0.5 * (counts_p / counts_p.sum() + counts_q / counts_q.sum())
    a = (share / counts_p)[group_p[kept]]
    b = (share / counts_q)[group_q]
    cost = ot.dist(points_p[kept], points_q) + price * (group_p[kept][:, None] != group_q[None, :])
    _, records = transport_matches(
        points_p, points_q, problems, TransportSettings(solver=solver), 1, None, price
    )
    optimum = ot.emd2(a, b, cost, numItermax=10**7)
    record = records[0]["crossing"]["transport"]
    assert record["route"] == ("one transport" if swapped else "groups alone")
    upper = record.get("upper_bound", record["cost"])
    assert record["lower_bound"] <= optimum * (1 + 1e-9)
    # the bound from the groups' own potentials bounds it too, and is the one kept where
    # the groups solve it
    assert record["groups_lower_bound"] <= record["lower_bound"]
    assert (record["groups_lower_bound"] < record["lower_bound"]) is swapped
    assert optimum <= upper * (1 + 1e-9)
    assert upper - optimum <= record["optimality_gap"] * upper + 1e-12
    # the groups alone, weighted by their masses, cost what the joint record says they do
    alone = sum(r["crossing"]["mass"] * r["crossing"]["alone"]["cost"] for r in records)
    assert record["cost_alone"] == pytest.approx(alone, rel=1e-12)
    assert (record["cost"] < 0.9 * alone) if swapped else (record["cost"] == alone)


@pytest.mark.parametrize("swapped", [True, False])
def test_the_groups_potentials_give_a_feasible_joint_dual_at_its_best_shifts(rng, swapped):
    """Shifted (by shortest paths, or where a crossing pays by the small points-to-groups
    transport's duals), the groups' certified pairs are dual feasible for the joint problem
    over all pairs; their value bounds its optimum, and is the groups' own bounds where no
    crossing pays."""
    import ot

    points_p, points_q, problems = _wrongly_paired(rng)
    if not swapped:
        problems = [MatchProblem(p.target_points, p.target_points) for p in problems]
    settings = TransportSettings(solver="network_simplex")
    solved = [
        _solve_one(points_p, points_q, problem, settings, number, 1, False)
        for number, problem in enumerate(problems)
    ]
    price, mass = 0.1, np.array([0.5, 0.5])
    sources = [points_p[problem.source_points] for problem in problems]
    targets = [points_q[problem.target_points] for problem in problems]
    duals = _group_duals(sources, targets, [result[2] for result in solved], mass, price)
    inner, outer = duals.start
    group = np.repeat([0, 1], 100)
    cost = ot.dist(np.concatenate(sources), np.concatenate(targets))
    cost += price * (group[:, None] != group[None, :])
    assert (inner[:, None] + outer[None, :] <= cost + 1e-12).all()
    weights = np.full(200, 1 / 200)
    assert np.sum(weights * inner) + np.sum(weights * outer) == pytest.approx(duals.lower_bound)
    optimum = ot.emd2(weights, weights, cost, numItermax=10**7)
    assert duals.lower_bound <= optimum * (1 + 1e-9)
    own = sum(0.5 * result[1]["lower_bound"] for result in solved)
    assert duals.crossing_pays is swapped
    if not swapped:  # feasible shifts cancel: the groups' own bounds
        assert duals.lower_bound == pytest.approx(own, rel=1e-12)
    # where the tips cross, the bound falls below the groups' own by nearly what crossing
    # saves (0.198 → optimum 0.020, bound 0.013 on this seed)
    assert optimum - duals.lower_bound <= 0.1 * (own - optimum) + 1e-12


def _shift_value(costs, masses, group_mass, shifts):
    return np.sum(masses * np.min(costs + shifts, axis=1)) - np.sum(group_mass * shifts)


@pytest.mark.parametrize("points, groups", [(900, 3), (4 * SHIFT_SAMPLE, 4)])
def test_the_best_group_shifts_come_near_the_exact_points_to_groups_dual(rng, points, groups):
    """Found on a stride of P, the shifts' value is at most the exact maximum (the
    points-to-groups transport's optimum) and, on this seeded problem, within 1e-3 of
    it; with P no larger than the sample it is the exact maximum."""
    from otmorph.transport import solve_exact

    own = rng.integers(0, groups, points)
    costs = 5.0 + 3.0 * rng.random((points, groups))
    costs[np.arange(points), own] = rng.random(points)
    masses = rng.random(points)
    masses /= masses.sum()
    group_mass = 0.5 * np.bincount(own, masses, groups) + 0.5 * rng.dirichlet(np.ones(groups))
    exact = solve_exact(masses, group_mass, costs).value
    value = _shift_value(costs, masses, group_mass, _best_group_shifts(costs, masses, group_mass))
    assert value <= exact * (1 + 1e-12)
    if points <= SHIFT_SAMPLE:
        assert value == pytest.approx(exact, rel=1e-12)
    else:
        assert value >= exact - 1e-3 * abs(exact)
        assert value < exact  # the sample is not the whole: a real, if small, loss


def test_a_huge_crossing_price_is_the_segment_wise_transport(rng):
    points_p, points_q = _scans(rng)
    problems = [
        MatchProblem(p.source_points, p.target_points, crossable=True)
        for p in _problems(points_p)[:2]
    ]
    settings = TransportSettings(solver="network_simplex", prealign="none", max_gap=0.0)
    _, alone_records = transport_matches(points_p, points_q, problems, settings)
    joint, joint_records = transport_matches(points_p, points_q, problems, settings, 1, None, 1e3)
    assert joint_records[0]["crossing"]["transport"]["route"] == "groups alone"
    assert all(record["crossing"]["kept"] == pytest.approx(1.0) for record in joint_records)
    assert (joint.match == np.where(np.isin(joint.source_point, np.arange(200)), 0, 1)).all()
    # each group's cost is its own optimal cost weighted by its mass ½ (p + q)
    share = 0.5 * (np.array([200, 100]) / 300 + np.array([260, 90]) / 350)
    for mass, joint_record, alone_record in zip(share, joint_records, alone_records, strict=True):
        assert joint_record["crossing"]["mass"] == pytest.approx(mass)
        assert joint_record["cost"] == pytest.approx(mass * alone_record["cost"], rel=1e-9)


def test_only_matches_by_shape_are_crossable_and_one_group_is_solved_alone(rng):
    from otmorph.stages.transport import crossing_price

    points_p, points_q = _scans(rng)
    summary = {"by": "shape", "correspondence": {"creation_cost": 2.0}}
    assert crossing_price(summary, TransportSettings()) == pytest.approx(1.0)  # 0.5 λ
    assert crossing_price(summary, TransportSettings(crossing_price=None)) is None
    single = [MatchProblem(np.arange(300), np.arange(430), crossable=True)]
    _, records = transport_matches(points_p, points_q, single, TransportSettings(), 1, None, 1.0)
    assert "crossing" not in records[0]
    with pytest.raises(ValueError, match="crossing_price"):
        TransportSettings(crossing_price=-1.0)
    with pytest.raises(ValueError, match="crossing_price"):
        transport_matches(points_p, points_q, single, TransportSettings(), 1, None, -1.0)
