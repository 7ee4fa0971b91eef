"""PLY meshes as modellers and scanners write them: any polygons, any extra properties.

Each file is written here, by the test, in the style of one tool: Blender
(binary, quads beside triangles, normals, UVs and colours per vertex),
MeshLab/VCG (a per-face ``flags`` after the index list), ASCII with polygons,
a concave polygon that a fan would triangulate wrongly, big-endian.
"""

from __future__ import annotations

import numpy as np
import pytest

from otmorph.errors import InputFileError
from otmorph.io.ply import read_ply_mesh
from otmorph.io.scans import load_scan
from otmorph.meshes.triangulate import triangulate_polygons
from tests.io.foreign_files import write_ply_mesh


def _grid(rows: int = 3, columns: int = 4, offset=(0.0, 0.0, 0.0)):
    """A flat (rows × columns) unit grid in z = 0: vertices and its quads."""
    y, x = np.mgrid[0 : rows + 1, 0 : columns + 1]
    vertices = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)]) + offset
    quads = []
    for r in range(rows):
        for c in range(columns):
            a = r * (columns + 1) + c
            quads.append([a, a + 1, a + columns + 2, a + columns + 1])
    return vertices, quads


def _xyz(vertices, dtype=np.float32) -> dict[str, np.ndarray]:
    return {axis: vertices[:, i].astype(dtype) for i, axis in enumerate("xyz")}


def _blender_style(vertices, quads):
    """Blender's PLY export: quads kept, some split into triangles; normals, UVs, colours."""
    faces = []
    for index, quad in enumerate(quads):
        faces += [quad] if index % 3 else [quad[:3], [quad[0], quad[2], quad[3]]]
    count = len(vertices)
    properties = {
        **_xyz(vertices),
        "nx": np.zeros(count, np.float32),
        "ny": np.zeros(count, np.float32),
        "nz": np.ones(count, np.float32),
        "s": (vertices[:, 0] / 4).astype(np.float32),
        "t": (vertices[:, 1] / 3).astype(np.float32),
        "red": np.full(count, 255, np.uint8),
        "green": (vertices[:, 0] * 60).astype(np.uint8),
        "blue": np.zeros(count, np.uint8),
        "alpha": np.full(count, 255, np.uint8),
    }
    return properties, faces


def test_blender_mixed_quads_and_triangles(tmp_path):
    vertices, quads = _grid()
    properties, faces = _blender_style(vertices, quads)
    write_ply_mesh(tmp_path / "leaf.ply", properties, faces, index_types=("u1", "u4"))
    mesh = read_ply_mesh(tmp_path / "leaf.ply")
    assert sorted(set(mesh.faces.lengths.tolist())) == [3, 4]
    assert len(mesh.faces.lengths) == len(faces)
    np.testing.assert_array_equal(mesh.faces.values, np.concatenate(faces))
    scan = load_scan(tmp_path / "leaf.ply", mesh_samples=4000, seed=3)
    # on the 4 × 3 sheet, spread over all of it
    assert scan.points.shape == (4000, 3)
    assert np.all(np.abs(scan.points[:, 2]) < 1e-6)
    assert scan.points[:, 0].min() < 0.05 and scan.points[:, 0].max() > 3.95
    assert scan.points[:, 1].min() < 0.05 and scan.points[:, 1].max() > 2.95
    # uniform by area: a quarter of the sheet holds about a quarter of the points
    share = np.mean(scan.points[:, 0] < 1.0)
    assert abs(share - 0.25) < 0.03
    # green = 60 x / 255, interpolated across the faces
    np.testing.assert_allclose(scan.colors[:, 1], 60 * scan.points[:, 0] / 255, atol=1e-5)
    np.testing.assert_allclose(scan.colors[:, 0], 1.0)
    # seeded: the same seed gives the same points, another seed others
    again = load_scan(tmp_path / "leaf.ply", mesh_samples=4000, seed=3)
    np.testing.assert_array_equal(again.points, scan.points)
    other = load_scan(tmp_path / "leaf.ply", mesh_samples=4000, seed=4)
    assert not np.array_equal(other.points, scan.points)


def test_vcg_face_flags_after_the_index_list(tmp_path):
    vertices, quads = _grid(2, 2)
    faces = [quad[:3] for quad in quads] + [[q[0], q[2], q[3]] for q in quads]
    count = len(vertices)
    properties = {
        **_xyz(vertices),
        "flags": np.zeros(count, np.int32),
        "quality": np.ones(count, np.float32),
    }
    flags = np.arange(len(faces), dtype=np.int32)
    write_ply_mesh(tmp_path / "vcg.ply", properties, faces, {"flags": flags})
    mesh = read_ply_mesh(tmp_path / "vcg.ply")
    np.testing.assert_array_equal(mesh.faces.values, np.concatenate(faces))
    scan = load_scan(tmp_path / "vcg.ply", mesh_samples=500)
    assert scan.points[:, :2].min() >= -1e-9 and scan.points[:, :2].max() <= 2 + 1e-9
    # the same with the flags before the list, and big-endian
    write_ply_mesh(
        tmp_path / "vcg_be.ply",
        properties,
        faces,
        {"flags": flags},
        encoding="binary_big_endian",
        face_list_first=False,
    )
    np.testing.assert_array_equal(
        read_ply_mesh(tmp_path / "vcg_be.ply").faces.values, np.concatenate(faces)
    )


# An L whose first corner sits next to the reflex corner (1, 1): a fan from that corner
# would cover the missing square [1, 2] × [1, 2] and lose the square [0, 1] × [0, 1].
_L_SHAPE = np.array([[2, 1], [1, 1], [1, 2], [0, 2], [0, 0], [2, 0]], dtype=float)


def test_concave_polygon_is_covered_exactly(tmp_path):
    rotation = np.linalg.qr(np.random.default_rng(1).normal(size=(3, 3)))[0]
    flat = np.column_stack([_L_SHAPE, np.zeros(6)])
    vertices = flat @ rotation.T + [5.0, -2.0, 1.0]
    properties = _xyz(vertices, np.float64)
    write_ply_mesh(tmp_path / "concave.ply", properties, [list(range(6))])
    scan = load_scan(tmp_path / "concave.ply", mesh_samples=3000, seed=0)
    local = (scan.points - [5.0, -2.0, 1.0]) @ rotation  # back into the L's plane
    np.testing.assert_allclose(local[:, 2], 0, atol=1e-9)
    x, y = local[:, 0], local[:, 1]
    inside = (x > -1e-9) & (y > -1e-9) & (((x < 2 + 1e-9) & (y < 1 + 1e-9)) | (x < 1 + 1e-9))
    inside &= (x < 2 + 1e-9) & (y < 2 + 1e-9)
    assert inside.all()  # nothing in the missing square
    assert np.mean((x < 1) & (y < 1)) == pytest.approx(1 / 3, abs=0.04)  # each square a third
    triangles, skipped = triangulate_polygons(vertices, np.array([0, 6]), np.arange(6))
    corners = vertices[triangles]
    areas = 0.5 * np.linalg.norm(
        np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1
    )
    assert len(triangles) == 4 and skipped == 0
    assert areas.sum() == pytest.approx(3.0)


def test_ascii_mesh_with_polygons(tmp_path):
    # a pentagon, a quad and a triangle; the pentagon's extra face property is kept apart
    vertices = np.array(
        [[0, 0, 0], [2, 0, 0], [3, 1, 0], [1, 2, 0], [-1, 1, 0], [2, -1, 0], [0, -1, 0]], float
    )
    faces = [[0, 1, 2, 3, 4], [0, 6, 5, 1], [4, 0, 6]]
    properties = _xyz(vertices)
    properties["red"] = np.full(7, 200, np.uint8)
    properties["green"] = np.full(7, 100, np.uint8)
    properties["blue"] = np.full(7, 0, np.uint8)
    write_ply_mesh(
        tmp_path / "ascii.ply",
        properties,
        faces,
        {"quality": np.array([0.5, 1.0, 2.0], np.float32)},
        encoding="ascii",
    )
    mesh = read_ply_mesh(tmp_path / "ascii.ply")
    np.testing.assert_array_equal(mesh.faces.lengths, [5, 4, 3])
    scan = load_scan(tmp_path / "ascii.ply", mesh_samples=1000)
    np.testing.assert_allclose(scan.colors[0], [200 / 255, 100 / 255, 0], atol=1e-6)
    assert scan.points[:, 1].min() >= -1 - 1e-9 and scan.points[:, 1].max() <= 2 + 1e-9


def _triangle_ply(tmp_path, faces, declared=None, encoding="binary_little_endian"):
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], np.float32)
    properties = _xyz(vertices)
    path = tmp_path / "bad.ply"
    write_ply_mesh(path, properties, faces, encoding=encoding)
    if declared is not None:
        data = path.read_bytes()
        path.write_bytes(
            data.replace(f"element face {len(faces)}".encode(), f"element face {declared}".encode())
        )
    return path


@pytest.mark.parametrize("encoding", ["binary_little_endian", "ascii"])
def test_more_faces_declared_than_held(tmp_path, encoding):
    path = _triangle_ply(tmp_path, [[0, 1, 2], [1, 3, 2]], declared=3, encoding=encoding)
    with pytest.raises(InputFileError, match=r"bad\.ply: truncated PLY: header declares 3 faces"):
        load_scan(path)


@pytest.mark.parametrize("encoding", ["binary_little_endian", "ascii"])
def test_face_index_out_of_range(tmp_path, encoding):
    path = _triangle_ply(tmp_path, [[0, 1, 2], [1, 7, 2]], encoding=encoding)
    with pytest.raises(
        InputFileError,
        match=r"bad\.ply: face 1 refers to vertex 7; expected indices 0 to 3 \(the file "
        r"declares 4 vertices\)",
    ):
        load_scan(path)


def test_fewer_faces_declared_than_held(tmp_path):
    path = _triangle_ply(tmp_path, [[0, 1, 2], [1, 3, 2]], declared=1)
    with pytest.raises(InputFileError, match="declares 1 faces but the file holds 13 more bytes"):
        load_scan(path)


def test_degenerate_mesh_is_refused(tmp_path):
    path = _triangle_ply(tmp_path, [[0, 1], [0, 0, 0]])
    with pytest.raises(InputFileError, match=r"mesh surface area is 0\.0"):
        load_scan(path)


def test_triangulation_checks_its_arguments():
    with pytest.raises(ValueError, match="vertices: expected shape"):
        triangulate_polygons(np.zeros((3, 2)), np.array([0, 3]), np.arange(3))
    with pytest.raises(ValueError, match="offsets"):
        triangulate_polygons(np.zeros((3, 3)), np.array([0, 2]), np.arange(3))
    with pytest.raises(ValueError, match="indices"):
        triangulate_polygons(np.zeros((3, 3)), np.array([0, 3]), np.array([0, 1, 5]))
