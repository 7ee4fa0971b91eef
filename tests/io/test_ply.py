import numpy as np
import pytest

from otmorph.errors import InputFileError
from otmorph.io.ply import ply_bytes, read_ply_vertices, write_ply


def _cloud(rng, n=50):
    points = rng.normal(size=(n, 3)).astype(np.float32)
    return {
        "x": points[:, 0],
        "y": points[:, 1],
        "z": points[:, 2],
        "label": rng.integers(0, 4, n).astype(np.int32),
    }


def test_binary_round_trip_keeps_every_property(tmp_path, rng):
    cloud = _cloud(rng)
    write_ply(tmp_path / "c.ply", cloud, comments=("test",))
    read = read_ply_vertices(tmp_path / "c.ply")
    assert list(read) == ["x", "y", "z", "label"]
    for name, values in cloud.items():
        np.testing.assert_array_equal(read[name], values)


def test_ascii_and_big_endian(tmp_path):
    (tmp_path / "a.ply").write_text(
        "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
        "property float z\nend_header\n1 2 3\n4 5 6\n"
    )
    np.testing.assert_array_equal(read_ply_vertices(tmp_path / "a.ply")["z"], [3, 6])
    data = np.array([(1.0, 2.0, 3.0)], dtype=">f4,>f4,>f4").tobytes()
    header = (
        b"ply\nformat binary_big_endian 1.0\nelement vertex 1\nproperty float x\n"
        b"property float y\nproperty float z\nend_header\n"
    )
    (tmp_path / "b.ply").write_bytes(header + data)
    np.testing.assert_array_equal(read_ply_vertices(tmp_path / "b.ply")["y"], [2.0])


def test_truncated_file_is_refused_with_counts(tmp_path, rng):
    data = ply_bytes(_cloud(rng, 100))
    (tmp_path / "t.ply").write_bytes(data[:-40])
    with pytest.raises(InputFileError, match=r"t\.ply: truncated PLY.*100 vertices.*97"):
        read_ply_vertices(tmp_path / "t.ply")


def test_header_that_undercounts_is_refused(tmp_path, rng):
    data = ply_bytes(_cloud(rng, 10)).replace(b"element vertex 10", b"element vertex 8")
    (tmp_path / "u.ply").write_bytes(data)
    with pytest.raises(InputFileError, match="declares 8 vertices"):
        read_ply_vertices(tmp_path / "u.ply")


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (b"plx\n", "not a PLY file"),
        (b"ply\nformat binary_little_endian 1.0\nelement vertex 3\n", "no 'end_header'"),
        (b"ply\nformat weird 1.0\nend_header\n", "unknown PLY format"),
        (
            b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nend_header\n",
            "unsupported property",
        ),
    ],
)
def test_corrupt_headers(tmp_path, content, message):
    (tmp_path / "c.ply").write_bytes(content)
    with pytest.raises(InputFileError, match=message):
        read_ply_vertices(tmp_path / "c.ply")
