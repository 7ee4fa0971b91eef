"""Synthetic measured car paints from a physical flake model.

A metallic paint's flake BTF comes from tiny mirror flakes embedded in the
base coat. Each flake covers one pixel, has a normal tilted from the surface
normal (azimuth uniform, tilt half-normal with a per-paint spread) and a
colour from the paint's flake-colour distribution. In the slice for
(θ_F, θ_I) the half vector lies at θ_F from the normal; a flake lights up
with a Gaussian response in the angle δ between its normal and that half
vector, whose full width at half maximum is the flake's angular lifetime
(≈ 6.5°, Rump et al. via thesis §2.3). Flake brightness falls slightly with
θ_I (clear-coat transmission), and interference ("flip-flop") pigments shift
hue with angle. The colour table χ(θ_h, θ_i) carries the large-scale tint.

Values are linear Rec.709 RGB (D65), non-negative.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from otmorph.io.paints import PaintMeasurement
from otmorph.paints.slice_grid import SliceGrid


@dataclass(frozen=True)
class PaintModel:
    """Parameters of one synthetic paint.

    Attributes
    ----------
    diffuse : float
        Lambertian albedo a.
    lobes : tuple of (specular, spread, f0)
        Cook-Torrance lobes.
    clearcoat_ior : float
    table_colors : ((r, g, b), (r, g, b))
        χ at θ_h = 0° and at θ_h = 90° (linear RGB); χ blends between them.
    flake_density : float
        Fraction of pixels holding a flake, (0, 1].
    flake_intensity : float
        Peak flake radiance (relative).
    tilt_spread_deg : float
        Spread of the flake tilt (half-normal σ), degrees.
    lifetime_deg : float
        Angular lifetime (FWHM of the response), degrees.
    hue_deg, hue_spread_deg : float
        Mean and spread of the flake hue.
    saturation : float
        Mean flake saturation, [0, 1].
    hue_shift_deg : float
        Hue added at θ_F + θ_I = 90° (flip-flop); 0 for plain metallics.
    """

    diffuse: float
    lobes: tuple[tuple[float, float, float], ...]
    clearcoat_ior: float
    table_colors: tuple[tuple[float, float, float], tuple[float, float, float]]
    flake_density: float
    flake_intensity: float
    tilt_spread_deg: float
    lifetime_deg: float
    hue_deg: float
    hue_spread_deg: float
    saturation: float
    hue_shift_deg: float = 0.0


PAINT_MODELS: dict[str, PaintModel] = {
    # Strongly sparkling brown: dense, bright, warm flakes.
    "sparkling_brown": PaintModel(
        diffuse=0.06,
        lobes=((0.55, 0.06, 0.92), (0.22, 0.18, 0.30), (0.08, 0.45, 0.05)),
        clearcoat_ior=1.52,
        table_colors=((0.34, 0.16, 0.06), (0.20, 0.09, 0.035)),
        flake_density=0.55,
        flake_intensity=2.4,
        tilt_spread_deg=30.0,
        lifetime_deg=6.5,
        hue_deg=32.0,
        hue_spread_deg=7.0,
        saturation=0.55,
    ),
    # Weakly sparkling blue: sparse, dim, cool flakes.
    "weak_blue": PaintModel(
        diffuse=0.08,
        lobes=((0.45, 0.08, 0.90), (0.18, 0.22, 0.25), (0.05, 0.50, 0.04)),
        clearcoat_ior=1.50,
        table_colors=((0.05, 0.12, 0.42), (0.03, 0.07, 0.26)),
        flake_density=0.18,
        flake_intensity=0.6,
        tilt_spread_deg=25.0,
        lifetime_deg=6.5,
        hue_deg=218.0,
        hue_spread_deg=10.0,
        saturation=0.35,
    ),
    # Green-to-blue flip-flop: interference flakes whose hue turns with angle.
    "flip_flop": PaintModel(
        diffuse=0.05,
        lobes=((0.50, 0.07, 0.92), (0.20, 0.20, 0.28), (0.06, 0.48, 0.05)),
        clearcoat_ior=1.53,
        table_colors=((0.05, 0.30, 0.12), (0.04, 0.10, 0.35)),
        flake_density=0.40,
        flake_intensity=1.6,
        tilt_spread_deg=30.0,
        lifetime_deg=6.5,
        hue_deg=135.0,
        hue_spread_deg=6.0,
        saturation=0.7,
        hue_shift_deg=95.0,
    ),
}


@dataclass(frozen=True)
class PaintPreset:
    """Resolution of a synthetic paint: slice size, slice grid, colour-table size."""

    size: int
    grid: SliceGrid
    table_size: int


PAINT_PRESETS: dict[str, PaintPreset] = {
    "ci": PaintPreset(96, SliceGrid(4, 3, 3, (0, 3, 5, 6)), 8),
    # As the thesis' AxF data: 68 slices of 480 × 480.
    "full": PaintPreset(
        480, SliceGrid(8, 11, 11, (0, 8, 16, 24, 32, 40, 47, 53, 58, 62, 65, 68)), 32
    ),
}


def synthetic_paint(
    model: str, preset: str = "ci", seed: int = 0, on_slice: Callable[[int], None] | None = None
) -> PaintMeasurement:
    """Generate a measured-looking paint, deterministic by seed.

    Parameters
    ----------
    model : str
        A key of :data:`PAINT_MODELS`.
    preset : str
        A key of :data:`PAINT_PRESETS`.
    seed : int
    on_slice : callable, optional
        Called with the number of slices done after each slice (progress).

    Returns
    -------
    PaintMeasurement
    """
    if model not in PAINT_MODELS:
        raise ValueError(f"model: expected one of {sorted(PAINT_MODELS)}, received {model!r}")
    if preset not in PAINT_PRESETS:
        raise ValueError(f"preset: expected one of {sorted(PAINT_PRESETS)}, received {preset!r}")
    paint, resolution = PAINT_MODELS[model], PAINT_PRESETS[preset]
    rng = np.random.default_rng([seed, 4099])
    pixels = resolution.size * resolution.size
    flake_count = max(1, round(paint.flake_density * pixels))
    positions = rng.choice(pixels, size=flake_count, replace=False)
    tilt = np.abs(rng.normal(0.0, np.radians(paint.tilt_spread_deg), flake_count))
    azimuth = rng.uniform(0.0, 2 * np.pi, flake_count)
    normals = np.column_stack(
        [np.sin(tilt) * np.cos(azimuth), np.sin(tilt) * np.sin(azimuth), np.cos(tilt)]
    )
    hue = paint.hue_deg + rng.normal(0.0, paint.hue_spread_deg, flake_count)
    saturation = np.clip(paint.saturation + rng.normal(0.0, 0.08, flake_count), 0.0, 1.0)
    brightness = paint.flake_intensity * np.exp(rng.normal(0.0, 0.35, flake_count))

    angles = resolution.grid.slice_angles()
    flakes = np.empty((len(angles), resolution.size, resolution.size, 3), dtype=np.float32)
    for index, (theta_f, theta_i) in enumerate(angles):
        half_vector = np.array([np.sin(theta_f), 0.0, np.cos(theta_f)])
        delta = np.arccos(np.clip(normals @ half_vector, -1.0, 1.0))
        response = flake_response(delta, paint.lifetime_deg) * (1.0 - 0.35 * np.sin(theta_i) ** 2)
        shifted_hue = hue + paint.hue_shift_deg * (theta_f + theta_i) / (0.5 * np.pi)
        colors = _hsv_to_rgb(shifted_hue, saturation)
        background = np.abs(rng.normal(0.0, 0.004, (pixels, 3)))
        image = background
        image[positions] += (brightness * response)[:, None] * colors
        flakes[index] = image.reshape(resolution.size, resolution.size, 3)
        if on_slice is not None:
            on_slice(index + 1)

    theta_h = np.linspace(0.0, 1.0, resolution.table_size)[None, :, None]
    theta_i = np.linspace(0.0, 1.0, resolution.table_size)[:, None, None]
    near, far = (np.array(color) for color in paint.table_colors)
    table = (1 - theta_h) * near + theta_h * far
    table = table * (1.0 - 0.1 * theta_i)
    return PaintMeasurement(
        diffuse=paint.diffuse,
        lobes=np.array(paint.lobes, dtype=np.float64),
        clearcoat_ior=paint.clearcoat_ior,
        grid=resolution.grid,
        color_table=table.astype(np.float32),
        flakes=flakes,
    )


def flake_response(delta: np.ndarray, lifetime_deg: float) -> np.ndarray:
    """Relative radiance of a mirror flake whose normal is ``delta`` radians from the half vector.

    A Gaussian in ``delta`` whose full width at half maximum is the angular
    lifetime ``lifetime_deg`` (degrees); 1 at ``delta = 0``.
    """
    sigma = np.radians(lifetime_deg) / (2.0 * np.sqrt(2.0 * np.log(2.0)))
    return np.exp(-0.5 * (np.asarray(delta) / sigma) ** 2)


def _hsv_to_rgb(hue_deg: np.ndarray, saturation: np.ndarray) -> np.ndarray:
    """(n,) hue in degrees, (n,) saturation → (n, 3) linear RGB at value 1.

    The HSV ramp is perceptual (gamma-encoded); flakes are linear, hence the 2.2 power.
    """
    sector = np.mod(np.asarray(hue_deg, dtype=np.float64), 360.0) / 60.0
    saturation = np.asarray(saturation, dtype=np.float64)
    # Distance of each channel's hue centre (R 0°, G 120°, B 240°), HSV's piecewise ramp.
    k = np.mod(np.array([5.0, 3.0, 1.0])[None, :] + sector[:, None], 6.0)
    ramp = np.clip(np.minimum(k, 4.0 - k), 0.0, 1.0)
    rgb = 1.0 - saturation[:, None] * ramp
    return rgb**2.2
