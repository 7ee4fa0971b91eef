"""``otmorph check-config``: every problem a run would meet in its config and inputs, before it.

The config is validated and checked as the Snakefile does it; then every
input is read by the same loaders, with the same settings, as the ingest
stages read it, and the checks across scans (the size ratio) and across
paints (a mix's slice grids) run as in the workflow, so each problem is
reported with the message the run would give. Whether scans can be aligned,
segmented or transported is a numerical outcome of those stages, not an input
problem, and is not tried here.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from otmorph.config import config_errors, missing_inputs, read_config_file, unused_settings
from otmorph.errors import InputFileError
from otmorph.io.paints import read_paint_directory
from otmorph.io.scans import load_scan
from otmorph.stages.ingest import check_size_ratio
from otmorph.stages.mixes import grid_mismatch
from otmorph.stages.plant_export import COLORLESS_SCAN


def project_problems(config_path: str | Path) -> tuple[dict[str, Any] | None, list[str]]:
    """The validated config (None when it is not valid) and every problem found, one line each.

    Inputs are read only once the config itself is valid (their settings come from it).
    """
    try:
        given = read_config_file(config_path)
    except InputFileError as error:
        return None, [str(error)]
    config, errors = config_errors(given)
    if errors:
        return None, [str(error) for error in errors]
    missing = missing_inputs(config)
    problems = [f"config key '{key}': '{path}' does not exist" for key, path in missing]
    absent = {path for _, path in missing}
    problems += _scan_problems(config, absent) + _paint_problems(config, absent)
    return config, problems


def project_notes(config_path: str | Path) -> list[str]:
    """Parameters the config sets that its other choices leave unused (not errors)."""
    given = read_config_file(config_path)
    config, errors = config_errors(given)
    return [] if errors else unused_settings(given, config)


def _scan_problems(config: dict[str, Any], absent: set[str]) -> list[str]:
    problems = []
    generated = config["synthetic"]["plants"]
    for sequence, entry in config["plants"].items():
        if sequence in generated:
            continue
        previous = None
        for index, scan in enumerate(entry["scans"]):
            if scan["path"] in absent:
                previous = None
                continue
            try:
                loaded = load_scan(
                    scan["path"],
                    labels=entry["labels"],
                    mesh_samples=entry["mesh_samples"],
                    seed=config["seed"],
                    columns=entry["columns"],
                )
            except InputFileError as error:
                problems.append(str(error))
                previous = None
                continue
            if entry["export"]["colors"] == "scan" and loaded.colors is None:
                problems.append(str(InputFileError(scan["path"], COLORLESS_SCAN)))
            diagonal = float(np.linalg.norm(np.ptp(loaded.points, axis=0)))
            if previous is not None:
                try:
                    check_size_ratio(scan["path"], diagonal, previous, entry["max_size_ratio"])
                except InputFileError as error:
                    problems.append(str(error))
            previous = (index, scan["path"], diagonal)
    return problems


def _paint_problems(config: dict[str, Any], absent: set[str]) -> list[str]:
    problems, grids = [], {}
    for name, entry in config["paints"].items():
        if name in config["synthetic"]["paints"] or entry["path"] in absent:
            continue
        try:
            grids[name] = read_paint_directory(entry["path"]).parameters()["slice_grid"]
        except InputFileError as error:
            problems.append(str(error))
    for entry in config["mixes"].values():
        names = entry["paints"]
        if all(name in grids for name in names):
            sources = [config["paints"][name]["path"] for name in names]
            problem = grid_mismatch(names, sources, [grids[name] for name in names])
            if problem:
                problems.append(problem)
    return problems
