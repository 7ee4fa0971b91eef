"""LiDAR files as field and greenhouse scanners deliver them: LAS, LAZ and E57.

Each file is written here by the test (laspy, pye57), in georeferenced
coordinates where the format stores them that way.
"""

from __future__ import annotations

import numpy as np
import pytest

from otmorph.errors import InputFileError
from otmorph.io.scans import load_scan
from tests.io.foreign_files import write_las

# a field plant in UTM-like coordinates (metres)
EASTING, NORTHING = 512345.0, 5412345.0


def _plant(rng, count=500):
    local = rng.normal(scale=[0.1, 0.1, 0.25], size=(count, 3)) + np.array([0, 0, 0.3])
    return local + np.array([EASTING, NORTHING, 210.0])


@pytest.mark.parametrize("suffix", [".las", ".laz"])
def test_georeferenced_las_and_laz_keep_every_digit(tmp_path, rng, suffix):
    points = _plant(rng)
    colors = rng.integers(0, 65536, size=(len(points), 3)).astype(np.uint16)
    labels = rng.integers(0, 4, len(points)).astype(np.uint16)
    write_las(tmp_path / f"plant{suffix}", points, colors=colors, labels=labels)
    scan = load_scan(tmp_path / f"plant{suffix}", labels="column")
    assert scan.points.dtype == np.float64
    # the file stores integers at 0.1 mm steps: what comes back is the input to that step
    np.testing.assert_allclose(scan.points, points, rtol=0, atol=0.5e-4 + 1e-9)
    np.testing.assert_allclose(scan.colors, colors / 65535.0, atol=1e-6)
    np.testing.assert_array_equal(scan.labels, labels)


def test_las_labels_fall_back_to_classification_and_8_bit_colours(tmp_path, rng):
    points = _plant(rng, 200)
    colors = rng.integers(0, 256, size=(200, 3)).astype(np.uint16)
    classes = rng.integers(1, 6, 200).astype(np.uint8)
    write_las(tmp_path / "c.las", points, colors=colors, classification=classes, version="1.2")
    scan = load_scan(tmp_path / "c.las", labels="column")
    np.testing.assert_array_equal(scan.labels, classes)
    np.testing.assert_allclose(scan.colors, colors / 255.0, atol=1e-6)  # 8-bit values in 16 bits
    assert load_scan(tmp_path / "c.las").labels is None  # labels: none ignores them


def test_las_with_zero_points_is_refused(tmp_path):
    write_las(tmp_path / "empty.las", np.zeros((0, 3)))
    with pytest.raises(InputFileError, match=r"empty\.las: LAS file holds no points"):
        load_scan(tmp_path / "empty.las")


def test_laz_without_its_backend_is_refused(tmp_path, rng, monkeypatch):
    import laspy

    write_las(tmp_path / "plant.laz", _plant(rng, 100))
    monkeypatch.setattr(laspy.LazBackend, "detect_available", classmethod(lambda cls: ()))
    with pytest.raises(
        InputFileError, match=r"plant\.laz: LAZ-compressed points, but no LAZ backend"
    ) as error:
        load_scan(tmp_path / "plant.laz")
    assert "lazrs" in str(error.value)


def test_truncated_laz_is_refused(tmp_path, rng):
    write_las(tmp_path / "plant.laz", _plant(rng, 2000))
    data = (tmp_path / "plant.laz").read_bytes()
    (tmp_path / "cut.laz").write_bytes(data[: len(data) // 2])
    with pytest.raises(InputFileError, match=r"cut\.laz: not a readable LAS/LAZ file"):
        load_scan(tmp_path / "cut.laz")


def test_e57_scans_are_placed_by_their_poses(tmp_path, rng):
    import pye57

    # E57 keeps each scan in its scanner's frame and a pose (rotation, translation) to the
    # world: two scans of one plant from two stations
    world = _plant(rng, 600)
    stations = [np.array([EASTING - 2.0, NORTHING, 210.0]), np.array([EASTING, NORTHING + 3, 211])]
    quarter = np.array([np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)])  # w x y z: 90° about z
    turn = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    halves = [world[:300], world[300:]]
    colors = rng.integers(0, 256, size=(600, 3)).astype(np.uint8)
    file = pye57.E57(str(tmp_path / "plant.e57"), mode="w")
    for index, (part, station) in enumerate(zip(halves, stations, strict=True)):
        rotation = turn if index else np.eye(3)
        local = (part - station) @ rotation  # scanner frame: world = rotation @ local + station
        shade = colors[300 * index : 300 * (index + 1)]
        file.write_scan_raw(
            {
                "cartesianX": local[:, 0],
                "cartesianY": local[:, 1],
                "cartesianZ": local[:, 2],
                "colorRed": shade[:, 0],
                "colorGreen": shade[:, 1],
                "colorBlue": shade[:, 2],
            },
            name=f"station {index}",
            rotation=quarter if index else np.array([1.0, 0, 0, 0]),
            translation=station,
        )
    file.close()
    scan = load_scan(tmp_path / "plant.e57")
    # pye57 stores cartesian coordinates in single precision: a few micrometres near a station
    np.testing.assert_allclose(scan.points, world, rtol=0, atol=1e-5)
    np.testing.assert_allclose(scan.colors, colors / 255.0, atol=1e-6)
    assert scan.labels is None
