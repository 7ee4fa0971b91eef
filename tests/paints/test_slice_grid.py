import numpy as np
import pytest

from otmorph.paints.slice_grid import SliceGrid


def test_axf_layout_of_68_slices():
    grid = SliceGrid(8, 11, 11, (0, 8, 16, 24, 32, 40, 47, 53, 58, 62, 65, 68))
    assert grid.num_slices == 68
    indices = grid.slice_indices()
    assert indices.shape == (68, 2)
    # row i holds LUT[i+1] - LUT[i] slices with θ_F indices 0, 1, ...
    np.testing.assert_array_equal(np.bincount(indices[:, 1]), np.diff(grid.thetaFI_sliceLUT))
    np.testing.assert_array_equal(indices[40:47, 0], np.arange(7))
    angles = np.degrees(grid.slice_angles())
    np.testing.assert_allclose(angles[1], [11.25, 0.0])
    assert SliceGrid.from_dict(grid.to_dict()) == grid


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        ((4, 3, 4, (0, 1, 2, 3, 4)), "max_thetaI: expected at most"),
        ((4, 3, 3, (1, 2, 3, 4)), "must start at 0"),
        ((4, 3, 3, (0, 5, 6, 7)), "rows hold \\[5, 1, 1\\]"),
        ((4, 3, 3, (0, 2, 2, 3)), "rows hold \\[2, 0, 1\\]"),
        ((0, 3, 3, (0, 1, 2, 3)), "num_thetaF: expected a positive integer"),
    ],
)
def test_invalid_grids(arguments, message):
    with pytest.raises(ValueError, match=message):
        SliceGrid(*arguments)
