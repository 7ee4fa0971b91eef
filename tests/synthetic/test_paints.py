"""The synthetic paints: flake physics, visibly different paints, determinism."""

import colorsys

import numpy as np
import pytest

from otmorph.synthetic.paints import PAINT_PRESETS, flake_response, synthetic_paint


@pytest.fixture(scope="module")
def paints():
    return {
        model: synthetic_paint(model, "ci", seed=1)
        for model in ("sparkling_brown", "weak_blue", "flip_flop")
    }


def _bright(pixels, threshold=0.1):
    flat = pixels.reshape(-1, 3)
    return flat[flat.max(axis=1) > threshold]


def _mean_hue(rgb):
    hues = [colorsys.rgb_to_hsv(*color)[0] for color in rgb]
    return np.degrees(np.angle(np.mean(np.exp(2j * np.pi * np.array(hues))))) % 360


def test_deterministic(paints):
    again = synthetic_paint("sparkling_brown", "ci", seed=1)
    np.testing.assert_array_equal(again.flakes, paints["sparkling_brown"].flakes)
    assert not np.array_equal(synthetic_paint("sparkling_brown", "ci", seed=2).flakes, again.flakes)


def test_flake_lifetime_is_the_response_width():
    half_width = np.radians(6.5) / 2
    assert flake_response(0.0, 6.5) == 1.0
    np.testing.assert_allclose(flake_response(half_width, 6.5), 0.5)
    assert flake_response(np.radians(10.0), 6.5) < 0.01  # gone after a few degrees


def test_flakes_light_up_only_near_their_half_vector(paints):
    flakes = paints["sparkling_brown"].flakes
    # a flake bright in one slice is dark in a slice 22.5° away in θ_F
    bright_first = flakes[0].max(axis=2) > 0.5
    assert bright_first.sum() > 20
    assert np.mean(flakes[1].max(axis=2)[bright_first] > 0.5) < 0.05


def test_three_visibly_different_paints(paints):
    brown, blue = paints["sparkling_brown"], paints["weak_blue"]
    brown_sparkle = len(_bright(brown.flakes[0])) / brown.flakes[0][..., 0].size
    blue_sparkle = len(_bright(blue.flakes[0])) / blue.flakes[0][..., 0].size
    assert brown_sparkle > 3 * blue_sparkle
    assert 15 < _mean_hue(_bright(brown.flakes[0])) < 50  # warm
    assert 190 < _mean_hue(_bright(blue.flakes[0], 0.03)) < 250  # blue


def test_flip_flop_hue_turns_with_angle(paints):
    paint = paints["flip_flop"]
    angles = paint.grid.slice_angles().sum(axis=1)
    near, far = np.argmin(angles), np.argmax(angles[:-1])  # the last slices hold few flakes
    hue_near = _mean_hue(_bright(paint.flakes[near]))
    hue_far = _mean_hue(_bright(paint.flakes[far], 0.02))
    assert 100 < hue_near < 170  # green
    assert hue_far - hue_near > 30  # towards blue


def test_all_values_are_finite_non_negative_linear_rgb(paints):
    for paint in paints.values():
        assert np.isfinite(paint.flakes).all() and (paint.flakes >= 0).all()
        assert paint.flakes.shape == (6, 96, 96, 3)
        assert np.isfinite(paint.color_table).all() and (paint.color_table >= 0).all()


def test_full_preset_matches_axf_data():
    preset = PAINT_PRESETS["full"]
    assert preset.size == 480 and preset.grid.num_slices >= 60
    raw_bytes = preset.grid.num_slices * preset.size**2 * 3 * 4
    assert 180e6 < raw_bytes < 200e6  # the thesis' 183.6 MB flake BTF


def test_flake_colours_follow_hsv():
    from otmorph.synthetic.paints import _hsv_to_rgb

    generator = np.random.default_rng(3)
    hues, saturations = generator.uniform(-90, 450, 500), generator.random(500)
    expected = (
        np.array(
            [
                colorsys.hsv_to_rgb((h % 360) / 360, s, 1.0)
                for h, s in zip(hues, saturations, strict=True)
            ]
        )
        ** 2.2
    )
    np.testing.assert_allclose(_hsv_to_rgb(hues, saturations), expected, atol=1e-12)
