"""Transport within matched segments: coverage, pair counts, decay, thread independence."""

import numpy as np
import pytest

from otmorph.plants.segment_transport import MatchProblem, TransportSettings, transport_matches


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
