"""USD car-paint materials: the full shader and a UsdPreviewSurface fallback, and a usdz.

Layout of one material (``material.usda`` beside its ``textures/`` folder)::

    /CarPaint                        Material, the defaultPrim
        outputs:surface              → PreviewSurface (what every renderer can show)
        outputs:otmorph:surface      → CarPaint (otmorph's shader, render context "otmorph")
        PreviewSurface               UsdPreviewSurface: colour, roughness, clear coat
        CarPaint                     otmorph_carpaint (Sdr definition in otmorph/shaders)
        <Texture>                    UsdUVTexture per bundle texture, raw colour space,
                                     relative ./textures/… paths, nearest filtering

The preview is an approximation for viewers without the shader: diffuse
colour = a × mean colour table + the mean flake colour of the level-0
slices, roughness = √α of the first lobe, a clear coat of the paint's IOR.
"""

from __future__ import annotations

import struct
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from otmorph.io.artifacts import atomic_path

MATERIAL_PRIM = "/CarPaint"
SHADER_ID = "otmorph_carpaint"
RENDER_CONTEXT = "otmorph"
# shader input ← (texture file under ./textures, texture output, its type name)
TEXTURE_INPUTS = {
    "colorTable": ("color_table.exr", "rgb", "color3f"),
    "cdf": ("cdf.exr", "r", "float"),
    "inverseCdf": ("inverse_cdf.exr", "r", "float"),
    "boxCorners": ("box_corners.exr", "rgb", "float3"),
    "random": ("random.exr", "r", "float"),
}


@dataclass(frozen=True)
class CarPaintMaterial:
    """What goes into one material besides the textures.

    Attributes
    ----------
    diffuse : float
    lobes : (K, 3) float, per lobe (specular, spread, F0)
    clearcoat_ior : float
    slice_grid : dict
        ``num_thetaF``, ``num_thetaI``, ``max_thetaI``, ``thetaFI_sliceLUT``.
    cluster_columns : int
        Columns of the CDF texture.
    mip_levels : int
    offsets : (3, 2) float
    preview_color : (3,) float
        UsdPreviewSurface diffuse colour, linear RGB in [0, 1].
    documentation : str
        What this material is (paint, mix and weights).
    """

    diffuse: float
    lobes: np.ndarray
    clearcoat_ior: float
    slice_grid: dict
    cluster_columns: int
    mip_levels: int
    offsets: np.ndarray
    preview_color: np.ndarray
    documentation: str


def write_car_paint_material(path: str | Path, material: CarPaintMaterial) -> None:
    """Write ``material.usda`` (atomically, validated) beside an existing ``textures/`` folder.

    Raises
    ------
    ValueError
        A texture of :data:`TEXTURE_INPUTS` is missing, or USD validation reports errors.
    """
    from pxr import Sdf, Usd, UsdGeom, UsdShade, Vt

    from otmorph.io.usd import export_validated

    path = Path(path)
    if path.suffix != ".usda":
        raise ValueError(f"path: expected a .usda name, received {path.name!r}")
    missing = [
        name
        for name, _, _ in TEXTURE_INPUTS.values()
        if not (path.parent / "textures" / name).is_file()
    ]
    if missing:
        raise ValueError(f"{path.parent / 'textures'}: expected the textures {missing}, not found")
    layer = Sdf.Layer.CreateAnonymous(".usda")
    stage = Usd.Stage.Open(layer)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    shade = UsdShade.Material.Define(stage, MATERIAL_PRIM)
    stage.SetDefaultPrim(shade.GetPrim())
    shade.GetPrim().SetDocumentation(material.documentation)

    preview = UsdShade.Shader.Define(stage, f"{MATERIAL_PRIM}/PreviewSurface")
    preview.CreateIdAttr("UsdPreviewSurface")
    color = np.clip(np.asarray(material.preview_color, dtype=np.float64), 0.0, 1.0)
    preview.CreateInput("diffuseColor", Sdf.ValueTypeNames.Color3f).Set(tuple(color.tolist()))
    roughness = float(np.sqrt(max(material.lobes[0][1], 0.0))) if len(material.lobes) else 0.5
    preview.CreateInput("roughness", Sdf.ValueTypeNames.Float).Set(min(roughness, 1.0))
    preview.CreateInput("metallic", Sdf.ValueTypeNames.Float).Set(0.0)
    preview.CreateInput("clearcoat", Sdf.ValueTypeNames.Float).Set(1.0)
    preview.CreateInput("clearcoatRoughness", Sdf.ValueTypeNames.Float).Set(0.01)
    preview.CreateInput("ior", Sdf.ValueTypeNames.Float).Set(float(material.clearcoat_ior))
    shade.CreateSurfaceOutput().ConnectToSource(preview.ConnectableAPI(), "surface")

    paint = UsdShade.Shader.Define(stage, f"{MATERIAL_PRIM}/CarPaint")
    paint.CreateIdAttr(SHADER_ID)
    lobes = np.asarray(material.lobes, dtype=np.float64).reshape(-1, 3)
    values = {
        "diffuse": (Sdf.ValueTypeNames.Float, float(material.diffuse)),
        "lobeSpecular": (Sdf.ValueTypeNames.FloatArray, Vt.FloatArray(lobes[:, 0].tolist())),
        "lobeSpread": (Sdf.ValueTypeNames.FloatArray, Vt.FloatArray(lobes[:, 1].tolist())),
        "lobeF0": (Sdf.ValueTypeNames.FloatArray, Vt.FloatArray(lobes[:, 2].tolist())),
        "clearcoatIor": (Sdf.ValueTypeNames.Float, float(material.clearcoat_ior)),
        "randomOffsets": (
            Sdf.ValueTypeNames.Float2Array,
            Vt.Vec2fArray([tuple(row) for row in np.asarray(material.offsets).tolist()]),
        ),
        "clusterColumns": (Sdf.ValueTypeNames.Int, int(material.cluster_columns)),
        "mipLevels": (Sdf.ValueTypeNames.Int, int(material.mip_levels)),
        "numThetaF": (Sdf.ValueTypeNames.Int, int(material.slice_grid["num_thetaF"])),
        "numThetaI": (Sdf.ValueTypeNames.Int, int(material.slice_grid["num_thetaI"])),
        "maxThetaI": (Sdf.ValueTypeNames.Int, int(material.slice_grid["max_thetaI"])),
        "sliceLut": (
            Sdf.ValueTypeNames.IntArray,
            Vt.IntArray([int(v) for v in material.slice_grid["thetaFI_sliceLUT"]]),
        ),
    }
    for name, (type_name, value) in values.items():
        paint.CreateInput(name, type_name).Set(value)
    for name, (file_name, output, type_name) in TEXTURE_INPUTS.items():
        texture = UsdShade.Shader.Define(
            stage, f"{MATERIAL_PRIM}/{name[0].upper()}{name[1:]}Texture"
        )
        texture.CreateIdAttr("UsdUVTexture")
        texture.CreateInput("file", Sdf.ValueTypeNames.Asset).Set(f"./textures/{file_name}")
        texture.CreateInput("sourceColorSpace", Sdf.ValueTypeNames.Token).Set("raw")
        texture.CreateInput("wrapS", Sdf.ValueTypeNames.Token).Set("repeat")
        texture.CreateInput("wrapT", Sdf.ValueTypeNames.Token).Set("repeat")
        value_type = getattr(Sdf.ValueTypeNames, "Float3" if output == "rgb" else "Float")
        texture_output = texture.CreateOutput(output, value_type)
        paint.CreateInput(
            name, getattr(Sdf.ValueTypeNames, _TYPE_NAMES[type_name])
        ).ConnectToSource(texture_output)
    shade.CreateSurfaceOutput(RENDER_CONTEXT).ConnectToSource(paint.ConnectableAPI(), "surface")

    export_validated(layer, path)


_TYPE_NAMES = {"color3f": "Color3f", "float3": "Float3", "float": "Float"}


def write_usdz(material: str | Path, path: str | Path) -> None:
    """Package ``material`` (a ``.usda``) and the textures it references into ``path`` (.usdz)."""
    from pxr import Sdf, UsdUtils

    path = Path(path)
    if path.suffix != ".usdz":
        raise ValueError(f"path: expected a .usdz name, received {path.name!r}")
    with atomic_path(path) as temporary:
        if not UsdUtils.CreateNewUsdzPackage(Sdf.AssetPath(str(material)), str(temporary)):
            raise OSError(f"{path}: USD could not write the package")
        _fix_zip_dates(temporary)


# 1980-01-01 00:00 in MS-DOS time and date fields, zip's earliest
_DOS_TIME, _DOS_DATE = 0, (1 << 5) | 1


def _fix_zip_dates(path: Path) -> None:
    """Overwrite every member's modification date with a fixed one, in place.

    USD stamps the members with the files' modification times, which would make
    the package's bytes depend on when the inputs were written. Only the
    two-byte date fields change, so the 64-byte alignment usdz needs stays.
    """
    with zipfile.ZipFile(path) as archive:
        members = archive.infolist()
    data = bytearray(path.read_bytes())
    end = data.rfind(b"PK\x05\x06")
    directory = struct.unpack_from("<I", data, end + 16)[0]
    for member in members:
        # local file header: time and date at bytes 10–13
        struct.pack_into("<HH", data, member.header_offset + 10, _DOS_TIME, _DOS_DATE)
        # central directory entry: time and date at bytes 12–15
        if data[directory : directory + 4] != b"PK\x01\x02":
            raise OSError(f"{path}: unexpected zip central directory layout")
        struct.pack_into("<HH", data, directory + 12, _DOS_TIME, _DOS_DATE)
        name_length, extra_length, comment_length = struct.unpack_from("<HHH", data, directory + 28)
        directory += 46 + name_length + extra_length + comment_length
    path.write_bytes(bytes(data))


__all__ = [
    "MATERIAL_PRIM",
    "RENDER_CONTEXT",
    "SHADER_ID",
    "TEXTURE_INPUTS",
    "CarPaintMaterial",
    "write_car_paint_material",
    "write_usdz",
]
