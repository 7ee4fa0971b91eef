"""USD files: an animated point cloud for DCC tools, its validation and read-back checks.

The stage follows ``DESIGN.md`` ("Outputs for DCC tools"): Z up,
``metersPerUnit`` as given, 24 time codes (and frames) per second, a
``defaultPrim`` Xform holding one ``UsdGeomPoints`` with time-sampled
``points``, ``widths``, ``ids``, ``extent``, ``primvars:displayColor`` and
``primvars:displayOpacity`` (vertex). Data with another up axis keeps its
coordinates and gets a rotation on the Xform that maps that axis to +Z.

Points are stored as float32 offsets from a local origin that the points
prim holds in a double-precision ``xformOp:translate``, as DCC tools expect
for georeferenced data: a plant at UTM coordinates (10⁶–10⁷ m) keeps its
detail (float32 alone steps by 0.5 m there).

The writes are atomic (a temporary file beside the target, then a rename)
and byte-deterministic: nothing time- or path-dependent goes into the layer.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import pairwise
from pathlib import Path

import numpy as np

from otmorph.io.artifacts import atomic_path

TIME_CODES_PER_SECOND = 24.0
ROOT_PRIM = "/Plant"
POINTS_PRIM = "/Plant/Points"
# the rotation (degrees, about X or Y) that takes each up axis to +Z
_UP_ROTATIONS = {"x": ("Y", -90.0), "y": ("X", 90.0), "z": None}


@dataclass(frozen=True)
class PointSample:
    """The points at one time code.

    Attributes
    ----------
    time_code : float
    positions : (k, 3) float
        Scan units, offsets from the animation's local origin.
    colors : (k, 3) float32
        displayColor, linear RGB in [0, 1].
    opacity : (k,) float32
        displayOpacity in [0, 1].
    ids : (k,) int64
        Stable within a scan interval.
    width : float
        Point diameter, scan units.
    """

    time_code: float
    positions: np.ndarray
    colors: np.ndarray
    opacity: np.ndarray
    ids: np.ndarray
    width: float


def write_points_animation(
    path: str | Path,
    samples: list[PointSample],
    up_axis: str = "z",
    meters_per_unit: float = 1.0,
    layer_data: dict | None = None,
    origin=(0.0, 0.0, 0.0),
) -> None:
    """Write one animated ``UsdGeomPoints`` stage (``.usdc`` or ``.usda`` by the name).

    Parameters
    ----------
    path : str or Path
        Ends in ``.usdc`` or ``.usda``.
    samples : list of PointSample
        In increasing time-code order; the stage's start and end time codes
        are the first and last.
    up_axis : {"x", "y", "z"}
        The data's up axis.
    meters_per_unit : float
        > 0.
    layer_data : dict, optional
        ``customLayerData`` (nested dictionaries and typed arrays only, no
        list of dictionaries: USD cannot hold those).
    origin : (3,) float64
        The local origin, scan units: world = positions + origin (before the
        up-axis rotation), held in the points prim's double-precision
        ``xformOp:translate``.
    """
    from pxr import Gf, Sdf, Usd, UsdGeom, Vt

    path = Path(path)
    if path.suffix not in (".usdc", ".usda"):
        raise ValueError(f"path: expected a .usdc or .usda name, received {path.name!r}")
    if not samples:
        raise ValueError("samples: expected at least one time sample, received none")
    codes = [sample.time_code for sample in samples]
    if any(later <= earlier for earlier, later in pairwise(codes)):
        raise ValueError(f"samples: expected increasing time codes, received {codes}")
    if up_axis not in _UP_ROTATIONS:
        raise ValueError(f"up_axis: expected one of {sorted(_UP_ROTATIONS)}, received {up_axis!r}")
    if not meters_per_unit > 0:
        raise ValueError(f"meters_per_unit: expected > 0, received {meters_per_unit}")
    origin = np.asarray(origin, dtype=np.float64)
    if origin.shape != (3,) or not np.isfinite(origin).all():
        raise ValueError(f"origin: expected 3 finite coordinates, received {origin.tolist()}")
    for sample in samples:
        check_sample(sample)

    layer = Sdf.Layer.CreateAnonymous(path.suffix)
    stage = Usd.Stage.Open(layer)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    UsdGeom.SetStageMetersPerUnit(stage, float(meters_per_unit))
    stage.SetTimeCodesPerSecond(TIME_CODES_PER_SECOND)
    stage.SetFramesPerSecond(TIME_CODES_PER_SECOND)
    stage.SetStartTimeCode(codes[0])
    stage.SetEndTimeCode(codes[-1])
    root = UsdGeom.Xform.Define(stage, ROOT_PRIM)
    stage.SetDefaultPrim(root.GetPrim())
    rotation = _UP_ROTATIONS[up_axis]
    if rotation is not None:
        axis, degrees = rotation
        operation = root.AddRotateXOp() if axis == "X" else root.AddRotateYOp()
        operation.Set(degrees)
    points = UsdGeom.Points.Define(stage, POINTS_PRIM)
    points.AddTranslateOp(UsdGeom.XformOp.PrecisionDouble).Set(Gf.Vec3d(*origin.tolist()))
    color = points.CreateDisplayColorPrimvar(UsdGeom.Tokens.vertex)
    opacity = points.CreateDisplayOpacityPrimvar(UsdGeom.Tokens.vertex)
    for sample in samples:
        code = Usd.TimeCode(sample.time_code)
        positions = np.ascontiguousarray(sample.positions, dtype=np.float32)
        points.CreatePointsAttr().Set(Vt.Vec3fArray.FromNumpy(positions), code)
        widths = np.full(len(positions), sample.width, dtype=np.float32)
        points.CreateWidthsAttr().Set(Vt.FloatArray.FromNumpy(widths), code)
        points.CreateIdsAttr().Set(
            Vt.Int64Array.FromNumpy(np.asarray(sample.ids, dtype=np.int64)), code
        )
        if len(positions):
            low, high = positions.min(axis=0), positions.max(axis=0)
        else:
            low = high = np.zeros(3, dtype=np.float32)
        # extent bounds the points grown by half their width
        half = np.float32(sample.width / 2)
        extent = Vt.Vec3fArray(
            [Gf.Vec3f(*(low - half).tolist()), Gf.Vec3f(*(high + half).tolist())]
        )
        points.CreateExtentAttr().Set(extent, code)
        color.Set(
            Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(sample.colors, dtype=np.float32)), code
        )
        opacity.Set(Vt.FloatArray.FromNumpy(np.asarray(sample.opacity, dtype=np.float32)), code)
    if layer_data:
        layer.customLayerData = layer_data
    export_validated(layer, path, lambda written: _check_lengths(path, written, samples))


def export_validated(layer, path: str | Path, check=None) -> None:
    """Export ``layer`` to ``path`` atomically once ``pxr.UsdValidation`` finds no error.

    ``check``, if given, is called with the temporary file's path before it takes
    its name (a read-back check that raises on failure).
    """
    path = Path(path)
    with atomic_path(path) as temporary:
        if not layer.Export(str(temporary)):
            raise OSError(f"{path}: USD could not write the layer")
        errors = validate_usd(temporary)
        if errors:
            raise ValueError(f"{path}: USD validation failed: {'; '.join(errors)}")
        if check is not None:
            check(temporary)


def _check_lengths(path: Path, written: Path, samples: list[PointSample]) -> None:
    """Every per-point array of every sample read back at its sample's length."""
    for sample, lengths in zip(samples, point_sample_lengths(written), strict=True):
        expected = len(sample.positions)
        wrong = {
            name: value
            for name, value in lengths.items()
            if name not in ("time_code", "extent") and value != expected
        }
        if wrong or lengths["extent"] != 2:
            raise ValueError(
                f"{path}: time code {sample.time_code}: expected {expected} per point and "
                f"an extent of 2, read back {lengths}"
            )


def check_sample(sample: PointSample) -> None:
    """Every per-point array of ``sample`` has the same length (USD's validators miss this)."""
    count = len(sample.positions)
    lengths = {
        "positions": np.shape(sample.positions),
        "colors": np.shape(sample.colors),
        "opacity": np.shape(sample.opacity),
        "ids": np.shape(sample.ids),
    }
    expected = {"positions": (count, 3), "colors": (count, 3), "opacity": (count,), "ids": (count,)}
    wrong = {name: shape for name, shape in lengths.items() if shape != expected[name]}
    if wrong or not sample.width > 0:
        raise ValueError(
            f"samples (time code {sample.time_code}): expected {expected} and a width > 0, "
            f"received {lengths}, width {sample.width}"
        )


def validate_usd(path: str | Path) -> list[str]:
    """The error messages of every registered ``pxr.UsdValidation`` validator on the file."""
    from pxr import Usd, UsdValidation

    stage = Usd.Stage.Open(str(path))
    registry = UsdValidation.ValidationRegistry()
    validators = registry.GetOrLoadValidatorsByName(
        [metadata.name for metadata in registry.GetAllValidatorMetadata()]
    )
    errors = UsdValidation.ValidationContext(validators).Validate(stage)
    return [
        f"{error.GetName()}: {error.GetMessage()}"
        for error in errors
        if error.GetType() == UsdValidation.ValidationErrorType.Error
    ]


def point_sample_lengths(path: str | Path) -> list[dict]:
    """Per time sample of the points prim the length of each per-point array, read back."""
    from pxr import Usd, UsdGeom

    stage = Usd.Stage.Open(str(path))
    points = UsdGeom.Points(stage.GetPrimAtPath(POINTS_PRIM))
    color = UsdGeom.PrimvarsAPI(points).GetPrimvar("displayColor")
    opacity = UsdGeom.PrimvarsAPI(points).GetPrimvar("displayOpacity")
    rows = []
    for code in points.GetPointsAttr().GetTimeSamples():
        rows.append(
            {
                "time_code": code,
                "points": len(points.GetPointsAttr().Get(code)),
                "widths": len(points.GetWidthsAttr().Get(code)),
                "ids": len(points.GetIdsAttr().Get(code)),
                "displayColor": len(color.Get(code)),
                "displayOpacity": len(opacity.Get(code)),
                "extent": len(points.GetExtentAttr().Get(code)),
            }
        )
    return rows


def read_points(path: str | Path, time_code: float) -> np.ndarray:
    """(k, 3) float32 points of the points prim at ``time_code``, as stored (local)."""
    from pxr import Usd, UsdGeom

    stage = Usd.Stage.Open(str(path))
    points = UsdGeom.Points(stage.GetPrimAtPath(POINTS_PRIM))
    return np.asarray(points.GetPointsAttr().Get(Usd.TimeCode(time_code)), dtype=np.float32)


def read_world_points(path: str | Path, time_code: float) -> np.ndarray:
    """(k, 3) float64 points of the points prim at ``time_code`` in world (stage) space.

    The prim's local-to-world matrix (double precision: the local origin's
    translate and the up-axis rotation) applied to the stored points, as a DCC
    tool places them.
    """
    from pxr import Usd, UsdGeom

    stage = Usd.Stage.Open(str(path))
    points = UsdGeom.Points(stage.GetPrimAtPath(POINTS_PRIM))
    code = Usd.TimeCode(time_code)
    matrix = np.array(points.ComputeLocalToWorldTransform(code), dtype=np.float64)
    local = np.asarray(points.GetPointsAttr().Get(code), dtype=np.float64)
    return local @ matrix[:3, :3] + matrix[3, :3]  # USD matrices act on row vectors


__all__ = [
    "POINTS_PRIM",
    "ROOT_PRIM",
    "TIME_CODES_PER_SECOND",
    "PointSample",
    "check_sample",
    "export_validated",
    "point_sample_lengths",
    "read_points",
    "read_world_points",
    "validate_usd",
    "write_points_animation",
]
