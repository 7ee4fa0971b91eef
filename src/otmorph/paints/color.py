"""Colour spaces: sRGB ↔ linear Rec.709 RGB ↔ CIE XYZ ↔ CIELAB (D65), vectorised.

Flake slices are stored as linear Rec.709 RGB (sRGB primaries, D65 white,
no transfer curve; see :mod:`otmorph.io.paints`). The statistics and the
mixing work in CIELAB relative to the D65 white of Rec.709 (X_n, Y_n, Z_n) =
(0.95047, 1, 1.08883), so a linear value of 1 in all channels is L* = 100.
Flakes brighter than white (HDR) get L* > 100; the conversions are exact
inverses of each other for any finite input (the cube root is odd-extended
for negative XYZ).
"""

from __future__ import annotations

import numpy as np

from otmorph.arrays import product_without_blas

# IEC 61966-2-1 (sRGB) primaries, D65; rows give X, Y, Z.
RGB_TO_XYZ = np.array(
    [
        [0.4124564, 0.3575761, 0.1804375],
        [0.2126729, 0.7151522, 0.0721750],
        [0.0193339, 0.1191920, 0.9503041],
    ]
)
XYZ_TO_RGB = np.linalg.inv(RGB_TO_XYZ)
WHITE_D65 = RGB_TO_XYZ @ np.ones(3)  # (0.95047, 1.0, 1.08883)
_RGB_TO_RELATIVE_XYZ = RGB_TO_XYZ / WHITE_D65[:, None]  # XYZ / white in one step
_DELTA = 6.0 / 29.0


def srgb_to_linear(values: np.ndarray) -> np.ndarray:
    """The sRGB transfer curve undone: encoded (…, 3) in [0, 1] → linear."""
    values = np.asarray(values, dtype=np.float64)
    return np.where(values <= 0.04045, values / 12.92, ((values + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(values: np.ndarray) -> np.ndarray:
    """Linear (…, 3) → sRGB encoded (values above 1 stay above 1)."""
    values = np.asarray(values, dtype=np.float64)
    return np.where(
        values <= 0.0031308, 12.92 * values, 1.055 * np.maximum(values, 0) ** (1 / 2.4) - 0.055
    )


def linear_rgb_to_lab(rgb: np.ndarray) -> np.ndarray:
    """Linear Rec.709 RGB (…, 3) → CIELAB (…, 3), L* in [0, 100] for [0, 1] input."""
    rgb = np.asarray(rgb, dtype=np.float64)
    if rgb.shape[-1:] != (3,):
        raise ValueError(f"rgb: expected (…, 3) colours, received shape {rgb.shape}")
    # One contiguous row per channel and in-place sums: this runs on every pixel of every
    # mip level of every slice, where temporaries cost three times the arithmetic.
    channels = rgb.reshape(-1, 3).T.copy()
    f = np.empty_like(channels)
    for row in range(3):
        value = channels[0] * _RGB_TO_RELATIVE_XYZ[row, 0]
        value += channels[1] * _RGB_TO_RELATIVE_XYZ[row, 1]
        value += channels[2] * _RGB_TO_RELATIVE_XYZ[row, 2]
        linear_part = np.abs(value) <= _DELTA**3
        f[row] = np.cbrt(value)
        f[row, linear_part] = value[linear_part] / (3 * _DELTA**2) + 4.0 / 29.0
    lab = np.empty(rgb.shape, dtype=np.float64)
    flat = lab.reshape(-1, 3)
    flat[:, 0] = 116.0 * f[1] - 16.0
    flat[:, 1] = 500.0 * (f[0] - f[1])
    flat[:, 2] = 200.0 * (f[1] - f[2])
    return lab


def lab_to_linear_rgb(lab: np.ndarray) -> np.ndarray:
    """CIELAB (…, 3) → linear Rec.709 RGB (…, 3); the exact inverse of :func:`linear_rgb_to_lab`."""
    lab = np.asarray(lab, dtype=np.float64)
    fy = (lab[..., 0] + 16.0) / 116.0
    f = np.stack([fy + lab[..., 1] / 500.0, fy, fy - lab[..., 2] / 200.0], axis=-1)
    xyz = np.where(np.abs(f) > _DELTA, f**3, 3 * _DELTA**2 * (f - 4.0 / 29.0))
    return _apply(XYZ_TO_RGB, xyz * WHITE_D65)


def _apply(matrix: np.ndarray, values: np.ndarray) -> np.ndarray:
    """``matrix`` applied to the last axis of (…, 3) colours."""
    values = np.asarray(values, dtype=np.float64)
    if values.shape[-1:] != (3,):
        raise ValueError(f"values: expected (…, 3) colours, received shape {values.shape}")
    return product_without_blas(values, matrix.T)
