"""Point pairs of plans: T̂ = ½(T′ + T″) (coverage, bound, weights, ties, sparse input) and
the entries of basic plans."""

import numpy as np
import ot
import pytest
from scipy import sparse

from otmorph.transport import plan_pairs, round_plan


def test_every_point_used_and_at_most_n_plus_m_pairs(rng):
    for n, m in ((20, 20), (15, 40), (50, 9)):
        plan = ot.emd(
            np.full(n, 1 / n),
            np.full(m, 1 / m),
            ot.dist(rng.normal(size=(n, 3)), rng.normal(size=(m, 3))),
        )
        pairs = round_plan(plan)
        assert set(pairs.source) == set(range(n)) and set(pairs.target) == set(range(m))
        assert len(pairs.source) <= n + m
        np.testing.assert_allclose(pairs.weight.sum(), (n + m) / 2)
        assert set(np.unique(pairs.weight)) <= {0.5, 1.0}


def test_row_and_column_maxima_and_ties():
    plan = np.array([[0.3, 0.3, 0.0], [0.0, 0.1, 0.3]])
    pairs = round_plan(plan)
    found = {
        (int(s), int(t)): float(w)
        for s, t, w in zip(pairs.source, pairs.target, pairs.weight, strict=True)
    }
    # row 0: tie → column 0; row 1: column 2; column 0: row 0; column 1: row 0; column 2: row 1
    assert found == {(0, 0): 1.0, (0, 1): 0.5, (1, 2): 1.0}


def test_sparse_and_dense_agree(rng):
    dense = rng.random((30, 25)) * (rng.random((30, 25)) < 0.3)
    dense[np.arange(25), np.arange(25)] += 0.01  # every row and column non-empty
    dense[25:, 0] += 0.02
    _assert_same_pairs(round_plan(dense), round_plan(sparse.csr_matrix(dense)))


def _assert_same_pairs(first, second):
    for name in ("source", "target", "weight"):
        np.testing.assert_array_equal(getattr(first, name), getattr(second, name))


@pytest.mark.parametrize("pairs_of", [round_plan, plan_pairs])
def test_empty_rows_and_negative_entries_are_refused(pairs_of):
    with pytest.raises(ValueError, match="1 rows hold no mass"):
        pairs_of(np.array([[0.5, 0.5], [0.0, 0.0]]))
    with pytest.raises(ValueError, match="non-negative"):
        pairs_of(np.array([[0.5, -0.5], [0.5, 0.5]]))


def test_a_basic_plan_keeps_every_entry_and_its_marginals(rng):
    for n, m in ((20, 30), (40, 40), (9, 50)):
        a, b = rng.dirichlet(np.ones(n)), rng.dirichlet(np.ones(m))
        plan = ot.emd(a, b, ot.dist(rng.normal(size=(n, 3)), rng.normal(size=(m, 3))))
        pairs = plan_pairs(sparse.csr_matrix(plan))
        rows, columns = np.nonzero(plan > 0)
        assert len(pairs.source) == len(rows) <= n + m - 1
        assert set(zip(pairs.source, pairs.target, strict=True)) == set(
            zip(rows, columns, strict=True)
        )
        np.testing.assert_allclose(np.bincount(pairs.source, pairs.weight, n), a, atol=1e-12)
        np.testing.assert_allclose(np.bincount(pairs.target, pairs.weight, m), b, atol=1e-12)
        # T̂'s pairs are entries of the plan, so a basic plan's pairs hold them all
        rounded = round_plan(plan)
        assert set(zip(rounded.source, rounded.target, strict=True)) <= set(
            zip(pairs.source, pairs.target, strict=True)
        )


def test_a_split_point_keeps_every_path_that_t_hat_drops():
    # 2 → 3 points on a line: the middle target takes half of each source
    x, y = np.array([[0.0], [1.0]]), np.array([[0.0], [0.5], [1.0]])
    plan = ot.emd(np.full(2, 1 / 2), np.full(3, 1 / 3), ot.dist(x, y))
    pairs, rounded = plan_pairs(plan), round_plan(plan)
    assert {(int(s), int(t)) for s, t in zip(pairs.source, pairs.target, strict=True)} == {
        (0, 0),
        (0, 1),
        (1, 1),
        (1, 2),
    }
    assert len(rounded.source) == 3  # one of the middle target's two sources is lost


def test_a_denser_plan_is_rounded_to_t_hat(rng):
    plan = rng.random((12, 15)) + 1e-3  # entropic: positive everywhere
    _assert_same_pairs(plan_pairs(plan), round_plan(plan))
