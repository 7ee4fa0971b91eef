"""Paint statistics: mip levels, CDF and inverse CDF, textures, reconstruction (χ²), determinism."""

import numpy as np
import pytest
from scipy.stats import chi2

from otmorph.paints.reconstruct import reconstruct_at_angles, reconstruct_slice
from otmorph.paints.statistics import cluster_of, mip_levels, paint_statistics
from otmorph.synthetic import synthetic_paint


@pytest.fixture(scope="module")
def paint():
    return synthetic_paint("sparkling_brown", preset="ci", seed=1)


@pytest.fixture(scope="module")
def statistics(paint):
    return paint_statistics(paint.flakes)


def test_mip_levels_average_blocks(rng):
    image = rng.random((8, 6, 3))
    levels = mip_levels(image)
    assert [level.shape[:2] for level in levels] == [(8, 6), (4, 3), (2, 1), (1, 1)]
    np.testing.assert_allclose(levels[1][0, 0], image[:2, :2].mean(axis=(0, 1)))
    np.testing.assert_allclose(levels[2][0, 0], levels[1][:2, :2].mean(axis=(0, 1)))


def test_textures_hold_every_slice_and_level(paint, statistics):
    slices = paint.flakes.shape[0]
    levels = len(statistics.clusters)
    assert levels == 7 and statistics.sizes[0] == (96, 96) and statistics.sizes[-1] == (1, 1)
    assert statistics.cdf.shape == (levels * slices, 50)
    assert statistics.box_corners.shape == (levels * slices, 100, 3)
    assert statistics.inverse_cdf.shape == (levels * slices, 500)
    for level in range(levels):
        for index in range(slices):
            row = statistics.row(level, index)
            clusters = statistics.clusters[level][index]
            assert clusters.probabilities.sum() == pytest.approx(1.0, abs=1e-12)
            cdf = statistics.cdf[row]
            assert (np.diff(cdf) >= 0).all() and cdf[-1] == 1.0
            np.testing.assert_allclose(
                cdf[: len(clusters)], np.cumsum(clusters.probabilities), atol=1e-6
            )
            np.testing.assert_array_equal(cdf[len(clusters) :], 1.0)  # padding repeats 1
            np.testing.assert_allclose(
                statistics.box_corners[row, 0 : 2 * len(clusters) : 2], clusters.low, rtol=1e-6
            )


def test_the_inverse_cdf_agrees_with_the_cdf(statistics):
    steps = (np.arange(500) + 0.5) / 500
    for row in range(len(statistics.cdf)):
        inverse = statistics.inverse_cdf[row]
        np.testing.assert_array_equal(inverse, cluster_of(statistics.cdf[row], steps))
        # each cluster gets its probability's share of the steps, to one step
        shares = np.bincount(inverse, minlength=50) / 500
        probabilities = np.diff(np.r_[0.0, statistics.cdf[row].astype(np.float64)])
        assert np.abs(shares - probabilities).max() <= 1 / 500 + 1e-6


def test_reconstruction_draws_clusters_with_their_probabilities(statistics):
    colors, clusters = reconstruct_slice(statistics, 2, size=(480, 480), return_clusters=True)
    assert colors.shape == (480, 480, 3) and np.isfinite(colors).all()
    probabilities = statistics.clusters[0][2].probabilities
    observed = np.bincount(clusters.ravel(), minlength=len(probabilities))
    expected = probabilities * clusters.size
    statistic = float(((observed - expected) ** 2 / expected).sum())
    # χ² test at level 0.001 with l − 1 degrees of freedom
    assert statistic < chi2.ppf(0.999, len(probabilities) - 1), statistic
    row = statistics.row(0, 2)
    low = statistics.box_corners[row, 2 * clusters]
    high = statistics.box_corners[row, 2 * clusters + 1]
    from otmorph.paints.color import linear_rgb_to_lab

    lab = linear_rgb_to_lab(colors)
    assert ((lab >= low - 1e-3) & (lab <= high + 1e-3)).all()  # colours inside their boxes


def test_blending_between_angle_steps(statistics, paint):
    grid = paint.grid
    step = 0.5 * np.pi / grid.num_thetaF
    exact = reconstruct_at_angles(statistics, grid, theta_f=step, theta_i=0.0)
    np.testing.assert_array_equal(exact, reconstruct_slice(statistics, 1))
    halfway = reconstruct_at_angles(statistics, grid, theta_f=0.5 * step, theta_i=0.0)
    np.testing.assert_allclose(
        halfway, 0.5 * (reconstruct_slice(statistics, 0) + reconstruct_slice(statistics, 1))
    )


def test_deterministic(paint, statistics):
    again = paint_statistics(paint.flakes, workers=2)  # and independent of the workers
    for name in ("cdf", "inverse_cdf", "box_corners", "random"):
        np.testing.assert_array_equal(getattr(again, name), getattr(statistics, name))


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="flakes"):
        paint_statistics(np.zeros((2, 4, 4)))
    with pytest.raises(ValueError, match="finite"):
        paint_statistics(np.full((1, 2, 2, 3), np.nan))
