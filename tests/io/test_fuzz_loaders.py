"""Fuzzing the scan and paint loaders: random bytes and random valid-looking headers.

The only acceptable failure is the documented one, :class:`otmorph.errors.InputFileError`
(naming the file); anything else — a crash, a numpy error, a hang — is a bug.
Seeded (``derandomize``) so that CI runs the same examples every time.
"""

from __future__ import annotations

import struct
import tempfile
from pathlib import Path

import numpy as np
import yaml
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from otmorph.errors import InputFileError
from otmorph.io.images import write_exr
from otmorph.io.paints import read_paint_directory
from otmorph.io.scans import load_scan

FUZZ = settings(
    max_examples=150,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow],
)
SCAN_SUFFIXES = (
    ".ply",
    ".xyz",
    ".txt",
    ".pcd",
    ".npy",
    ".npz",
    ".obj",
    ".stl",
    ".las",
    ".laz",
    ".e57",
)
PLY_TYPES = (
    "char",
    "uchar",
    "short",
    "ushort",
    "int",
    "uint",
    "float",
    "double",
    "int8",
    "float32",
)


def _load_or_documented_error(path: Path, labels: str = "none") -> None:
    try:
        scan = load_scan(path, labels=labels, mesh_samples=50)
    except InputFileError as error:
        assert str(path) in str(error)
        return
    # what loads must be a valid scan
    assert scan.points.ndim == 2 and scan.points.shape[1] == 3 and len(scan.points) >= 1
    assert np.isfinite(scan.points).all()


@FUZZ
@given(data=st.binary(max_size=2048), suffix=st.sampled_from(SCAN_SUFFIXES))
@example(data=b"PK\x05\x06", suffix=".npy")  # found by this test: numpy opens it as a zip
@example(data=b"PK\x05\x06", suffix=".npz")
def test_random_bytes_as_a_scan(data, suffix):
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / f"scan{suffix}"
        path.write_bytes(data)
        _load_or_documented_error(path)


@st.composite
def ply_files(draw):
    """A header that looks right (sometimes lies), then a body of random or plausible bytes."""
    fmt = draw(st.sampled_from(["ascii", "binary_little_endian", "binary_big_endian", "weird"]))
    count = draw(st.integers(min_value=-2, max_value=40))
    names = draw(
        st.lists(
            st.sampled_from(["x", "y", "z", "red", "green", "blue", "label", "nx", "q"]),
            min_size=0,
            max_size=7,
        )
    )
    types = [draw(st.sampled_from(PLY_TYPES)) for _ in names]
    lines = ["ply", f"format {fmt} 1.0", f"element vertex {count}"]
    lines += [f"property {kind} {name}" for kind, name in zip(types, names, strict=True)]
    if draw(st.booleans()):
        lines.append("element face 1\nproperty list uchar int vertex_indices")
    lines.append("end_header")
    header = ("\n".join(lines) + "\n").encode()
    if draw(st.booleans()):
        body = draw(st.binary(max_size=1024))
    elif fmt == "ascii":
        rows = max(count, 0) + draw(st.integers(-2, 2))
        values = draw(
            st.lists(
                st.floats(allow_nan=True, allow_infinity=True, width=32),
                min_size=max(rows, 0) * len(names),
                max_size=max(rows, 0) * len(names),
            )
        )
        body = "\n".join(
            " ".join(repr(v) for v in values[i * len(names) : (i + 1) * len(names)])
            for i in range(max(rows, 0))
        ).encode()
    else:
        body = struct.pack(f"<{max(count, 0) * 3}f", *([0.5] * max(count, 0) * 3))
    return header + body


@FUZZ
@given(content=ply_files(), labels=st.sampled_from(["none", "column"]))
def test_valid_looking_ply_headers(content, labels):
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "scan.ply"
        path.write_bytes(content)
        _load_or_documented_error(path, labels)


@st.composite
def ply_meshes(draw):
    """PLY meshes with random polygon lists (lengths 0–6, indices in and out of range),
    extra face properties before or after the list, counts that sometimes lie, and a
    body sometimes cut short."""
    encoding = draw(st.sampled_from(["ascii", "binary_little_endian", "binary_big_endian"]))
    vertices = draw(st.integers(0, 8))
    faces = draw(
        st.lists(st.lists(st.integers(-1, vertices + 1), min_size=0, max_size=6), max_size=8)
    )
    flags_first = draw(st.booleans())
    declared = len(faces) + draw(st.sampled_from([0, 0, 0, -1, 1]))
    count_type = draw(st.sampled_from(["uchar", "int", "uint"]))
    lines = ["ply", f"format {encoding} 1.0", f"element vertex {vertices}"]
    lines += ["property float x", "property float y", "property float z"]
    lines.append(f"element face {max(declared, 0)}")
    face_lines = [f"property list {count_type} int vertex_indices"]
    face_lines.insert(0 if flags_first else 1, "property int flags")
    lines += [*face_lines, "end_header"]
    header = ("\n".join(lines) + "\n").encode()
    coordinates = draw(
        st.lists(st.floats(-10, 10, width=32), min_size=3 * vertices, max_size=3 * vertices)
    )
    if encoding == "ascii":
        rows = [" ".join(map(repr, coordinates[3 * i : 3 * i + 3])) for i in range(vertices)]
        for face in faces:
            words = [str(len(face)), *map(str, face)]
            rows.append(" ".join(["0", *words] if flags_first else [*words, "0"]))
        body = ("\n".join(rows) + "\n").encode()
    else:
        order = "<" if encoding == "binary_little_endian" else ">"
        count_code = {"uchar": "B", "int": "i", "uint": "I"}[count_type]
        body = struct.pack(f"{order}{3 * vertices}f", *coordinates)
        for face in faces:
            listed = struct.pack(f"{order}{count_code}{len(face)}i", len(face), *face)
            flags = struct.pack(f"{order}i", 0)
            body += flags + listed if flags_first else listed + flags
    cut = draw(st.integers(0, len(body))) if draw(st.booleans()) else len(body)
    return header + body[:cut]


@FUZZ
@given(content=ply_meshes())
def test_ply_meshes_with_random_polygons(content):
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "mesh.ply"
        path.write_bytes(content)
        _load_or_documented_error(path)


@st.composite
def paint_parameters(draw):
    """paint.yaml documents: mostly right keys, values that may be wrong."""
    number = st.one_of(
        st.floats(allow_nan=True, allow_infinity=True), st.integers(-5, 5), st.text(max_size=3)
    )
    lut_length = draw(st.integers(0, 4))
    document = {
        "format": draw(st.sampled_from(["otmorph-paint/1", "otmorph-paint/2", 1])),
        "color_space": draw(st.sampled_from(["linear_rec709", "srgb"])),
        "diffuse": draw(number),
        "lobes": draw(
            st.lists(
                st.fixed_dictionaries({"specular": number, "spread": number, "f0": number}),
                max_size=3,
            )
        ),
        "clearcoat_ior": draw(number),
        "slice_grid": {
            "num_thetaF": draw(st.integers(-1, 3)),
            "num_thetaI": draw(st.integers(-1, 3)),
            "max_thetaI": draw(st.integers(-1, 3)),
            "thetaFI_sliceLUT": draw(
                st.lists(st.integers(-1, 4), min_size=lut_length, max_size=lut_length)
            ),
        },
    }
    if draw(st.booleans()):
        document.pop(draw(st.sampled_from(sorted(document))))
    return document


@FUZZ
@given(
    document=paint_parameters(),
    slices=st.integers(0, 3),
    slice_bytes=st.one_of(st.none(), st.binary(max_size=256)),
    table_bytes=st.one_of(st.none(), st.binary(max_size=128)),
)
def test_paint_directories_with_random_parameters_and_images(
    document, slices, slice_bytes, table_bytes
):
    with tempfile.TemporaryDirectory() as folder:
        paint = Path(folder) / "paint"
        (paint / "flakes").mkdir(parents=True)
        (paint / "paint.yaml").write_text(yaml.safe_dump(document))
        if table_bytes is None:
            write_exr(paint / "color_table.exr", np.full((2, 2, 3), 0.5, dtype=np.float32))
        else:
            (paint / "color_table.exr").write_bytes(table_bytes)
        for index in range(slices):
            target = paint / "flakes" / f"{index:04d}.exr"
            if slice_bytes is None:
                write_exr(target, np.full((4, 4, 3), 0.1 * index, dtype=np.float32))
            else:
                target.write_bytes(slice_bytes)
        try:
            measured = read_paint_directory(paint)
        except InputFileError as error:
            assert str(paint) in str(error)
            return
        assert measured.flakes.ndim == 4 and np.isfinite(measured.flakes).all()
