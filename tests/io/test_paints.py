"""Paint directories: round trip, and the errors for broken ones."""

import shutil

import numpy as np
import pytest
import yaml

from otmorph.errors import InputFileError
from otmorph.io.images import write_exr
from otmorph.io.paints import read_paint_directory, write_paint_directory
from otmorph.synthetic.paints import synthetic_paint


@pytest.fixture(scope="module")
def paint():
    return synthetic_paint("sparkling_brown", "ci", seed=5)


@pytest.fixture
def paint_directory(tmp_path, paint):
    write_paint_directory(tmp_path / "brown", paint)
    return tmp_path / "brown"


def test_round_trip_is_exact(paint, paint_directory):
    read = read_paint_directory(paint_directory)
    np.testing.assert_array_equal(read.flakes, paint.flakes)
    np.testing.assert_array_equal(read.color_table, paint.color_table)
    np.testing.assert_array_equal(read.lobes, paint.lobes)
    assert read.grid == paint.grid
    assert read.parameters() == paint.parameters()


def test_missing_slice(paint_directory):
    (paint_directory / "flakes" / "0003.exr").unlink()
    with pytest.raises(InputFileError, match=r"flakes: .*6 slices.*missing 0003\.exr"):
        read_paint_directory(paint_directory)


def test_extra_slice(paint_directory):
    shutil.copy(paint_directory / "flakes" / "0000.exr", paint_directory / "flakes" / "0006.exr")
    with pytest.raises(InputFileError, match=r"unexpected slices beyond the grid 0006\.exr"):
        read_paint_directory(paint_directory)


def test_png_slice_where_float_exr_expected(paint_directory):
    (paint_directory / "flakes" / "0002.exr").unlink()
    (paint_directory / "flakes" / "0002.png").write_bytes(b"")
    with pytest.raises(
        InputFileError, match=r"0002\.png: flake slices must be float OpenEXR files named 0002\.exr"
    ):
        read_paint_directory(paint_directory)


def test_slices_of_differing_sizes(paint_directory):
    write_exr(paint_directory / "flakes" / "0004.exr", np.zeros((50, 96, 3)))
    with pytest.raises(InputFileError, match=r"0004\.exr: slice is 96×50, but 0000\.exr is 96×96"):
        read_paint_directory(paint_directory)


@pytest.mark.parametrize(("value", "message"), [(np.nan, "NaN or infinite"), (-1.0, "negative")])
def test_bad_pixel_values(paint_directory, paint, value, message):
    pixels = paint.flakes[1].copy()
    pixels[3, 4, 1] = value
    write_exr(paint_directory / "flakes" / "0001.exr", pixels)
    with pytest.raises(InputFileError, match=rf"0001\.exr: 1 pixel values .*{message}"):
        read_paint_directory(paint_directory)


def test_two_channel_slice(paint_directory):
    write_exr(paint_directory / "flakes" / "0001.exr", np.zeros((96, 96, 2)))
    with pytest.raises(InputFileError, match="expected RGB"):
        read_paint_directory(paint_directory)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"shininess": 3}, "unknown \\['shininess'\\]"),
        ({"diffuse": -0.1}, "diffuse: expected ≥ 0.0"),
        ({"clearcoat_ior": "glass"}, "clearcoat_ior: expected a finite number"),
        ({"lobes": [{"specular": 1, "spread": 0, "f0": 0.5}]}, r"lobes\[0\].spread: expected > 0"),
        ({"format": "axf"}, "format: expected 'otmorph-paint/1'"),
        (
            {
                "slice_grid": {
                    "num_thetaF": 4,
                    "num_thetaI": 3,
                    "max_thetaI": 3,
                    "thetaFI_sliceLUT": [0, 3, 5],
                }
            },
            "expected max_thetaI \\+ 1 = 4",
        ),
    ],
)
def test_bad_parameters_name_the_key(paint_directory, change, message):
    path = paint_directory / "paint.yaml"
    document = yaml.safe_load(path.read_text())
    document.update(change)
    path.write_text(yaml.safe_dump(document))
    with pytest.raises(InputFileError, match=message) as error:
        read_paint_directory(paint_directory)
    assert "paint.yaml" in str(error.value)


def test_missing_pieces(tmp_path, paint_directory):
    with pytest.raises(InputFileError, match="paint directory does not exist"):
        read_paint_directory(tmp_path / "nowhere")
    (paint_directory / "color_table.exr").unlink()
    with pytest.raises(InputFileError, match=r"color_table\.exr: file does not exist"):
        read_paint_directory(paint_directory)
