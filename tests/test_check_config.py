"""``otmorph check-config``: every input problem the run meets, with the run's message, first.

Table-driven over the bad-input catalogue (``tests/workflow/test_bad_input.py``):
each scan, paint, mix and config case that a run refuses for its input is
reported by check-config with the same message, before any job (nothing is
written), and the cases the run accepts are not reported.
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
import yaml

from otmorph.config import config_errors
from otmorph.stages.check import check_project
from tests.workflow.test_bad_input import (
    CONFIG_CASES,
    MIX_CASES,
    PAINT_CASES,
    SCAN_CASES,
    _valid_project,
    write_catalogue,
    write_config_case,
)

# Refusals of the ingest stages are input problems; whether scans align is found by aligning.
INPUT_STAGES = ("ingest_scan", "ingest_sequence")


def _check_config(folder, env=None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "otmorph.cli", "check-config", "c.yaml"],
        cwd=folder,
        capture_output=True,
        text=True,
        env={**os.environ, **(env or {})},
        timeout=600,
    )


@pytest.fixture(scope="module")
def catalogue(tmp_path_factory):
    folder = tmp_path_factory.mktemp("check_catalogue")
    files, stub = write_catalogue(folder)  # as the workflow catalogue runs: no LAZ backend
    result = _check_config(folder, {"PYTHONPATH": os.pathsep.join([str(stub), *sys.path])})
    return folder, files, result


def _problem_lines(result) -> list[str]:
    return [line for line in result.stderr.splitlines() if line.startswith("otmorph check-config")]


REFUSED_SCANS = sorted(
    name for name, case in SCAN_CASES.items() if case.message and case.stage in INPUT_STAGES
)
REFUSED_PAINTS = sorted(name for name, case in PAINT_CASES.items() if case.message)
REFUSED_MIXES = sorted(name for name, (_, message) in MIX_CASES.items() if message)


@pytest.mark.parametrize("case", REFUSED_SCANS)
def test_a_refused_scan_is_reported_with_the_runs_message(catalogue, case):
    _, files, result = catalogue
    lines = [line for line in _problem_lines(result) if f"{files[case]}:" in line]
    assert len(lines) == 1, result.stderr[-3000:]
    assert SCAN_CASES[case].message in lines[0]


@pytest.mark.parametrize("case", REFUSED_PAINTS)
def test_a_refused_paint_is_reported_with_the_runs_message(catalogue, case):
    _, files, result = catalogue
    assert f"{files[case]}: {PAINT_CASES[case].message}" in result.stderr


@pytest.mark.parametrize("case", REFUSED_MIXES)
def test_a_refused_mix_is_reported_with_the_runs_message(catalogue, case):
    _, _, result = catalogue
    assert MIX_CASES[case][1] in result.stderr


def test_nothing_else_is_reported_and_nothing_runs(catalogue):
    folder, files, result = catalogue
    assert result.returncode == 2
    lines = _problem_lines(result)
    named = [f"scans/{name}/" for name in REFUSED_SCANS]
    named += [f"{files[name]}:" for name in REFUSED_PAINTS]
    named += [MIX_CASES[name][1] for name in REFUSED_MIXES]
    for line in lines:  # accepted cases, and questions for the align stage, are not named
        assert any(part in line for part in named), line
    assert f"{len(lines)} problems" in result.stderr
    assert not (folder / "results").exists()


@pytest.mark.parametrize("case", sorted(CONFIG_CASES))
def test_a_refused_config_is_reported_with_the_runs_message(tmp_path, case, monkeypatch):
    message = write_config_case(tmp_path, case)
    monkeypatch.chdir(tmp_path)  # the config's paths are relative to where it runs
    found = check_project("c.yaml")  # in process: the CLI prints these lines
    assert found.config is None or found.problems
    assert len(found.problems) == 1 and message in found.problems[0], found.problems
    assert not (tmp_path / "results").exists()


def test_three_mistakes_are_reported_at_once_each_once_with_a_suggestion(tmp_path):
    config = _valid_project(tmp_path)
    config["plants"]["good"]["segment"] = {"bifurcaton_length": 0.2, "k": -3}
    config["mixes"]["good_mix"]["weights"] = [[0.7, 0.7]]
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(config))
    result = _check_config(tmp_path)
    assert result.returncode == 2
    expected = [
        "config key 'plants.good.segment.bifurcaton_length': unknown key; "
        "did you mean 'bifurcation_length'?",
        "config key 'plants.good.segment.k': -3 is less than the minimum of 1",
        "config key 'mixes.good_mix.weights[0]': weights must sum to 1",
    ]
    for message in expected:
        assert result.stderr.count(message) == 1, result.stderr
    assert "3 problems" in result.stderr
    # one spelling of list positions, in the schema's errors as in the checks beyond it
    _, errors = config_errors({"plants": {"p": {"scans": [{"path": "a", "time": "x"}]}}})
    keys = [error.key for error in errors]
    assert "plants.p.scans[0].time" in keys and "plants.p.scans" in keys


def test_a_missing_config_file_is_named_as_a_file(tmp_path):
    result = _check_config(tmp_path)
    assert result.returncode == 2
    assert "c.yaml: config file does not exist" in result.stderr
    assert "--configfile" not in result.stderr


def test_a_valid_project_reads_every_input(tmp_path):
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(_valid_project(tmp_path)))
    result = _check_config(tmp_path)
    assert result.returncode == 0, result.stderr
    assert "valid (1 sequences, 2 paints, 1 mixes; every input read" in result.stdout


def test_settings_that_the_other_choices_leave_unused_are_noted(tmp_path):
    config = _valid_project(tmp_path)
    good = config["plants"]["good"]
    good["labels"] = "none"
    good["segment"] = {"root": "virtual", "k": 10}  # root: labelled scans only; k applies
    # tolerance: the Sinkhorn solvers and auto, pricing_epsilon_factor: priced_sinkhorn and
    # auto, auto_points: auto only, max_gap: also the network simplex (the solver here)
    good["transport"] = {
        "solver": "network_simplex",
        "tolerance": 0.01,
        "pricing_epsilon_factor": 0.02,
        "max_gap": 0.02,
        "auto_points": 1000,
    }
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(config))
    result = _check_config(tmp_path)
    assert result.returncode == 0, result.stderr
    notes = [line for line in result.stdout.splitlines() if ": note: " in line]
    assert len(notes) == 4, result.stdout
    expected = [  # in the schema's order
        "plants.good.segment.root is set, but applies to labelled scans only",
        "plants.good.transport.auto_points is set, but applies to auto only",
        "plants.good.transport.tolerance is set, but applies to sinkhorn, priced_sinkhorn and "
        "auto only",
        "plants.good.transport.pricing_epsilon_factor is set, but applies to priced_sinkhorn "
        "and auto only",
    ]
    assert all(text in note for text, note in zip(expected, notes, strict=True)), notes
    good["transport"]["solver"] = "priced_sinkhorn"  # now all but auto_points apply
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(config))
    result = _check_config(tmp_path)
    notes = [line for line in result.stdout.splitlines() if ": note: " in line]
    assert len(notes) == 2 and "segment.root" in notes[0], result.stdout
    assert "auto_points" in notes[1]
    good["transport"]["solver"] = "auto"  # and now every one
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(config))
    result = _check_config(tmp_path)
    notes = [line for line in result.stdout.splitlines() if ": note: " in line]
    assert len(notes) == 1 and "segment.root" in notes[0], result.stdout


def test_a_plant_too_large_for_its_unit_is_noted(tmp_path, rng):
    config = _valid_project(tmp_path)
    for day in range(2):  # a 100 mm plant written in millimetres, the config saying metres
        np.savetxt(tmp_path / "good" / f"{day}.xyz", rng.normal(size=(100, 3)) * 40.0)
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(config))
    result = _check_config(tmp_path)
    assert result.returncode == 0, result.stderr
    assert "if its coordinates are millimetres, set units: mm" in result.stdout
    config["plants"]["good"]["units"] = "mm"
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(config))
    assert "set units: mm" not in _check_config(tmp_path).stdout
