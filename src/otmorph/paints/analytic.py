"""The analytic part of a paint (diffuse, Cook-Torrance lobes, clear coat, colour table) mixed.

§3.4.2: the coefficients are inter- and extrapolated linearly, the colour
table χ(θ_h, θ_i) linearly in CIELAB. Linear weights with a sum of 1 give
back a paint's own values exactly at a unit weight vector; outside [0, 1]
they can leave the physical range, so the realised values are clamped to it
and every clamp is reported:

=================  ==========================================
diffuse a          ≥ 0
specular s_k       ≥ 0
spread α_k         ≥ 1e-3 (the Beckmann distribution needs α > 0)
F0_k               in [0, 1]
clear-coat IOR     ≥ 1
colour table       L* ≥ 0 in CIELAB, then linear RGB ≥ 0
=================  ==========================================
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from otmorph.paints.color import lab_to_linear_rgb, linear_rgb_to_lab

MINIMUM_SPREAD = 1e-3
LOBE_FIELDS = ("specular", "spread", "f0")
# (lower, upper) bound per lobe column
_LOBE_BOUNDS = ((0.0, np.inf), (MINIMUM_SPREAD, np.inf), (0.0, 1.0))


@dataclass(frozen=True)
class AnalyticParameters:
    """The analytic parameters of one paint (AxF CarPaint2 names in brackets).

    Attributes
    ----------
    diffuse : float
        Lambertian albedo a (CT_diffuse).
    lobes : (K, 3) float64
        Per lobe specular s_k, spread α_k, F0_k (CT_coeffs, CT_spreads, CT_F0s).
    clearcoat_ior : float
    color_table : (rows, columns, 3) float64
        χ(θ_h, θ_i), linear Rec.709 RGB.
    """

    diffuse: float
    lobes: np.ndarray
    clearcoat_ior: float
    color_table: np.ndarray

    def to_dict(self) -> dict:
        """The scalar parameters as plain values (the colour table goes in a texture)."""
        return {
            "diffuse": float(self.diffuse),
            "lobes": [
                {name: float(value) for name, value in zip(LOBE_FIELDS, lobe, strict=True)}
                for lobe in self.lobes
            ],
            "clearcoat_ior": float(self.clearcoat_ior),
        }


def lobes_from_dicts(lobes: list[dict]) -> np.ndarray:
    """(K, 3) float64 from per-lobe ``{specular, spread, f0}`` dictionaries (``to_dict``'s form)."""
    return np.array(
        [[float(lobe[name]) for name in LOBE_FIELDS] for lobe in lobes], dtype=np.float64
    ).reshape(-1, 3)


def mix_analytic(
    paints: list[AnalyticParameters], weights, names: list[str] | None = None
) -> tuple[AnalyticParameters, list[str]]:
    """The analytic parameters realised at ``weights`` (one per paint, summing to 1).

    Parameters
    ----------
    paints : list of AnalyticParameters
        With equal lobe counts and colour-table sizes.
    weights : (P,) array_like
    names : list of str, optional
        The paints' names, for the messages.

    Returns
    -------
    AnalyticParameters
        The realised, clamped parameters.
    list of str
        What was clamped (empty when nothing was), e.g. ``"lobes[0].f0"``,
        ``"color_table: 12 texels"``.
    """
    names = names or [f"paint {index}" for index in range(len(paints))]
    weights = np.asarray(weights, dtype=np.float64)
    if weights.shape != (len(paints),):
        raise ValueError(
            f"weights: expected one per paint ({len(paints)}), received shape {weights.shape}"
        )
    for name, paint in zip(names[1:], paints[1:], strict=True):
        if paint.lobes.shape != paints[0].lobes.shape:
            raise ValueError(
                f"paint {name!r}: expected {len(paints[0].lobes)} lobes like {names[0]!r}, "
                f"found {len(paint.lobes)}"
            )
        if paint.color_table.shape != paints[0].color_table.shape:
            raise ValueError(
                f"paint {name!r}: expected a colour table of {paints[0].color_table.shape[:2]} "
                f"like {names[0]!r}, found {paint.color_table.shape[:2]}"
            )
    clamped = []

    def weighted(values):
        total = values[0] * weights[0]
        for value, weight in zip(values[1:], weights[1:], strict=True):
            total = total + value * weight
        return total

    diffuse = float(weighted([paint.diffuse for paint in paints]))
    if diffuse < 0:
        clamped.append("diffuse")
        diffuse = 0.0
    ior = float(weighted([paint.clearcoat_ior for paint in paints]))
    if ior < 1:
        clamped.append("clearcoat_ior")
        ior = 1.0
    lobes = weighted([np.asarray(paint.lobes, dtype=np.float64) for paint in paints])
    for lobe in range(len(lobes)):
        for column, (lower, upper) in enumerate(_LOBE_BOUNDS):
            value = lobes[lobe, column]
            if not lower <= value <= upper:
                clamped.append(f"lobes[{lobe}].{LOBE_FIELDS[column]}")
                lobes[lobe, column] = min(max(value, lower), upper)
    table = _mix_color_tables([paint.color_table for paint in paints], weights, clamped)
    return AnalyticParameters(diffuse, lobes, ior, table), clamped


def _mix_color_tables(tables, weights, clamped) -> np.ndarray:
    unit = np.flatnonzero(weights == 1.0)
    if len(unit) == 1 and np.count_nonzero(weights) == 1:
        # one paint's own table: the Lab round trip would cost an ulp here and there
        return np.asarray(tables[unit[0]], dtype=np.float64).copy()
    lab = linear_rgb_to_lab(tables[0]) * weights[0]
    for table, weight in zip(tables[1:], weights[1:], strict=True):
        lab += linear_rgb_to_lab(table) * weight
    dark = lab[..., 0] < 0
    if dark.any():
        clamped.append(f"color_table L*: {int(dark.sum())} texels")
        lab[..., 0] = np.maximum(lab[..., 0], 0.0)
    rgb = lab_to_linear_rgb(lab)
    outside = (rgb < 0).any(axis=-1)
    if outside.any():
        clamped.append(f"color_table RGB: {int(outside.sum())} texels")
    return np.maximum(rgb, 0.0)


__all__ = [
    "LOBE_FIELDS",
    "MINIMUM_SPREAD",
    "AnalyticParameters",
    "lobes_from_dicts",
    "mix_analytic",
]
