"""Fidelity measures: sliced W2 against known values and POT, the noise floor."""

import numpy as np
import ot
import pytest

from otmorph.paints.fidelity import slice_fidelity, sliced_wasserstein


def test_sliced_wasserstein_known_values(rng):
    sample = rng.normal(size=(4000, 3))
    assert sliced_wasserstein(sample, sample.copy()) == 0.0
    shifted = sliced_wasserstein(sample, sample + np.array([2.0, 0.0, 0.0]))
    # a shift s projects to s·θ₁; E[θ₁²] = 1/3 over the sphere: SW2 = |s| / √3 (64 directions)
    assert shifted == pytest.approx(2.0 / np.sqrt(3.0), rel=0.1)
    other = rng.normal(size=(4000, 3)) * 1.5
    reference = ot.sliced_wasserstein_distance(sample, other, n_projections=2000, seed=0)
    assert sliced_wasserstein(sample, other) == pytest.approx(reference, rel=0.1)


def test_a_perfect_reconstruction_sits_at_the_noise_floor(rng):
    image = rng.gamma(2.0, 0.05, (64, 64, 3))
    same = slice_fidelity(image, image[::-1])  # the same colours, other places
    assert same["distance"] < 3 * same["noise_floor"]
    darker = slice_fidelity(image, 0.5 * image)
    assert darker["distance"] > 4 * darker["noise_floor"]
    assert darker["lightness_reconstructed"]["mean"] < darker["lightness_original"]["mean"]


def test_unequal_samples_are_refused(rng):
    with pytest.raises(ValueError, match="one size"):
        sliced_wasserstein(rng.normal(size=(10, 3)), rng.normal(size=(11, 3)))
