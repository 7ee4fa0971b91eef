"""USD point animations: metadata, validation, read-back, per-sample lengths, determinism."""

import numpy as np
import pytest
from pxr import Usd, UsdGeom

from otmorph.io.artifacts import sha256_file
from otmorph.io.usd import (
    POINTS_PRIM,
    PointSample,
    point_sample_lengths,
    read_points,
    validate_usd,
    write_points_animation,
)


def _samples(rng, counts=(5, 5, 8)):
    samples = []
    for code, count in enumerate(counts):
        samples.append(
            PointSample(
                float(code * 10),
                rng.random((count, 3)).astype(np.float32),
                rng.random((count, 3)).astype(np.float32),
                np.ones(count, dtype=np.float32),
                np.arange(count),
                0.02,
            )
        )
    return samples


@pytest.mark.parametrize("suffix", [".usdc", ".usda"])
def test_animation_has_the_stage_metadata_and_validates(tmp_path, rng, suffix):
    path = tmp_path / f"a{suffix}"
    samples = _samples(rng)
    write_points_animation(path, samples, "z", 0.01, {"otmorph": {"sequence": "s"}})
    assert validate_usd(path) == []
    stage = Usd.Stage.Open(str(path))
    assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.z
    assert UsdGeom.GetStageMetersPerUnit(stage) == 0.01
    assert stage.GetTimeCodesPerSecond() == 24 and stage.GetFramesPerSecond() == 24
    assert (stage.GetStartTimeCode(), stage.GetEndTimeCode()) == (0.0, 20.0)
    assert stage.GetDefaultPrim().GetPath() == "/Plant"
    assert stage.GetRootLayer().customLayerData["otmorph"]["sequence"] == "s"
    for sample in samples:
        np.testing.assert_array_equal(read_points(path, sample.time_code), sample.positions)
    lengths = point_sample_lengths(path)
    assert [row["points"] for row in lengths] == [5, 5, 8]
    assert all(row["widths"] == row["displayColor"] == row["points"] for row in lengths)
    points = UsdGeom.Points(stage.GetPrimAtPath(POINTS_PRIM))
    extent = np.array(points.GetExtentAttr().Get(20.0))
    np.testing.assert_allclose(extent[0], samples[2].positions.min(axis=0) - 0.01, rtol=1e-6)


def test_equal_counts_interpolate_between_samples(tmp_path, rng):
    path = tmp_path / "a.usdc"
    samples = _samples(rng)
    write_points_animation(path, samples)
    halfway = read_points(path, 5.0)
    expected = 0.5 * (samples[0].positions + samples[1].positions)
    np.testing.assert_allclose(halfway, expected, atol=1e-6)
    # another count: USD holds the earlier sample
    np.testing.assert_array_equal(read_points(path, 15.0), samples[1].positions)


def test_other_up_axes_rotate_the_root_onto_z(tmp_path, rng):
    path = tmp_path / "a.usdc"
    samples = _samples(rng)
    write_points_animation(path, samples, up_axis="y")
    stage = Usd.Stage.Open(str(path))
    transform = UsdGeom.Xformable(stage.GetPrimAtPath("/Plant")).ComputeLocalToWorldTransform(0)
    up = transform.TransformDir((0.0, 1.0, 0.0))
    np.testing.assert_allclose(np.array(up), [0, 0, 1], atol=1e-12)
    assert validate_usd(path) == []


def test_the_bytes_do_not_depend_on_the_run(tmp_path, rng):
    samples = _samples(rng)
    for name in ("a.usdc", "b.usdc"):
        write_points_animation(tmp_path / name, samples, layer_data={"otmorph": {"x": 1.0}})
    assert sha256_file(tmp_path / "a.usdc") == sha256_file(tmp_path / "b.usdc")


def test_arrays_of_another_length_are_refused_and_nothing_is_written(tmp_path, rng):
    samples = _samples(rng)
    broken = samples[1]
    samples[1] = PointSample(
        broken.time_code, broken.positions, broken.colors[:-1], broken.opacity, broken.ids, 0.02
    )
    with pytest.raises(ValueError, match=r"time code 10\.0"):
        write_points_animation(tmp_path / "a.usdc", samples)
    assert list(tmp_path.iterdir()) == []


def test_time_codes_must_increase(tmp_path, rng):
    samples = _samples(rng)
    with pytest.raises(ValueError, match="increasing time codes"):
        write_points_animation(tmp_path / "a.usdc", samples[::-1])
    with pytest.raises(ValueError, match=r"usdc or \.usda"):
        write_points_animation(tmp_path / "a.abc", samples)


@pytest.mark.parametrize("up_axis", ["z", "y"])
def test_a_local_origin_goes_into_a_double_translate(tmp_path, rng, up_axis):
    from otmorph.io.usd import read_world_points

    origin = np.array([512345.2, 5412345.7, 210.3])
    samples = _samples(rng)
    path = tmp_path / "a.usdc"
    write_points_animation(path, samples, up_axis=up_axis, origin=origin)
    assert validate_usd(path) == []
    stage = Usd.Stage.Open(str(path))
    points = UsdGeom.Points(stage.GetPrimAtPath(POINTS_PRIM))
    (operation,) = points.GetOrderedXformOps()
    assert operation.GetOpType() == UsdGeom.XformOp.TypeTranslate
    assert operation.GetPrecision() == UsdGeom.XformOp.PrecisionDouble
    world = read_world_points(path, 10.0)
    expected = samples[1].positions.astype(np.float64) + origin
    if up_axis == "y":  # the root turns +Y onto +Z: (x, y, z) → (x, −z, y)
        expected = expected[:, [0, 2, 1]] * [1, -1, 1]
    np.testing.assert_allclose(world, expected, rtol=0, atol=1e-8)  # 2e-15 of 5e6


def test_a_bad_origin_is_refused(tmp_path, rng):
    with pytest.raises(ValueError, match="origin: expected 3 finite coordinates"):
        write_points_animation(tmp_path / "a.usdc", _samples(rng), origin=[0.0, np.nan, 0.0])
    assert not (tmp_path / "a.usdc").exists()
