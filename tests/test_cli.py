"""The `otmorph` command: every stage, the same bytes as the workflow, clear errors."""

import subprocess
import sys

import numpy as np
import pytest

from otmorph.cli import build_parser, main
from otmorph.io.artifacts import read_json, sha256_file
from otmorph.io.ply import read_ply_vertices
from tests.conftest import ROOT

STAGES = (
    "synthetic-scan",
    "synthetic-paint",
    "ingest-scan",
    "ingest-sequence",
    "paint-ingest",
    "check-config",
)


def test_help_lists_every_stage():
    result = subprocess.run(
        [sys.executable, "-m", "otmorph.cli", "--help"], capture_output=True, text=True, check=True
    )
    for stage in STAGES:
        assert stage in result.stdout
    assert set(build_parser()._subparsers._group_actions[0].choices) == set(STAGES)


def test_stages_chain_and_match_the_workflow_bytes(tmp_path):
    scan = tmp_path / "scan_001.ply"
    assert (
        main(
            [
                "synthetic-scan",
                "--times",
                "0",
                "2",
                "3",
                "5",
                "--index",
                "1",
                "--seed",
                "1",
                "--output",
                str(scan),
                "--truth",
                str(tmp_path / "t.npz"),
            ]
        )
        == 0
    )
    goldens = dict(
        reversed(line.split())
        for line in (ROOT / "tests/goldens/ci.sha256").read_text().splitlines()
    )
    assert sha256_file(scan) == goldens["resources/synthetic/plants/sapling/scan_001.ply"]
    assert (
        main(
            [
                "ingest-scan",
                str(scan),
                "--labels",
                "column",
                "--output-arrays",
                str(tmp_path / "a.npz"),
                "--output-summary",
                str(tmp_path / "a.json"),
            ]
        )
        == 0
    )
    assert read_json(tmp_path / "a.json")["points"] == len(read_ply_vertices(scan)["x"])
    assert (
        main(
            [
                "ingest-sequence",
                str(tmp_path / "a.json"),
                str(tmp_path / "a.json"),
                "--times",
                "0",
                "1",
                "--output",
                str(tmp_path / "s.json"),
            ]
        )
        == 0
    )
    assert len(read_json(tmp_path / "s.json")["scans"]) == 2
    paint = tmp_path / "brown"
    assert (
        main(
            ["synthetic-paint", "--model", "sparkling_brown", "--seed", "1", "--output", str(paint)]
        )
        == 0
    )
    assert (
        sha256_file(paint / "flakes/0000.exr")
        == goldens["resources/synthetic/paints/brown/flakes/0000.exr"]
    )
    assert (
        main(
            [
                "paint-ingest",
                str(paint),
                "--output-arrays",
                str(tmp_path / "p.npz"),
                "--output-summary",
                str(tmp_path / "p.json"),
            ]
        )
        == 0
    )
    assert read_json(tmp_path / "p.json")["slices"] == 6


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
    assert "'unknown' was unexpected" in capsys.readouterr().err


@pytest.mark.parametrize("stage", STAGES)
def test_each_stage_has_help(stage):
    with pytest.raises(SystemExit) as exit_info:
        main([stage, "--help"])
    assert exit_info.value.code == 0
