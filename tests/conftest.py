"""Shared fixtures: seeded generators, the repository root, a Snakemake runner."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
TOMATO = ROOT.parent / "shared" / "data" / "tomato4d"


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261214)


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


def run_snakemake(directory: Path, *arguments: str, timeout: int = 600):
    """Run the workflow (``-s`` our Snakefile) with ``directory`` as working directory."""
    command = [
        sys.executable,
        "-m",
        "snakemake",
        "--snakefile",
        str(ROOT / "Snakefile"),
        "--cores",
        "2",
        *arguments,
    ]
    return subprocess.run(
        command, cwd=directory, capture_output=True, text=True, timeout=timeout, check=False
    )
