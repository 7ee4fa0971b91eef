"""PLY point clouds: a strict reader and a deterministic writer.

Written here rather than taken from open3d or trimesh because the scan loader
needs arbitrary per-vertex properties (``label``, colours) *and* precise
errors for truncated files and headers whose counts lie; open3d drops custom
properties and both libraries report truncation obscurely. Meshes (PLY files
with faces) are handed to trimesh by :mod:`otmorph.io.scans`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from otmorph.errors import InputFileError
from otmorph.io.artifacts import write_bytes

_SCALAR_TYPES = {
    "char": "i1",
    "int8": "i1",
    "uchar": "u1",
    "uint8": "u1",
    "short": "i2",
    "int16": "i2",
    "ushort": "u2",
    "uint16": "u2",
    "int": "i4",
    "int32": "i4",
    "uint": "u4",
    "uint32": "u4",
    "float": "f4",
    "float32": "f4",
    "double": "f8",
    "float64": "f8",
}
_ENCODINGS = {"ascii": None, "binary_little_endian": "<", "binary_big_endian": ">"}


@dataclass
class PlyElement:
    """One element of a PLY header (name, count, properties)."""

    name: str
    count: int
    properties: list[tuple[str, str]] = field(default_factory=list)  # (name, numpy type)
    has_lists: bool = False


@dataclass
class PlyHeader:
    encoding: str
    elements: list[PlyElement]
    data_offset: int  # bytes from the start of the file to the first data byte

    def element(self, name: str) -> PlyElement | None:
        for element in self.elements:
            if element.name == name:
                return element
        return None


def read_ply_header(path: str | Path) -> PlyHeader:
    """Parse the header of a PLY file; errors name the file and the faulty line."""
    path = Path(path)
    with open(path, "rb") as stream:
        head = stream.read(1 << 16)
    if not head.startswith(b"ply"):
        raise InputFileError(path, "not a PLY file (it does not start with 'ply')")
    end = head.find(b"end_header")
    if end < 0:
        raise InputFileError(path, "PLY header has no 'end_header' line (truncated or corrupt)")
    newline = head.find(b"\n", end)
    if newline < 0:
        raise InputFileError(path, "PLY header is truncated after 'end_header'")
    lines = head[:end].decode("ascii", errors="replace").splitlines()
    encoding = None
    elements: list[PlyElement] = []
    for number, raw in enumerate(lines[1:], start=2):
        words = raw.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        keyword = words[0]
        if keyword == "format":
            if len(words) < 2 or words[1] not in _ENCODINGS:
                raise InputFileError(path, f"unknown PLY format on header line {number}: {raw!r}")
            encoding = words[1]
        elif keyword == "element":
            if len(words) != 3 or not words[2].isdigit():
                raise InputFileError(path, f"malformed element line {number}: {raw!r}")
            elements.append(PlyElement(words[1], int(words[2])))
        elif keyword == "property":
            if not elements:
                raise InputFileError(path, f"property before any element on line {number}")
            if len(words) >= 2 and words[1] == "list":
                elements[-1].has_lists = True
                elements[-1].properties.append((words[-1], "list"))
            elif len(words) == 3 and words[1] in _SCALAR_TYPES:
                if any(name == words[2] for name, _ in elements[-1].properties):
                    raise InputFileError(
                        path,
                        f"property '{words[2]}' of element '{elements[-1].name}' repeats on "
                        f"header line {number}",
                    )
                elements[-1].properties.append((words[2], _SCALAR_TYPES[words[1]]))
            else:
                raise InputFileError(path, f"unsupported property on header line {number}: {raw!r}")
        else:
            raise InputFileError(path, f"unexpected PLY header line {number}: {raw!r}")
    if encoding is None:
        raise InputFileError(path, "PLY header has no 'format' line")
    return PlyHeader(encoding, elements, newline + 1)


def read_ply_vertices(path: str | Path) -> dict[str, np.ndarray]:
    """Read the vertex element of a PLY file.

    Returns
    -------
    dict of str to (n,) array
        One array per vertex property, in the file's types.

    Raises
    ------
    InputFileError
        Missing vertex element, list-typed vertex properties, fewer data than
        the header declares (truncated file, or a header that over-counts) or
        more data than declared (a header that under-counts).
    """
    path = Path(path)
    header = read_ply_header(path)
    vertex = header.element("vertex")
    if vertex is None:
        raise InputFileError(path, "PLY file has no 'vertex' element")
    if vertex.has_lists:
        raise InputFileError(path, "PLY vertex element has list properties; expected scalars")
    if header.elements[0].name != "vertex":
        raise InputFileError(path, "PLY 'vertex' element must come first")
    dtype = np.dtype([(name, kind) for name, kind in vertex.properties])
    data = Path(path).read_bytes()[header.data_offset :]
    if header.encoding == "ascii":
        return _parse_ascii_vertices(path, data, vertex, dtype, trailing=len(header.elements) > 1)
    dtype = dtype.newbyteorder(_ENCODINGS[header.encoding])
    needed = vertex.count * dtype.itemsize
    if len(data) < needed:
        available = len(data) // dtype.itemsize
        raise InputFileError(
            path,
            f"truncated PLY: header declares {vertex.count} vertices of {dtype.itemsize} bytes, "
            f"but the file holds only {available} complete vertices",
        )
    if len(header.elements) == 1 and len(data) > needed:
        raise InputFileError(
            path,
            f"PLY header declares {vertex.count} vertices but the file holds "
            f"{len(data) - needed} more bytes of data than that",
        )
    records = np.frombuffer(data, dtype=dtype, count=vertex.count)
    return {
        name: records[name].astype(records[name].dtype.newbyteorder("=")) for name in dtype.names
    }


def _parse_ascii_vertices(path, data, vertex, dtype, trailing):
    lines = [line for line in data.decode("ascii", errors="replace").splitlines() if line.strip()]
    if len(lines) < vertex.count:
        raise InputFileError(
            path,
            f"truncated PLY: header declares {vertex.count} vertices, found {len(lines)} lines",
        )
    if not trailing and len(lines) > vertex.count:
        raise InputFileError(
            path, f"PLY header declares {vertex.count} vertices, found {len(lines)} data lines"
        )
    columns = len(dtype.names)
    rows = []
    for number, line in enumerate(lines[: vertex.count], start=1):
        words = line.split()
        if len(words) != columns:
            raise InputFileError(
                path, f"vertex {number}: expected {columns} values, found {len(words)}"
            )
        rows.append(words)
    try:
        table = np.array(rows, dtype=np.float64).reshape(vertex.count, columns)
    except ValueError as error:
        raise InputFileError(path, f"non-numeric vertex data ({error})") from None
    columns_out = {}
    for index, name in enumerate(dtype.names):
        values, kind = table[:, index], dtype[name]
        if kind.kind in "iu":
            limits = np.iinfo(kind)
            bad = ~np.isfinite(values) | (values < limits.min) | (values > limits.max)
            if bad.any():
                raise InputFileError(
                    path,
                    f"property '{name}' is {kind.name} but vertex {int(np.argmax(bad)) + 1} "
                    f"holds {values[bad][0]!r}, which that type cannot hold",
                )
        columns_out[name] = values.astype(kind)
    return columns_out


def ply_bytes(properties: dict[str, np.ndarray], comments: tuple[str, ...] = ()) -> bytes:
    """Encode vertex properties as a binary little-endian PLY point cloud.

    Parameters
    ----------
    properties : dict of str to (n,) array
        Written in the given order; dtypes must be PLY scalar types.
    comments : tuple of str
        Header comments (keep them free of timestamps and absolute paths).
    """
    names = list(properties)
    arrays = [np.asarray(properties[name]) for name in names]
    counts = {array.shape for array in arrays}
    if len(counts) != 1 or len(next(iter(counts))) != 1:
        raise ValueError(f"properties: expected equal-length 1-D arrays, received shapes {counts}")
    reverse = {
        value: key
        for key, value in _SCALAR_TYPES.items()
        if key in ("char", "uchar", "short", "ushort", "int", "uint", "float", "double")
    }
    header = ["ply", "format binary_little_endian 1.0"]
    header += [f"comment {comment}" for comment in comments]
    header.append(f"element vertex {arrays[0].shape[0]}")
    dtype_fields = []
    for name, array in zip(names, arrays, strict=True):
        code = array.dtype.newbyteorder("<").str[1:]
        if code not in reverse:
            raise ValueError(f"property '{name}': dtype {array.dtype} has no PLY type")
        header.append(f"property {reverse[code]} {name}")
        dtype_fields.append((name, "<" + code))
    header.append("end_header")
    records = np.empty(arrays[0].shape[0], dtype=np.dtype(dtype_fields))
    for name, array in zip(names, arrays, strict=True):
        records[name] = array
    return ("\n".join(header) + "\n").encode("ascii") + records.tobytes()


def write_ply(
    path: str | Path, properties: dict[str, np.ndarray], comments: tuple[str, ...] = ()
) -> None:
    """Write a binary PLY point cloud atomically (see :func:`ply_bytes`)."""
    write_bytes(path, ply_bytes(properties, comments))
