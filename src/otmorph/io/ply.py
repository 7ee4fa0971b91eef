"""PLY files: a strict reader of every element (point clouds and polygon meshes) and a
deterministic point-cloud writer.

Written here rather than taken from open3d or trimesh because the scan loader
needs arbitrary per-vertex properties (``label``, colours), polygon lists of any
length with extra per-face properties (Blender writes quads beside triangles,
MeshLab/VCG a ``flags`` byte after the index list) *and* precise errors for
truncated files and headers whose counts lie: open3d drops custom properties,
trimesh refuses variable-length face lists, and both report truncation
obscurely.
"""

from __future__ import annotations

import struct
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
_FACE_INDEX_NAMES = ("vertex_indices", "vertex_index")
# an element's name in messages: "3 vertices", "2 faces"
_PLURALS = {"vertex": "vertices"}


@dataclass
class PlyElement:
    """One element of a PLY header (name, count, properties).

    ``properties`` holds (name, numpy type) pairs, the type ``"list"`` for a
    list property, whose count and item types are in ``list_types``.
    """

    name: str
    count: int
    properties: list[tuple[str, str]] = field(default_factory=list)
    has_lists: bool = False
    list_types: dict[str, tuple[str, str]] = field(default_factory=dict)

    def plural(self, count: int | None = None) -> str:
        """``"<count> <name>s"`` (``vertices`` for vertex)."""
        count = self.count if count is None else count
        return f"{count} {_PLURALS.get(self.name, self.name + 's')}"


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


@dataclass(frozen=True)
class PlyList:
    """A list property of every record of an element, as flat values and offsets.

    Attributes
    ----------
    offsets : (count + 1,) int64
        Record r's items are ``values[offsets[r]:offsets[r + 1]]``.
    values : (offsets[-1],) array
        In the file's item type.
    """

    offsets: np.ndarray
    values: np.ndarray

    @property
    def lengths(self) -> np.ndarray:
        """(count,) int64 items per record."""
        return np.diff(self.offsets)


@dataclass(frozen=True)
class PlyMesh:
    """The vertices and polygons of a PLY mesh.

    Attributes
    ----------
    vertices : dict of str to (n,) array
        Every vertex property, in the file's types.
    faces : PlyList
        Each face's vertex indices (int64), any number per face.
    """

    vertices: dict[str, np.ndarray]
    faces: PlyList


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
            _add_property(path, elements, words, number, raw)
        else:
            raise InputFileError(path, f"unexpected PLY header line {number}: {raw!r}")
    if encoding is None:
        raise InputFileError(path, "PLY header has no 'format' line")
    return PlyHeader(encoding, elements, newline + 1)


def _add_property(path, elements, words, number, raw) -> None:
    if not elements:
        raise InputFileError(path, f"property before any element on line {number}")
    element = elements[-1]
    is_list = len(words) == 5 and words[1] == "list"
    if is_list and words[2] in _SCALAR_TYPES and words[3] in _SCALAR_TYPES:
        name, kind = words[4], "list"
        count_type, item_type = _SCALAR_TYPES[words[2]], _SCALAR_TYPES[words[3]]
        if count_type[0] == "f":
            raise InputFileError(
                path, f"list count type must be an integer type on header line {number}: {raw!r}"
            )
    elif len(words) == 3 and words[1] in _SCALAR_TYPES:
        name, kind = words[2], _SCALAR_TYPES[words[1]]
    else:
        raise InputFileError(path, f"unsupported property on header line {number}: {raw!r}")
    if any(existing == name for existing, _ in element.properties):
        raise InputFileError(
            path,
            f"property '{name}' of element '{element.name}' repeats on header line {number}",
        )
    element.properties.append((name, kind))
    if kind == "list":
        element.has_lists = True
        element.list_types[name] = (count_type, item_type)


def read_ply(path: str | Path) -> tuple[PlyHeader, dict[str, dict[str, np.ndarray | PlyList]]]:
    """Read every element of a PLY file, binary or ASCII.

    Returns
    -------
    header : PlyHeader
    elements : dict of str to dict of str to (count,) array or PlyList
        Per element, per property, the values in the file's types.

    Raises
    ------
    InputFileError
        Fewer data than the header declares (a truncated file, or a header
        that over-counts), more data than declared (a header that
        under-counts), or values that do not fit their declared type.
    """
    path = Path(path)
    header = read_ply_header(path)
    data = path.read_bytes()[header.data_offset :]
    if header.encoding == "ascii":
        return header, _read_ascii(path, data, header.elements)
    order = _ENCODINGS[header.encoding]
    elements, position = {}, 0
    for element in header.elements:
        elements[element.name], position = _read_binary_element(
            path, data, position, element, order
        )
    if position < len(data):
        last = header.elements[-1] if header.elements else None
        declared = last.plural() if last is not None else "no elements"
        raise InputFileError(
            path,
            f"PLY header declares {declared} but the file holds "
            f"{len(data) - position} more bytes of data than that",
        )
    return header, elements


def read_ply_vertices(path: str | Path) -> dict[str, np.ndarray]:
    """Read the vertex element of a PLY file.

    Returns
    -------
    dict of str to (n,) array
        One array per vertex property, in the file's types.

    Raises
    ------
    InputFileError
        Missing vertex element, list-typed vertex properties, or the errors of
        :func:`read_ply`.
    """
    path = Path(path)
    _check_vertex_element(path, read_ply_header(path))
    _, elements = read_ply(path)
    return elements["vertex"]


def _check_vertex_element(path: Path, header: PlyHeader) -> None:
    vertex = header.element("vertex")
    if vertex is None:
        raise InputFileError(path, "PLY file has no 'vertex' element")
    if vertex.has_lists:
        raise InputFileError(path, "PLY vertex element has list properties; expected scalars")
    if header.elements[0].name != "vertex":
        raise InputFileError(path, "PLY 'vertex' element must come first")


def read_ply_mesh(path: str | Path) -> PlyMesh:
    """Read the vertices and polygons of a PLY mesh (any polygon lengths, any extra properties).

    Raises
    ------
    InputFileError
        No face element or no index list in it, a face index outside the
        vertices, or the errors of :func:`read_ply_vertices`.
    """
    path = Path(path)
    _check_vertex_element(path, read_ply_header(path))
    header, elements = read_ply(path)
    vertices = elements["vertex"]
    face = header.element("face")
    if face is None:
        raise InputFileError(path, "PLY file has no 'face' element; it is not a mesh")
    name = next((n for n in _FACE_INDEX_NAMES if n in face.list_types), None)
    if name is None:
        raise InputFileError(
            path,
            f"PLY face element has no index list ({' or '.join(_FACE_INDEX_NAMES)}); "
            f"found properties {[n for n, _ in face.properties]}",
        )
    indices = elements["face"][name]
    if indices.values.dtype.kind == "f":
        values = indices.values
        if not np.all(np.isfinite(values)) or np.any(values != np.round(values)):
            raise InputFileError(path, f"face property '{name}' holds non-integer indices")
    values = indices.values.astype(np.int64)
    count = len(next(iter(vertices.values()))) if vertices else 0
    bad = (values < 0) | (values >= count)
    if bad.any():
        item = int(np.argmax(bad))
        which = int(np.searchsorted(indices.offsets, item, side="right")) - 1
        raise InputFileError(
            path,
            f"face {which} refers to vertex {int(values[item])}; expected indices 0 to "
            f"{count - 1} (the file declares {count} vertices)",
        )
    return PlyMesh(vertices, PlyList(indices.offsets, values))


def _read_binary_element(path, data, position, element, order):
    """One element's records from ``data[position:]``; returns (columns, next position)."""
    if not element.has_lists:
        dtype = np.dtype([(name, order + kind) for name, kind in element.properties])
        needed = element.count * dtype.itemsize
        if len(data) - position < needed:
            available = (len(data) - position) // max(dtype.itemsize, 1)
            raise InputFileError(
                path,
                f"truncated PLY: header declares {element.plural()} of {dtype.itemsize} "
                f"bytes, but the file holds only {available} complete ones",
            )
        records = np.frombuffer(data, dtype=dtype, count=element.count, offset=position)
        columns = {name: _native(records[name]) for name in dtype.names}
        return columns, position + needed
    return _read_binary_lists(path, data, position, element, order)


def _read_binary_lists(path, data, position, element, order):
    """Records with list properties: one pass reads the counts, then numpy gathers the values.

    The pass over the counts is inherently sequential (each record's length
    is in the record); it reads only the counts, so a million faces take about
    a second.
    """
    sizes = []  # per property: (fixed size, count struct or None, item size)
    for name, kind in element.properties:
        if kind == "list":
            count_type, item_type = element.list_types[name]
            sizes.append(
                (
                    np.dtype(count_type).itemsize,
                    struct.Struct(order + np.dtype(count_type).char),
                    np.dtype(item_type).itemsize,
                )
            )
        else:
            sizes.append((np.dtype(kind).itemsize, None, 0))
    smallest = sum(size for size, _, _ in sizes)
    if len(data) - position < element.count * smallest:
        raise InputFileError(
            path,
            f"truncated PLY: header declares {element.plural()}, each at least {smallest} "
            f"bytes, but only {len(data) - position} bytes remain",
        )
    starts = np.empty((element.count, len(sizes)), dtype=np.int64)
    counts = np.zeros((element.count, len(sizes)), dtype=np.int64)
    end = len(data)
    for record in range(element.count):
        for column, (size, count_struct, item_size) in enumerate(sizes):
            if count_struct is None:
                starts[record, column] = position
                position += size
                continue
            if position + size > end:
                raise _truncated_within(path, element, record)
            count = count_struct.unpack_from(data, position)[0]
            if count < 0:
                raise InputFileError(
                    path,
                    f"{element.name} {record}: list '{element.properties[column][0]}' "
                    f"declares {count} items",
                )
            position += size
            starts[record, column] = position
            counts[record, column] = count
            position += count * item_size
        if position > end:
            raise _truncated_within(path, element, record)
    buffer = np.frombuffer(data, dtype=np.uint8)
    columns = {}
    for column, (name, kind) in enumerate(element.properties):
        if kind == "list":
            item = np.dtype(order + element.list_types[name][1])
            offsets = np.concatenate([[0], np.cumsum(counts[:, column])])
            record_of_item = np.repeat(np.arange(element.count), counts[:, column])
            within = np.arange(offsets[-1]) - offsets[record_of_item]
            item_starts = starts[record_of_item, column] + within * item.itemsize
            values = _gather(buffer, item_starts, item)
            columns[name] = PlyList(offsets, values)
        else:
            columns[name] = _gather(buffer, starts[:, column], np.dtype(order + kind))
    return columns, position


def _truncated_within(path, element, record) -> InputFileError:
    return InputFileError(
        path,
        f"truncated PLY: header declares {element.plural()}, but the file ends within "
        f"{element.name} {record}",
    )


def _gather(buffer: np.ndarray, starts: np.ndarray, dtype: np.dtype) -> np.ndarray:
    """Values of ``dtype`` at the byte offsets ``starts`` of ``buffer``, native byte order."""
    raw = buffer[starts[:, None] + np.arange(dtype.itemsize)]
    return _native(np.ascontiguousarray(raw).view(dtype).reshape(len(starts)))


def _native(values: np.ndarray) -> np.ndarray:
    return values.astype(values.dtype.newbyteorder("="))


def _read_ascii(path, data, elements):
    """Every element of an ASCII PLY: one record per non-blank line."""
    lines = [line for line in data.decode("ascii", errors="replace").splitlines() if line.strip()]
    columns, first = {}, 0
    for element in elements:
        available = len(lines) - first
        if available < element.count:
            raise InputFileError(
                path,
                f"truncated PLY: header declares {element.plural()}, found {available} lines",
            )
        records = lines[first : first + element.count]
        if element.has_lists:
            columns[element.name] = _ascii_lists(path, element, records)
        else:
            columns[element.name] = _ascii_scalars(path, element, records)
        first += element.count
    if first < len(lines):
        last = elements[-1] if elements else None
        declared = last.plural() if last is not None else "no elements"
        raise InputFileError(
            path, f"PLY header declares {declared}, found {len(lines) - first} more data lines"
        )
    return columns


def _ascii_scalars(path, element, records):
    width = len(element.properties)
    rows = []
    for number, line in enumerate(records, start=1):
        words = line.split()
        if len(words) != width:
            raise InputFileError(
                path, f"{element.name} {number}: expected {width} values, found {len(words)}"
            )
        rows.append(words)
    try:
        table = np.array(rows, dtype=np.float64).reshape(element.count, width)
    except ValueError as error:
        raise InputFileError(path, f"non-numeric {element.name} data ({error})") from None
    return {
        name: _typed(path, element, name, table[:, index], np.dtype(kind))
        for index, (name, kind) in enumerate(element.properties)
    }


def _ascii_lists(path, element, records):
    values = {name: [] for name, _ in element.properties}
    lengths = {name: [] for name, kind in element.properties if kind == "list"}
    for number, line in enumerate(records):
        try:
            words = [float(word) for word in line.split()]
        except ValueError as error:
            raise InputFileError(
                path, f"non-numeric {element.name} data in {element.name} {number} ({error})"
            ) from None
        position = 0
        for name, kind in element.properties:
            if position >= len(words):
                raise InputFileError(
                    path, f"{element.name} {number}: the line ends before property '{name}'"
                )
            if kind != "list":
                values[name].append(words[position])
                position += 1
                continue
            count = words[position]
            if not (count >= 0 and count == int(count)):
                raise InputFileError(
                    path, f"{element.name} {number}: list '{name}' declares {count:g} items"
                )
            count = int(count)
            items = words[position + 1 : position + 1 + count]
            if len(items) != count:
                raise InputFileError(
                    path,
                    f"{element.name} {number}: list '{name}' declares {count} items, "
                    f"found {len(items)}",
                )
            values[name].extend(items)
            lengths[name].append(count)
            position += 1 + count
        if position != len(words):
            raise InputFileError(
                path,
                f"{element.name} {number}: expected {position} values, found {len(words)}",
            )
    columns = {}
    for name, kind in element.properties:
        if kind == "list":
            item = np.dtype(element.list_types[name][1])
            offsets = np.concatenate([[0], np.cumsum(lengths[name], dtype=np.int64)])
            array = np.asarray(values[name], dtype=np.float64)
            columns[name] = PlyList(offsets, _typed(path, element, name, array, item))
        else:
            array = np.asarray(values[name], dtype=np.float64)
            columns[name] = _typed(path, element, name, array, np.dtype(kind))
    return columns


def _typed(path, element, name, values, kind):
    """ASCII values (float64) as ``kind``, refusing what that type cannot hold."""
    if kind.kind in "iu":
        limits = np.iinfo(kind)
        bad = ~np.isfinite(values) | (values < limits.min) | (values > limits.max)
        if bad.any():
            raise InputFileError(
                path,
                f"property '{name}' is {kind.name} but {element.name} "
                f"{int(np.argmax(bad)) + 1} holds {values[bad][0]!r}, which that type cannot "
                "hold",
            )
    return values.astype(kind)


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
