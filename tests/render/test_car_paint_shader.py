"""The car-paint GLSL shader against the CPU reference, and a lit sphere."""

import numpy as np
import pytest

from otmorph.paints.mixing import FlakeRealiser, interpolatable_flakes
from otmorph.paints.reconstruct import reconstruct_at_angles
from otmorph.paints.statistics import paint_statistics
from otmorph.render.car_paint_renderer import CarPaintRenderer, PaintForRendering, display
from otmorph.synthetic import synthetic_paint

# Stated tolerance: float32 GLSL against float64 numpy, on linear RGB values of
# about 0.001–2, every pixel.
TOLERANCE = 1e-4


@pytest.fixture(scope="module")
def paints():
    measured = [
        synthetic_paint(name, preset="ci", seed=1) for name in ("sparkling_brown", "weak_blue")
    ]
    return measured, [paint_statistics(paint.flakes, levels=3) for paint in measured]


def _rendering(paint, textures):
    return PaintForRendering(
        textures, paint.color_table, paint.diffuse, paint.lobes, paint.clearcoat_ior, paint.grid
    )


@pytest.mark.parametrize(
    ("theta_f", "theta_i", "level"),
    [(0.0, 0.0, 0), (0.31, 0.17, 0), (0.95, 0.61, 0), (1.4, 1.2, 0), (0.5, 0.3, 1), (0.2, 0.1, 2)],
)
def test_flake_term_matches_the_cpu_reference_pixel_by_pixel(paints, theta_f, theta_i, level):
    (paint, _), (statistics, _) = paints
    height, width = statistics.sizes[level]
    renderer = CarPaintRenderer(width, height)
    try:
        renderer.load(_rendering(paint, statistics))
        shader = renderer.flake_quad(theta_f, theta_i, level)
    finally:
        renderer.close()
    reference = reconstruct_at_angles(
        statistics, paint.grid, theta_f, theta_i, level=level, lookup="inverse_cdf"
    )
    assert shader.shape == reference.shape
    np.testing.assert_allclose(shader, reference, rtol=0, atol=TOLERANCE)
    assert reference.max() > 0.01  # a check on something visible


def test_a_realised_mix_matches_the_reference_too(paints):
    measured, statistics = paints
    material, _ = interpolatable_flakes([s.table() for s in statistics])
    first = statistics[0]
    realiser = FlakeRealiser(material, first.random, first.offsets, first.inverse_cdf.shape[1])
    textures = realiser.realise((1.25, -0.25))
    height, width = textures.sizes[0]
    renderer = CarPaintRenderer(width, height)
    try:
        renderer.load(_rendering(measured[0], textures))
        shader = renderer.flake_quad(0.4, 0.25)
    finally:
        renderer.close()
    reference = reconstruct_at_angles(textures, measured[0].grid, 0.4, 0.25, lookup="inverse_cdf")
    np.testing.assert_allclose(shader, reference, rtol=0, atol=TOLERANCE)


def test_inverse_cdf_lookup_picks_almost_always_the_cdf_walk_cluster(paints):
    """The thesis' 500-step inverse CDF differs from the exact walk only near CDF steps."""
    (paint, _), (statistics, _) = paints
    exact = reconstruct_at_angles(statistics, paint.grid, 0.3, 0.2)
    fast = reconstruct_at_angles(statistics, paint.grid, 0.3, 0.2, lookup="inverse_cdf")
    assert np.mean(np.all(exact == fast, axis=-1)) > 0.9


def test_sphere_is_lit_framed_and_coloured_like_its_paint(paints):
    measured, statistics = paints
    renderer = CarPaintRenderer(128, 128)
    means = []
    try:
        for paint, textures in zip(measured, statistics, strict=True):
            renderer.load(_rendering(paint, textures))
            pixels = renderer.sphere(2.0)
            coverage = pixels[:, :, 3]
            assert 0.4 < coverage.mean() < 0.9  # the whole sphere inside the frame
            assert coverage[0].max() == 0 and coverage[-1].max() == 0
            assert np.isfinite(pixels).all() and pixels[:, :, :3].min() >= 0
            picture = display(pixels)
            assert picture.shape == (128, 128, 3) and 0 <= picture.min() <= picture.max() <= 1
            means.append(pixels[coverage > 0, :3].mean(axis=0))
    finally:
        renderer.close()
    brown, blue = means
    assert brown[0] > brown[2] and blue[2] > blue[0]  # red over blue, and the reverse
