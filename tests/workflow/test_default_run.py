"""The default workflow run on the embedded synthetic dataset: goldens, outputs, reruns."""

import json

import numpy as np
import pytest

from otmorph.io.artifacts import read_npz
from otmorph.io.ply import read_ply_vertices
from tests.conftest import ROOT, run_snakemake
from tests.goldens import artifact_checksums, read_goldens, run_default_workflow

pytestmark = pytest.mark.workflow


@pytest.fixture(scope="module")
def default_run(tmp_path_factory):
    directory = tmp_path_factory.mktemp("default_run")
    run_default_workflow(directory)
    return directory


def test_every_artifact_matches_its_golden_checksum(default_run):
    goldens = read_goldens()
    checksums = artifact_checksums(default_run)
    assert sorted(checksums) == sorted(goldens), "artifact set changed; run `make goldens`"
    differing = [name for name in goldens if goldens[name] != checksums[name]]
    assert not differing, (
        f"checksums differ (regenerate on purpose with `make goldens`): {differing}"
    )


def test_goldens_cover_every_stage(default_run):
    stages = {
        name.split("/")[3] if name.startswith("results/") else "synthetic"
        for name in read_goldens()
    }
    assert stages == {"ingest", "synthetic"}


def test_ingested_scans_are_the_generated_ones(default_run):
    for sequence in ("sapling", "shedding", "seedling"):
        summary = json.loads(
            (default_run / f"results/plants/{sequence}/ingest/sequence.json").read_text()
        )
        assert [scan["time"] for scan in summary["scans"]] == sorted(
            scan["time"] for scan in summary["scans"]
        )
        for scan in summary["scans"]:
            index = scan["index"]
            vertices = read_ply_vertices(default_run / scan["source"])
            arrays = read_npz(
                default_run / f"results/plants/{sequence}/ingest/scan_{index:03d}.npz"
            )
            np.testing.assert_array_equal(
                arrays["points"], np.column_stack([vertices[a] for a in "xyz"])
            )
            assert ("labels" in arrays) == (summary["labels"] == "column")
    sapling = json.loads((default_run / "results/plants/sapling/ingest/sequence.json").read_text())
    part_counts = [len(scan["label_values"]) for scan in sapling["scans"]]
    assert part_counts == sorted(part_counts) and part_counts[-1] > part_counts[0]  # budding


def test_paints_are_ingested(default_run):
    for paint in ("brown", "blue", "flipflop"):
        summary = json.loads(
            (default_run / f"results/paints/{paint}/ingest/paint.json").read_text()
        )
        assert summary["slices"] == 6 and summary["slice_width"] == 96
        arrays = read_npz(default_run / f"results/paints/{paint}/ingest/flakes.npz")
        assert arrays["flakes"].shape == (6, 96, 96, 3)


def test_a_second_run_has_nothing_to_do(default_run):
    result = run_snakemake(
        default_run, "--configfile", str(ROOT / "config.yaml"), "--dry-run", cores=1
    )
    assert result.returncode == 0, result.stderr
    assert "Nothing to be done" in result.stdout + result.stderr


def test_logs_record_progress(default_run):
    log = (default_run / "results/logs/plants/sapling/ingest/scan_000.log").read_text()
    assert "ingested resources/synthetic/plants/sapling/scan_000.ply: 1800 points" in log
    assert "finished in" in log
