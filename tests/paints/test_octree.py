"""Density-based octree pruning (Algorithm 1) on a hand-built octree, and cluster invariants."""

import numpy as np
import pytest

from otmorph.paints.octree import default_depth, octree_clusters


def _cell(rng, corner, count, spread=0.08):
    """``count`` colours inside a 0.08-wide box at ``corner`` of a depth-2 cell (side 0.25)."""
    return np.asarray(corner, dtype=float) * 0.25 + rng.uniform(0, spread, (count, 3))


def _hand_built(rng):
    """Depth 2 in [0, 1]³. Octant A = 4 cells of 10 colours (balanced); octant B = cells of
    37, 1, 1, 1 colours (unbalanced). All boxes are narrower than half a cell, so every
    density is count / (cell / 2)³: A's disparity 5 units, B's 8 units."""
    a = [_cell(rng, corner, 10) for corner in ((0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1))]
    a[0][0] = 0.0  # the data's box is exactly [0, 1]³
    top = 1.0 - rng.uniform(0, 0.08, (37, 3))
    top[0] = 1.0
    b = [top] + [np.array([corner]) * 0.25 + 0.125 for corner in ((2, 3, 3), (3, 2, 3), (3, 3, 2))]
    return np.concatenate(a), np.concatenate(b)


def test_the_most_balanced_node_merges_first(rng):
    a, b = _hand_built(rng)
    colors = np.concatenate([a, b])
    assert len(octree_clusters(colors, max_clusters=8, depth=2)) == 8  # nothing to prune
    clusters = octree_clusters(colors, max_clusters=5, depth=2)
    # A (disparity 5) became one cluster; B (disparity 8) kept its four cells
    assert sorted(clusters.counts.tolist()) == [1, 1, 1, 37, 40]
    merged = int(np.flatnonzero(clusters.counts == 40)[0])
    np.testing.assert_array_equal(clusters.labels[: len(a)], merged)
    np.testing.assert_allclose(clusters.low[merged], a.min(axis=0))
    np.testing.assert_allclose(clusters.high[merged], a.max(axis=0))
    # next B merges (its parent, the root, is no candidate while B is inner), then the root
    assert sorted(octree_clusters(colors, max_clusters=2, depth=2).counts.tolist()) == [40, 40]
    assert octree_clusters(colors, max_clusters=1, depth=2).counts.tolist() == [80]


def test_cluster_invariants(rng):
    colors = np.concatenate([rng.normal(0, 1, (4000, 3)), rng.normal(6, 0.3, (500, 3))])
    clusters = octree_clusters(colors, max_clusters=50)
    assert 1 <= len(clusters) <= 50 and clusters.depth == default_depth(4500) == 4
    assert clusters.probabilities.sum() == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_array_equal(
        np.bincount(clusters.labels, minlength=len(clusters)), clusters.counts
    )
    for index in range(len(clusters)):  # every box contains its colours
        mine = colors[clusters.labels == index]
        assert (mine >= clusters.low[index]).all() and (mine <= clusters.high[index]).all()
    again = octree_clusters(colors.copy(), max_clusters=50)
    np.testing.assert_array_equal(again.labels, clusters.labels)


def test_depth_follows_the_pixel_count():
    assert [default_depth(n) for n in (1, 63, 64, 511, 512, 230400)] == [1, 1, 2, 2, 3, 5]


def test_bad_input_is_refused(rng):
    with pytest.raises(ValueError, match="max_clusters"):
        octree_clusters(rng.normal(size=(10, 3)), max_clusters=0)
    with pytest.raises(ValueError, match="depth"):
        octree_clusters(rng.normal(size=(10, 3)), depth=21)
    with pytest.raises(ValueError, match="colors"):
        octree_clusters(np.zeros((0, 3)))
