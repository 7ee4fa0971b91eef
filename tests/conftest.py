"""Shared fixtures and helpers: seeded generators, paths, a Snakemake runner."""

from __future__ import annotations

import numpy as np
import pytest

from tests.goldens import ROOT, run_snakemake

TOMATO = ROOT.parent / "shared" / "data" / "tomato4d"

__all__ = ["ROOT", "TOMATO", "run_snakemake"]


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261214)
