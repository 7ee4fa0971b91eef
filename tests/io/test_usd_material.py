"""USD car-paint materials: both surface outputs, relative raw textures, Sdr-valid, usdz."""

import time
import zipfile

import numpy as np
import pytest
from pxr import Sdr, Usd, UsdShade

from otmorph.io.artifacts import sha256_file
from otmorph.io.images import write_exr
from otmorph.io.usd import validate_usd
from otmorph.io.usd_material import (
    SHADER_ID,
    TEXTURE_INPUTS,
    CarPaintMaterial,
    write_car_paint_material,
    write_usdz,
)
from otmorph.paints.statistics import paint_statistics
from otmorph.synthetic import synthetic_paint


@pytest.fixture(scope="module")
def bundle(tmp_path_factory):
    folder = tmp_path_factory.mktemp("material")
    paint = synthetic_paint("weak_blue", preset="ci", seed=2)
    statistics = paint_statistics(paint.flakes, levels=2)
    textures = {
        "cdf.exr": statistics.cdf[:, :, None],
        "inverse_cdf.exr": statistics.inverse_cdf[:, :, None].astype(np.float32),
        "box_corners.exr": statistics.box_corners,
        "random.exr": statistics.random[:, :, None],
        "color_table.exr": paint.color_table,
    }
    for name, pixels in textures.items():
        write_exr(folder / "textures" / name, pixels)
    material = CarPaintMaterial(
        paint.diffuse,
        paint.lobes,
        paint.clearcoat_ior,
        paint.grid.to_dict(),
        50,
        2,
        statistics.offsets,
        np.array([0.05, 0.07, 0.2]),
        "test paint",
    )
    return folder, material


def test_material_has_both_surfaces_and_validates(bundle):
    folder, material = bundle
    write_car_paint_material(folder / "material.usda", material)
    assert validate_usd(folder / "material.usda") == []
    stage = Usd.Stage.Open(str(folder / "material.usda"))
    shade = UsdShade.Material(stage.GetDefaultPrim())
    preview = shade.ComputeSurfaceSource()[0]
    assert preview.GetIdAttr().Get() == "UsdPreviewSurface"
    paint = shade.ComputeSurfaceSource("otmorph")[0]
    assert paint.GetIdAttr().Get() == SHADER_ID
    assert Sdr.Registry().GetShaderNodeByIdentifier(SHADER_ID) is not None
    assert list(paint.GetInput("lobeSpread").Get()) == pytest.approx(material.lobes[:, 1])
    for name, (file_name, _, _) in TEXTURE_INPUTS.items():
        source = paint.GetInput(name).GetConnectedSources()[0][0].source
        texture = UsdShade.Shader(source.GetPrim())
        assert texture.GetIdAttr().Get() == "UsdUVTexture"
        assert texture.GetInput("file").Get().path == f"./textures/{file_name}"
        assert texture.GetInput("sourceColorSpace").Get() == "raw"


def test_usdz_packs_the_textures_and_does_not_depend_on_file_times(bundle, tmp_path):
    folder, material = bundle
    write_car_paint_material(folder / "material.usda", material)
    write_usdz(folder / "material.usda", tmp_path / "a.usdz")
    time.sleep(1.1)
    (folder / "textures" / "cdf.exr").touch()
    write_usdz(folder / "material.usda", tmp_path / "b.usdz")
    assert sha256_file(tmp_path / "a.usdz") == sha256_file(tmp_path / "b.usdz")
    assert validate_usd(tmp_path / "a.usdz") == []
    names = zipfile.ZipFile(tmp_path / "a.usdz").namelist()
    assert names[0] == "material.usda"
    assert {f"textures/{file}" for file, _, _ in TEXTURE_INPUTS.values()} <= set(names)
    assert not any(name.endswith(".json") for name in names)


def test_a_missing_texture_is_named_and_nothing_is_written(bundle, tmp_path):
    _, material = bundle
    (tmp_path / "textures").mkdir()
    with pytest.raises(ValueError, match=r"cdf\.exr"):
        write_car_paint_material(tmp_path / "material.usda", material)
    assert not (tmp_path / "material.usda").exists()
