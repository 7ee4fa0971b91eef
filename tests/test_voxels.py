"""Voxel grids: one key per cell, centroids that are their members' means."""

import numpy as np
import pytest

from otmorph.voxels import cell_keys, voxel_centroids


def _cells(points, cell, origin):
    return [tuple(row) for row in np.floor((points - origin) / cell).astype(int)]


@pytest.mark.parametrize("spread", [1.0, 1e9])  # 1e9: more cells than an int64 numbers
def test_points_share_a_key_exactly_when_they_share_a_cell(rng, spread):
    points = rng.normal(size=(400, 3)) * [1.0, 1.0, spread]
    cell = 0.3
    keys = cell_keys(points, cell)
    cells = _cells(points, cell, points.min(axis=0))
    for i in range(0, 400, 7):
        for j in range(0, 400, 11):
            assert (keys[i] == keys[j]) == (cells[i] == cells[j])


def test_keys_follow_the_given_origin_and_refuse_a_bad_cell(rng):
    points = rng.random((50, 3))
    shifted = cell_keys(points + 10.0, 0.25, origin=np.full(3, 10.0))
    np.testing.assert_array_equal(shifted, cell_keys(points, 0.25, origin=np.zeros(3)))
    with pytest.raises(ValueError, match="cell: expected a positive size, received 0"):
        cell_keys(points, 0)


def test_centroids_are_the_means_of_their_cells(rng):
    points = rng.random((1000, 3)) * 4
    centroids, cell_of_point, counts = voxel_centroids(points, 1.0)
    assert counts.sum() == 1000 and len(centroids) == len(counts) <= 64
    for index in range(len(centroids)):
        members = points[cell_of_point == index]
        assert len(members) == counts[index]
        np.testing.assert_allclose(centroids[index], members.mean(axis=0), rtol=1e-12)
        assert len(set(_cells(members, 1.0, points.min(axis=0)))) == 1
