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

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from otmorph.config import (
    config_errors,
    export_settings,
    missing_inputs,
    read_config_file,
    unused_settings,
)
from otmorph.errors import InputFileError
from otmorph.io.paints import read_paint_directory
from otmorph.io.scans import load_scan
from otmorph.stages.ingest import check_size_ratio
from otmorph.stages.mixes import grid_mismatch
from otmorph.stages.plant_export import COLORLESS_SCAN


@dataclass(frozen=True)
class ProjectCheck:
    """What ``check-config`` found.

    Attributes
    ----------
    config : dict or None
        The validated config (defaults filled); None when it is not valid.
    problems : list of str
        Every problem the run would stop at, one message each.
    notes : list of str
        What the run would not stop at but a user should know: settings the
        config's other choices leave unused, a plant size that suggests
        another unit.
    """

    config: dict[str, Any] | None
    problems: list[str]
    notes: list[str]


# A plant larger than this many metres across suggests scans in another unit than the one
# the config says (a tree can be larger: the note only asks).
LARGEST_PLAUSIBLE_PLANT_M = 50.0


def check_project(config_path: str | Path) -> ProjectCheck:
    """Check a config and read its inputs as the run will (see the module docstring).

    Inputs are read only once the config itself is valid (their settings come from it).
    """
    try:
        given = read_config_file(config_path)
    except InputFileError as error:
        return ProjectCheck(None, [str(error)], [])
    config, errors = config_errors(given)
    if errors:
        return ProjectCheck(None, [str(error) for error in errors], [])
    missing = missing_inputs(config)
    problems = [f"config key '{key}': '{path}' does not exist" for key, path in missing]
    absent = {path for _, path in missing}
    scan_problems, sizes = _scan_problems(config, absent)
    problems += scan_problems + _paint_problems(config, absent)
    notes = unused_settings(given, config) + _unit_notes(config, sizes)
    return ProjectCheck(config, problems, notes)


def _unit_notes(config: dict[str, Any], sizes: dict[str, float]) -> list[str]:
    """A note per sequence whose first scan, in the configured unit, is implausibly large."""
    notes = []
    for sequence, diagonal in sizes.items():
        entry = config["plants"][sequence]
        metres = diagonal * export_settings(entry)["meters_per_unit"]
        if metres > LARGEST_PLAUSIBLE_PLANT_M:
            notes.append(
                f"plants.{sequence}: the first scan is {diagonal:.4g} units across, "
                f"{metres:.4g} m with units: {entry['units']}; if its coordinates are "
                "millimetres, set units: mm (the USD's metersPerUnit follows)"
            )
    return notes


def _scan_problems(config: dict[str, Any], absent: set[str]) -> tuple[list[str], dict[str, float]]:
    """The problems of every input scan, and each sequence's first scan's diagonal."""
    problems, sizes = [], {}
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
            sizes.setdefault(sequence, diagonal)
            if previous is not None:
                try:
                    check_size_ratio(scan["path"], diagonal, previous, entry["max_size_ratio"])
                except InputFileError as error:
                    problems.append(str(error))
            previous = (index, scan["path"], diagonal)
    return problems, sizes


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
