"""The ingest stages: artifacts of one scan, the sequence's checks across scans."""

import numpy as np
import pytest

from otmorph.errors import InputFileError
from otmorph.io.artifacts import read_json, read_npz
from otmorph.stages.ingest import check_size_ratio, ingest_scan, ingest_sequence


def _ingest(folder, name, table, **options):
    np.savetxt(folder / f"{name}.txt", table)
    ingest_scan(folder / f"{name}.txt", output_arrays=folder / f"{name}.npz",
                output_summary=folder / f"{name}.json", **options)  # fmt: skip
    return read_npz(folder / f"{name}.npz"), read_json(folder / f"{name}.json")


def test_one_scan_becomes_points_labels_and_a_summary(tmp_path, rng):
    points = rng.normal(size=(80, 3))
    table = np.column_stack([points, rng.integers(0, 3, 80), rng.random(80)])
    arrays, summary = _ingest(tmp_path, "a", table, labels="column", mesh_samples=10, seed=0,
                              columns=["x", "y", "z", "label", "intensity"])  # fmt: skip
    np.testing.assert_array_equal(arrays["points"], points)
    np.testing.assert_array_equal(arrays["labels"], table[:, 3].astype(int))
    assert summary["points"] == 80 and summary["labels"] == "column"
    assert summary["label_values"] == sorted(set(table[:, 3].astype(int).tolist()))
    np.testing.assert_allclose(summary["bounds_min"], points.min(axis=0))


def test_a_sequence_refuses_scans_of_other_units_naming_both(tmp_path, rng):
    points = rng.normal(size=(50, 3))
    for name, table in (("a", points), ("b", points * 1000.0)):
        _ingest(tmp_path, name, table, labels="none", mesh_samples=10, seed=0)
    with pytest.raises(
        InputFileError, match=r"b\.txt: a size ratio of 1e\+03 to scan 0 \(.*a\.txt\)"
    ):
        ingest_sequence([tmp_path / "a.json", tmp_path / "b.json"], [0.0, 1.0], "z", "none",
                        tmp_path / "s.json")  # fmt: skip
    assert not (tmp_path / "s.json").exists()
    ingest_sequence([tmp_path / "a.json", tmp_path / "b.json"], [0.0, 1.0], "z", "none",
                    tmp_path / "s.json", max_size_ratio=2000)  # fmt: skip
    assert [scan["time"] for scan in read_json(tmp_path / "s.json")["scans"]] == [0.0, 1.0]


def test_the_size_ratio_check_is_the_one_check_config_uses():
    check_size_ratio("b.xyz", 5.0, (0, "a.xyz", 1.0), 10.0)  # within: nothing
    with pytest.raises(InputFileError, match=r"expected at most max_size_ratio = 10"):
        check_size_ratio("b.xyz", 11.0, (0, "a.xyz", 1.0), 10.0)
