"""Colour conversions: exact inverses, white and black, a known grey."""

import numpy as np
import pytest

from otmorph.paints.color import (
    lab_to_linear_rgb,
    linear_rgb_to_lab,
    linear_to_srgb,
    srgb_to_linear,
)


def test_round_trips_are_exact(rng):
    colors = rng.uniform(-0.1, 3.0, (2000, 3))  # HDR flakes and slightly negative noise
    np.testing.assert_allclose(lab_to_linear_rgb(linear_rgb_to_lab(colors)), colors, atol=1e-12)
    encoded = rng.uniform(0, 1, (2000, 3))
    np.testing.assert_allclose(linear_to_srgb(srgb_to_linear(encoded)), encoded, atol=1e-12)


def test_reference_values():
    np.testing.assert_allclose(linear_rgb_to_lab(np.ones(3)), [100.0, 0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(linear_rgb_to_lab(np.zeros(3)), [0.0, 0.0, 0.0], atol=1e-12)
    grey = linear_rgb_to_lab(np.full(3, 0.5))
    np.testing.assert_allclose(grey, [116 * 0.5 ** (1 / 3) - 16, 0.0, 0.0], atol=1e-9)
    assert srgb_to_linear(np.array([0.5]))[0] == pytest.approx(0.214041, abs=1e-6)


def test_bad_shape_is_refused():
    with pytest.raises(ValueError, match=r"\(…, 3\)"):
        linear_rgb_to_lab(np.zeros((4, 2)))
