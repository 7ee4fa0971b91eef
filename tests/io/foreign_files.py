"""Scan files written as other tools write them: PLY meshes with any polygons and extra
properties (Blender, MeshLab/VCG), LAS and LAZ (laspy). Shared by the loader tests and
the bad-input catalogue."""

from __future__ import annotations

import numpy as np

_TYPES = {"f4": "float", "f8": "double", "u1": "uchar", "i4": "int", "u4": "uint", "i1": "char"}


def write_ply_mesh(
    path,
    vertex_properties: dict[str, np.ndarray],
    faces: list[list[int]],
    face_properties: dict[str, np.ndarray] | None = None,
    encoding: str = "binary_little_endian",
    index_types: tuple[str, str] = ("u1", "i4"),
    face_list_first: bool = True,
) -> None:
    """A PLY mesh with any vertex and face properties, written record by record."""
    face_properties = face_properties or {}
    count_type, index_type = index_types
    lines = ["ply", f"format {encoding} 1.0", "comment written by the otmorph tests"]
    lines.append(f"element vertex {len(next(iter(vertex_properties.values())))}")
    lines += [
        f"property {_TYPES[np.asarray(v).dtype.str[1:]]} {name}"
        for name, v in vertex_properties.items()
    ]
    lines.append(f"element face {len(faces)}")
    index_line = f"property list {_TYPES[count_type]} {_TYPES[index_type]} vertex_indices"
    extra = [
        f"property {_TYPES[np.asarray(v).dtype.str[1:]]} {name}"
        for name, v in face_properties.items()
    ]
    lines += [index_line, *extra] if face_list_first else [*extra, index_line]
    lines.append("end_header")
    header = ("\n".join(lines) + "\n").encode("ascii")
    columns = list(vertex_properties.values())
    if encoding == "ascii":
        body = []
        for row in range(len(columns[0])):
            body.append(" ".join(f"{column[row]}" for column in columns))
        for index, face in enumerate(faces):
            face_words = [str(len(face)), *map(str, face)]
            extra_words = [f"{values[index]}" for values in face_properties.values()]
            words = face_words + extra_words if face_list_first else extra_words + face_words
            body.append(" ".join(words))
        path.write_bytes(header + ("\n".join(body) + "\n").encode("ascii"))
        return
    order = "<" if encoding == "binary_little_endian" else ">"
    chunks = []
    for row in range(len(columns[0])):
        for column in columns:
            chunks.append(np.asarray(column[row], dtype=order + column.dtype.str[1:]).tobytes())
    for index, face in enumerate(faces):
        face_bytes = (
            np.asarray(len(face), dtype=order + count_type).tobytes()
            + np.asarray(face, dtype=order + index_type).tobytes()
        )
        extra_bytes = b"".join(
            np.asarray(values[index], dtype=order + values.dtype.str[1:]).tobytes()
            for values in face_properties.values()
        )
        chunks.append(face_bytes + extra_bytes if face_list_first else extra_bytes + face_bytes)
    path.write_bytes(header + b"".join(chunks))


def write_las(path, points, *, colors=None, labels=None, classification=None, version="1.4"):
    import laspy

    header = laspy.LasHeader(point_format=3 if colors is not None else 1, version=version)
    header.offsets = np.floor(points.min(axis=0)) if len(points) else np.zeros(3)
    header.scales = np.array([1e-4, 1e-4, 1e-4])
    if labels is not None:
        header.add_extra_dim(laspy.ExtraBytesParams(name="segment", type=np.uint16))
    las = laspy.LasData(header)
    las.x, las.y, las.z = points[:, 0], points[:, 1], points[:, 2]
    if colors is not None:
        las.red, las.green, las.blue = colors.T
    if labels is not None:
        las.segment = labels
    if classification is not None:
        las.classification = classification
    las.write(path)
