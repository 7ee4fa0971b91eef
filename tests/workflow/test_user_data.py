"""A user's own config, run in an empty folder, processes exactly that data."""

import json

import numpy as np
import pytest
import yaml

from otmorph.io.artifacts import read_npz
from otmorph.io.paints import write_paint_directory
from otmorph.io.ply import write_ply
from otmorph.synthetic.paints import synthetic_paint
from tests.conftest import run_snakemake

pytestmark = pytest.mark.workflow


def test_own_config_in_an_empty_folder(tmp_path, rng):
    scans = tmp_path / "scans"
    scans.mkdir()
    first = rng.normal(size=(300, 3))
    second = rng.normal(size=(400, 3))
    # intensity first, as some scanners export it: the config names the columns
    intensity = rng.uniform(0, 4000, (300, 1))
    np.savetxt(scans / "day1.xyz", np.hstack([intensity, first]), fmt="%.17g")
    write_ply(scans / "day2.ply", {"x": second[:, 0], "y": second[:, 1], "z": second[:, 2]})
    parts = [scans / "day3", scans / "day4"]
    for folder in parts:
        folder.mkdir()
        np.savetxt(folder / "leaf.xyz", rng.normal(size=(50, 3)))
        np.savetxt(folder / "stem.xyz", rng.normal(size=(60, 3)))
    write_paint_directory(tmp_path / "paints" / "grey", synthetic_paint("weak_blue", "ci", seed=9))
    config = {
        "plants": {
            "mine": {
                "align": "none",  # random clouds, not one plant: nothing to register
                "columns": ["intensity", "x", "y", "z"],
                "units": "mm",
                "scans": [
                    {"path": "scans/day1.xyz", "time": 1.0},
                    {"path": "scans/day2.ply", "time": 4.0},
                ],
            },
            "parted": {
                "labels": "parts",
                "align": "none",
                "up_axis": "y",
                "scans": [{"path": "scans/day3", "time": 0.0}, {"path": "scans/day4", "time": 1.0}],
            },
        },
        "paints": {"grey": {"path": "paints/grey"}},
    }
    (tmp_path / "my.yaml").write_text(yaml.safe_dump(config))
    result = run_snakemake(tmp_path, "--configfile", "my.yaml")
    assert result.returncode == 0, result.stderr
    assert not (tmp_path / "resources").exists()  # no synthetic data generated
    assert sorted(p.name for p in (tmp_path / "results/plants").iterdir()) == ["mine", "parted"]
    assert sorted(p.name for p in (tmp_path / "results/paints").iterdir()) == ["grey"]
    np.testing.assert_array_equal(
        read_npz(tmp_path / "results/plants/mine/ingest/scan_000.npz")["points"], first
    )
    np.testing.assert_array_equal(
        read_npz(tmp_path / "results/plants/mine/ingest/scan_001.npz")["points"], second
    )
    summary = json.loads((tmp_path / "results/plants/parted/ingest/scan_000.json").read_text())
    assert summary["label_names"] == ["leaf", "stem"] and summary["points"] == 110
    sequence = json.loads((tmp_path / "results/plants/parted/ingest/sequence.json").read_text())
    assert sequence["up_axis"] == "y"
    from pxr import Usd, UsdGeom

    stage = Usd.Stage.Open(str(tmp_path / "results/plants/mine/animation.usdc"))
    assert UsdGeom.GetStageMetersPerUnit(stage) == 0.001  # units: mm
