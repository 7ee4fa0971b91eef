"""Rounding T̂ = ½(T′ + T″): coverage, pair bound, weights, ties, sparse input."""

import numpy as np
import ot
import pytest
from scipy import sparse

from otmorph.transport import round_plan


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
    first, second = round_plan(dense), round_plan(sparse.csr_matrix(dense))
    for name in ("source", "target", "weight"):
        np.testing.assert_array_equal(getattr(first, name), getattr(second, name))


def test_empty_rows_are_refused():
    with pytest.raises(ValueError, match="1 rows hold no mass"):
        round_plan(np.array([[0.5, 0.5], [0.0, 0.0]]))
    with pytest.raises(ValueError, match="non-negative"):
        round_plan(np.array([[0.5, -0.5], [0.5, 0.5]]))
