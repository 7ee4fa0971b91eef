"""Shared fixtures and helpers: seeded generators, paths, a Snakemake runner."""

from __future__ import annotations

import os

# First, before numpy: importing otmorph pins numpy's and OpenBLAS's kernels
# (otmorph.portable_kernels), so this process writes the bytes the goldens hold.
import otmorph  # noqa: F401

# isort: split
import numpy as np
import pytest

from tests.goldens import ROOT, run_snakemake

TOMATO = ROOT.parent / "shared" / "data" / "tomato4d"

__all__ = ["GOLDEN_REPORTS", "ROOT", "TOMATO", "run_snakemake"]

# Golden mismatches, printed again at the very end of the run, where a CI log's tail has them.
GOLDEN_REPORTS: list[str] = []


def pytest_terminal_summary(terminalreporter) -> None:
    for report in GOLDEN_REPORTS:
        terminalreporter.write_sep("=", "golden checksums that differ")
        terminalreporter.write_line(report)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261214)


@pytest.fixture(scope="session")
def browser():
    """Headless Chromium through Playwright, for the viewer pages.

    ``make test`` installs Chromium and sets ``OTMORPH_BROWSER_TESTS=required``:
    there a missing browser fails these tests rather than skipping them.
    """
    from otmorph.render.browser import chromium_path, launch_chromium

    if chromium_path() is None:
        message = "chromium is not installed (make test installs it as root)"
        if os.environ.get("OTMORPH_BROWSER_TESTS") == "required":
            pytest.fail(message)
        pytest.skip(message)
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        launched = launch_chromium(playwright)
        yield launched
        launched.close()
