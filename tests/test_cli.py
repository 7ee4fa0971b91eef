"""The `otmorph` command: every stage, the same bytes as the workflow, clear errors."""

import json
import subprocess
import sys

import numpy as np
import pytest

from otmorph.cli import build_parser, main
from otmorph.io.artifacts import read_json, read_npz, sha256_file
from otmorph.io.ply import read_ply_vertices
from tests.conftest import ROOT
from tests.goldens import read_goldens

STAGES = (
    "synthetic-scan",
    "synthetic-paint",
    "ingest-scan",
    "ingest-sequence",
    "paint-ingest",
    "paint-stats",
    "paint-mix",
    "paint-realise",
    "paint-ramp",
    "plant-export",
    "plant-render",
    "paint-export",
    "paint-viewer",
    "plant-viewer",
    "paint-render",
    "align",
    "choose-skeleton",
    "segment",
    "hierarchy-match",
    "ot-solve",
    "check-config",
    "params",
    "frames",
    "evaluate",
)


def test_help_lists_every_stage():
    result = subprocess.run(
        [sys.executable, "-m", "otmorph.cli", "--help"], capture_output=True, text=True, check=True
    )
    for stage in STAGES:
        assert stage in result.stdout
    assert set(build_parser()._subparsers._group_actions[0].choices) == set(STAGES)


def _run(*arguments):
    assert main([str(argument) for argument in arguments]) == 0, arguments


def test_stages_chain_and_match_the_workflow_bytes(tmp_path):
    goldens = read_goldens()
    times = ("--times", "0", "2", "3", "5")
    for index in (0, 1):
        _run(
            "synthetic-scan",
            *times,
            "--index",
            index,
            "--seed",
            1,
            "--displace",
            "--output",
            tmp_path / f"scan_{index}.ply",
            "--truth",
            tmp_path / f"t{index}.npz",
        )
        _run(
            "ingest-scan",
            tmp_path / f"scan_{index}.ply",
            "--labels",
            "column",
            "--output-arrays",
            tmp_path / f"i{index}.npz",
            "--output-summary",
            tmp_path / f"i{index}.json",
        )
    name = "resources/synthetic/plants/sapling/scan_001.ply"
    assert sha256_file(tmp_path / "scan_1.ply") == goldens[name]
    assert read_json(tmp_path / "i1.json")["points"] == len(
        read_ply_vertices(tmp_path / "scan_1.ply")["x"]
    )
    _run(
        "ingest-sequence",
        tmp_path / "i0.json",
        tmp_path / "i1.json",
        "--times",
        0,
        2,
        "--output",
        tmp_path / "s.json",
    )
    assert len(read_json(tmp_path / "s.json")["scans"]) == 2
    _run(
        "align",
        tmp_path / "i0.npz",
        tmp_path / "i1.npz",
        "--output-arrays",
        tmp_path / "a.npz",
        "--output-summary",
        tmp_path / "a.json",
    )
    assert read_json(tmp_path / "a.json")["scans"][1]["accepted"]
    for index in (0, 1):
        _run(
            "segment",
            tmp_path / "a.npz",
            "--index",
            index,
            "--labels",
            "column",
            "--output-arrays",
            tmp_path / f"g{index}.npz",
            "--output-summary",
            tmp_path / f"g{index}.json",
            "--output-picture",
            tmp_path / f"g{index}.png",
        )
    _run(
        "hierarchy-match",
        tmp_path / "g0.npz",
        tmp_path / "g1.npz",
        "--pair",
        0,
        1,
        "--labels",
        "column",
        "--consistent-labels",
        "--output-arrays",
        tmp_path / "m.npz",
        "--output-summary",
        tmp_path / "m.json",
    )
    assert read_json(tmp_path / "m.json")["counts"]["growth"] == 2
    assert sha256_file(tmp_path / "m.npz") == goldens["results/plants/sapling/match/000_001.npz"]
    _run(
        "ot-solve",
        tmp_path / "g0.npz",
        tmp_path / "g1.npz",
        "--match-arrays",
        tmp_path / "m.npz",
        "--match-summary",
        tmp_path / "m.json",
        "--threads",
        2,
        "--output-arrays",
        tmp_path / "t.npz",
        "--output-summary",
        tmp_path / "t.json",
    )
    assert read_json(tmp_path / "t.json")["pairs"] == len(read_npz(tmp_path / "t.npz")["start"])
    assert (
        sha256_file(tmp_path / "t.npz") == goldens["results/plants/sapling/transport/000_001.npz"]
    )
    paint = tmp_path / "brown"
    _run("synthetic-paint", "--model", "sparkling_brown", "--seed", 1, "--output", paint)
    assert (
        sha256_file(paint / "flakes/0000.exr")
        == goldens["resources/synthetic/paints/brown/flakes/0000.exr"]
    )
    _run(
        "paint-ingest",
        paint,
        "--output-arrays",
        tmp_path / "p.npz",
        "--output-summary",
        tmp_path / "p.json",
    )
    assert read_json(tmp_path / "p.json")["slices"] == 6
    _run(
        "paint-stats",
        tmp_path / "p.npz",
        tmp_path / "p.json",
        "--threads",
        2,
        "--output-directory",
        tmp_path / "stats",
    )
    for name in ("cdf", "inverse_cdf", "box_corners", "random"):
        assert (
            sha256_file(tmp_path / f"stats/textures/{name}.exr")
            == goldens[f"results/paints/brown/stats/textures/{name}.exr"]
        )
    assert (
        sha256_file(tmp_path / "stats/stats.json")
        == goldens["results/paints/brown/stats/stats.json"]
    )


def _paint_results(tmp_path, name, model, seed):
    """A paint generated, ingested and with statistics, laid out as results/paints/<name>."""
    source, folder = tmp_path / "source" / name, tmp_path / name
    _run("synthetic-paint", "--model", model, "--seed", seed, "--output", source)
    ingest = folder / "ingest"
    _run(
        "paint-ingest",
        source,
        "--output-arrays",
        ingest / "flakes.npz",
        "--output-summary",
        ingest / "paint.json",
    )
    _run(
        "paint-stats",
        ingest / "flakes.npz",
        ingest / "paint.json",
        "--output-directory",
        folder / "stats",
    )
    return folder


def test_paint_mix_chain_matches_the_workflow_bytes(tmp_path, capsys):
    goldens = read_goldens()
    brown = _paint_results(tmp_path, "brown", "sparkling_brown", 1)
    blue = _paint_results(tmp_path, "blue", "weak_blue", 2)
    _run("paint-mix", brown, blue, "--output-directory", tmp_path / "mix")
    for name in ("material.npz", "material.json", "textures/corners.exr"):
        assert (
            sha256_file(tmp_path / "mix" / name) == goldens[f"results/mixes/brown_blue/{name}"]
        ), name
    _run(
        "paint-realise",
        tmp_path / "mix",
        "--weights",
        1.25,
        -0.25,
        "--output-directory",
        tmp_path / "realised",
    )
    for name in ("material.json", "textures/box_corners.exr", "textures/color_table.exr"):
        assert (
            sha256_file(tmp_path / "realised" / name)
            == goldens[f"results/mixes/brown_blue/realised/3/{name}"]
        ), name
    _run("paint-ramp", tmp_path / "mix/material.npz", "--output", tmp_path / "ramp.png")
    assert sha256_file(tmp_path / "ramp.png") == goldens["results/mixes/brown_blue/ramp.png"]
    # another slice grid: refused, naming both paints and both grids
    summary_path = blue / "ingest/paint.json"
    summary = read_json(summary_path)
    summary["parameters"]["slice_grid"]["num_thetaF"] = 5
    summary_path.write_text(json.dumps(summary))
    arguments = ["paint-mix", str(brown), str(blue), "--output-directory", str(tmp_path / "bad")]
    assert main(arguments) == 2
    message = capsys.readouterr().err
    assert "paints 'brown' (" in message and "and 'blue' (" in message
    assert "expected the same slice grid to mix them, found num_thetaF 4 and 5" in message
    assert not (tmp_path / "bad").exists()


def test_bad_input_exits_2_naming_the_file(tmp_path, capsys):
    np.savetxt(tmp_path / "nan.xyz", [[0, 0, np.nan]])
    code = main(
        [
            "ingest-scan",
            str(tmp_path / "nan.xyz"),
            "--output-arrays",
            str(tmp_path / "a.npz"),
            "--output-summary",
            str(tmp_path / "a.json"),
        ]
    )
    assert code == 2
    assert "nan.xyz: 1 of 1 points have non-finite coordinates" in capsys.readouterr().err
    assert not (tmp_path / "a.npz").exists()


def test_check_config(tmp_path, capsys):
    assert main(["check-config", str(ROOT / "config.yaml")]) == 0
    (tmp_path / "c.yaml").write_text("plants: {}\nunknown: 1\n")
    assert main(["check-config", str(tmp_path / "c.yaml")]) == 2
    error = capsys.readouterr().err
    assert error.count("config key 'unknown': unknown key; known keys: ['seed',") == 1


@pytest.mark.parametrize("stage", STAGES)
def test_each_stage_has_help(stage):
    with pytest.raises(SystemExit) as exit_info:
        main([stage, "--help"])
    assert exit_info.value.code == 0
