"""plant_export on hand-made artifacts: scan colours through the transport, units, refusals."""

import numpy as np
import pytest

from otmorph.errors import InputFileError
from otmorph.io.artifacts import read_json, write_json, write_npz
from otmorph.io.usd import POINTS_PRIM
from otmorph.stages.plant_export import export_plant_animation

POINTS = 40


def _sequence(folder, rng, colours=True):
    """Two scans of 40 points, each point of scan 0 paired with one of scan 1 (a shuffle)."""
    scans = [rng.normal(size=(POINTS, 3)), rng.normal(size=(POINTS, 3)) + np.array([0, 0, 1.0])]
    colors = [rng.random((POINTS, 3)).astype(np.float32) for _ in scans]
    target = rng.permutation(POINTS)
    write_npz(folder / "t.npz", {
        "start": scans[0], "end": scans[1][target], "match": np.zeros(POINTS, dtype=np.int64),
        "source_point": np.arange(POINTS), "target_point": target,
        "fade": np.zeros(POINTS, dtype=bool),
    })  # fmt: skip
    for index, (points, color) in enumerate(zip(scans, colors, strict=True)):
        arrays = {"points": points} | ({"colors": color} if colours else {})
        write_npz(folder / f"i{index}.npz", arrays)
        write_npz(folder / f"s{index}.npz", {"points": points, "segments": np.zeros(POINTS, int)})
    write_json(folder / "sequence.json", {"up_axis": "z", "scans": [
        {"index": i, "time": float(i), "source": f"scan{i}.xyz"} for i in range(2)]})  # fmt: skip
    write_json(folder / "align.json", {"origin": [0.0, 0.0, 0.0], "scans": []})
    return scans, colors, target


def _export(folder, settings, scans=True):
    export_plant_animation(
        sequence="s", transports=[folder / "t.npz"],
        segment_arrays=[folder / "s0.npz", folder / "s1.npz"],
        sequence_summary=folder / "sequence.json", align_summary=folder / "align.json",
        frames_per_time_unit=2.0, settings=settings, output_usd=folder / "a.usda",
        output_summary=folder / "a.json",
        scan_arrays=[folder / "i0.npz", folder / "i1.npz"] if scans else None,
    )  # fmt: skip


def _display_colors(path, code):
    from pxr import Usd, UsdGeom

    stage = Usd.Stage.Open(str(path))  # held: its prims die with it
    points = UsdGeom.Points(stage.GetPrimAtPath(POINTS_PRIM))
    colors = points.GetDisplayColorPrimvar().Get(Usd.TimeCode(code))
    return np.asarray(colors, dtype=np.float64)


def test_scan_colours_travel_with_the_points(tmp_path, rng):
    _, colors, target = _sequence(tmp_path, rng)
    _export(tmp_path, {"meters_per_unit": 0.001, "point_width_factor": 1.0, "colors": "scan"})
    summary = read_json(tmp_path / "a.json")
    assert summary["colors"] == "scan" and summary["meters_per_unit"] == 0.001
    start = _display_colors(tmp_path / "a.usda", summary["scans"][0]["time_code"])
    np.testing.assert_allclose(start, colors[0], atol=1e-6)
    end = _display_colors(tmp_path / "a.usda", summary["scans"][1]["time_code"])
    np.testing.assert_allclose(end, colors[1][target], atol=1e-6)  # each point its partner's
    halfway = _display_colors(tmp_path / "a.usda", 1.0)  # frame 1 of 2: t = 0.5
    np.testing.assert_allclose(halfway, 0.5 * (colors[0] + colors[1][target]), atol=1e-6)
    from pxr import Usd, UsdGeom

    stage = Usd.Stage.Open(str(tmp_path / "a.usda"))
    assert UsdGeom.GetStageMetersPerUnit(stage) == 0.001


def test_segment_colours_are_the_default_and_a_colourless_scan_is_named(tmp_path, rng):
    _sequence(tmp_path, rng, colours=False)
    _export(tmp_path, {"meters_per_unit": 1.0, "point_width_factor": 1.0})
    colors = _display_colors(tmp_path / "a.usda", 0.0)
    assert len(np.unique(colors, axis=0)) == 1  # one segment, one colour
    with pytest.raises(InputFileError, match=r"scan0\.xyz: export\.colors is 'scan', but"):
        _export(tmp_path, {"meters_per_unit": 1.0, "point_width_factor": 1.0, "colors": "scan"})
    with pytest.raises(ValueError, match="scan_arrays: expected 2 ingested scans"):
        _export(tmp_path, {"meters_per_unit": 1.0, "point_width_factor": 1.0, "colors": "scan"},
                scans=False)  # fmt: skip
