"""Deterministic synthetic data: growing plants and measured-looking car paints.

Everything here is a pure function of its seed and parameters, so that tests
and the default workflow run can compare against known truth.
"""

from otmorph.synthetic.paints import PAINT_MODELS, PAINT_PRESETS, synthetic_paint
from otmorph.synthetic.plants import PLANT_PRESETS, PlantModel, SyntheticScan, synthetic_scan

__all__ = [
    "PAINT_MODELS",
    "PAINT_PRESETS",
    "PLANT_PRESETS",
    "PlantModel",
    "SyntheticScan",
    "synthetic_paint",
    "synthetic_scan",
]
