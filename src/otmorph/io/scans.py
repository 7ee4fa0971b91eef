"""Scan loaders: one table of formats, one validated :class:`Scan` out.

Supported inputs (by file suffix):

========================  ===================================================
``.ply``                  point cloud (``x y z``, optional ``red green blue``
                          and ``label``); a PLY with faces is a mesh: any
                          polygons (triangles, quads, concave n-gons), any
                          extra vertex and face properties, binary or ASCII,
                          read by :mod:`otmorph.io.ply`
``.las``, ``.laz``        LiDAR through laspy (LAZ decompressed by lazrs):
                          scaled x y z in float64, ``red green blue``, labels
                          from an extra dimension named like a label, else
                          ``classification``
``.e57``                  every scan of the file through pye57, each moved by
                          its pose, cartesian x y z and colours
``.pcd``                  point cloud through open3d (no labels)
``.xyz .txt .csv .asc``   text, comma, semicolon, tab or space separated,
                          ``#`` comments, an optional header row; 3 columns
                          ``x y z``, 4 ``x y z label``, 6 ``x y z r g b`` or 7
                          ``x y z r g b label`` (the label column is read only
                          with ``labels: column``: ``x y z intensity`` is fine
                          without); a header row of names (``x y z intensity``,
                          CloudCompare's ``//X,Y,Z,R,G,B``) says what the
                          columns hold, ``columns`` overrides it
``.pts``                  Leica PTS: point-count lines, then ``x y z``
                          ``[intensity] [r g b]``
``.npy``                  (n, 3) or (n, 4) array, the 4th column a label;
                          ``columns`` names them otherwise
``.npz``                  ``points`` (n, 3), optional ``labels`` (n,),
                          ``colors`` (n, 3)
``.obj .stl .off .glb``   meshes through trimesh
``.gltf``
========================  ===================================================

Meshes of every format are sampled uniformly by area with a fixed seed (per
part: the seed plus the part's index), vertex colours interpolated where the
mesh has them.

========================  ===================================================
a directory               one file per labelled part (``labels: parts``);
                          the label is the part's index in sorted file-name
                          order, its name the file's stem
========================  ===================================================
"""

from __future__ import annotations

import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from otmorph.errors import InputFileError
from otmorph.io.ply import read_ply_header, read_ply_mesh, read_ply_vertices
from otmorph.meshes.surface_sampling import sample_surface, surface_area
from otmorph.meshes.triangulate import triangulate_polygons

LABEL_MODES = ("none", "column", "parts")
# The fewest points a rigid alignment, and a segment's orientation, are defined by.
MIN_DISTINCT_POINTS = 3
MESH_SUFFIXES = (".obj", ".stl", ".off", ".glb", ".gltf")
POINT_SUFFIXES = (
    ".ply", ".las", ".laz", ".e57", ".pcd", ".xyz", ".txt", ".csv", ".asc", ".pts", ".npy", ".npz"
)  # fmt: skip
_PLY_LABEL_NAMES = ("label", "labels", "scalar_label", "segment", "class")
# What a column of a text or .npy table may hold (``columns:``): ignore and intensity are read
# past, the colours come as a set of three.
COLUMN_NAMES = ("x", "y", "z", "red", "green", "blue", "label", "intensity", "ignore")


@dataclass(frozen=True)
class Scan:
    """One validated scan.

    Attributes
    ----------
    points : (n, 3) float64
        Coordinates in the file's units, all finite, at least
        :data:`MIN_DISTINCT_POINTS` of them distinct.
    labels : (n,) int64 or None
        Part label per point, or None when the scan is unlabelled.
    colors : (n, 3) float32 or None
        RGB in [0, 1] when the file has colours.
    label_names : tuple of str or None
        Names of the labels (index = label) where the input names them.
    """

    points: np.ndarray
    labels: np.ndarray | None = None
    colors: np.ndarray | None = None
    label_names: tuple[str, ...] | None = None


@dataclass(frozen=True)
class _Raw:
    points: np.ndarray
    labels: np.ndarray | None = None  # as stored; checked by load_scan when used
    colors: np.ndarray | None = None
    table: np.ndarray | None = None  # a text or .npy table, read by _table_columns
    header: list[str] | None = None  # the columns a text table's header row names


def load_scan(
    path: str | Path,
    labels: str = "none",
    mesh_samples: int = 20000,
    seed: int = 0,
    columns: list[str] | None = None,
) -> Scan:
    """Load and validate one scan.

    Parameters
    ----------
    path : str or Path
        A file of a supported format, or a directory of part files.
    labels : {"none", "column", "parts"}
        ``none`` ignores labels in the file; ``column`` requires a label
        column; ``parts`` requires a directory of part files.
    mesh_samples : int
        Points sampled on the surface of a mesh input (per part for parts).
    seed : int
        Seed of the surface sampling of meshes.
    columns : list of str, optional
        What each column of a text or ``.npy`` table holds, from
        :data:`COLUMN_NAMES` (``["x", "y", "z", "intensity"]``); None infers it
        from the column count. Other formats name their fields themselves.

    Raises
    ------
    InputFileError
        Naming the file, what was expected and what was found.
    """
    if columns is not None:
        problem = column_problem(columns)
        if problem:
            raise ValueError(f"columns: {problem}")
    if labels not in LABEL_MODES:
        raise ValueError(f"labels: expected one of {LABEL_MODES}, received {labels!r}")
    if mesh_samples < 1:
        raise ValueError(f"mesh_samples: expected a positive count, received {mesh_samples}")
    path = Path(path)
    if not path.exists():
        raise InputFileError(path, "scan does not exist")
    if labels == "parts":
        return _load_parts(path, mesh_samples, seed, columns)
    if path.is_dir():
        raise InputFileError(
            path, "is a directory; a directory of part files needs 'labels: parts'"
        )
    raw = _load_file(path, mesh_samples, seed, columns)
    if labels == "column" and raw.labels is None:
        raise InputFileError(
            path, "'labels: column' was asked for, but the file has no label column"
        )
    scan = Scan(
        points=raw.points,
        # a label column is checked only when it is used: "x y z intensity" is fine unlabelled
        labels=_integral_labels(path, raw.labels) if labels == "column" else None,
        colors=raw.colors,
    )
    _validate(path, scan)
    return scan


def column_problem(columns: list[str]) -> str:
    """What is wrong with a ``columns`` list, or ``""`` when nothing is."""
    unknown = [name for name in columns if name not in COLUMN_NAMES]
    if unknown:
        return f"unknown column names {unknown}; expected names from {list(COLUMN_NAMES)}"
    for name in ("x", "y", "z", "label", "red", "green", "blue"):
        if columns.count(name) > 1:
            return f"'{name}' is named {columns.count(name)} times in {columns}; once at most"
    missing = [name for name in ("x", "y", "z") if name not in columns]
    if missing:
        return f"{columns} lacks {missing}; x, y and z are needed"
    colours = [name for name in ("red", "green", "blue") if name in columns]
    if colours and len(colours) != 3:
        return f"{columns} names {colours} only; colours need red, green and blue"
    return ""


def _load_parts(
    directory: Path, mesh_samples: int, seed: int, columns: list[str] | None = None
) -> Scan:
    if not directory.is_dir():
        raise InputFileError(directory, "'labels: parts' needs a directory of part files")
    files = sorted(
        entry
        for entry in directory.iterdir()
        if entry.is_file() and entry.suffix.lower() in POINT_SUFFIXES + MESH_SUFFIXES
    )
    if not files:
        raise InputFileError(
            directory,
            f"no part files found; expected files ending in "
            f"{', '.join(POINT_SUFFIXES + MESH_SUFFIXES)}",
        )
    points, labels, colors = [], [], []
    for index, file in enumerate(files):
        part = _load_file(file, mesh_samples, seed + index, columns)
        _validate(file, Scan(part.points, colors=part.colors))
        points.append(part.points)
        labels.append(np.full(len(part.points), index, dtype=np.int64))
        colors.append(part.colors)
    has_colors = all(color is not None for color in colors)
    scan = Scan(
        points=np.concatenate(points),
        labels=np.concatenate(labels),
        colors=np.concatenate(colors) if has_colors else None,
        label_names=tuple(file.stem for file in files),
    )
    return scan


def _load_file(path: Path, mesh_samples: int, seed: int, columns: list[str] | None = None) -> _Raw:
    suffix = path.suffix.lower()
    if suffix in MESH_SUFFIXES:
        return _load_mesh(path, mesh_samples, seed)
    loader = _LOADERS.get(suffix)
    if loader is None:
        raise InputFileError(
            path,
            f"unsupported scan format '{suffix}'; expected one of "
            f"{', '.join(POINT_SUFFIXES + MESH_SUFFIXES)} or a directory of parts",
        )
    if path.stat().st_size == 0:
        raise InputFileError(path, "scan file is empty (0 bytes)")
    raw = loader(path, mesh_samples, seed)
    if raw.table is None:
        return raw
    # the config's names first, then the file's own header row, then the column count
    return _table_columns(path, raw.table, columns if columns is not None else raw.header)


def _load_ply(path: Path, mesh_samples: int, seed: int) -> _Raw:
    header = read_ply_header(path)
    faces = header.element("face")
    if faces is not None and faces.count > 0:
        return _load_ply_mesh(path, mesh_samples, seed)
    vertices = read_ply_vertices(path)
    points = _ply_coordinates(path, vertices)
    label_key = next((name for name in _PLY_LABEL_NAMES if name in vertices), None)
    labels = None
    if label_key is not None:
        labels = vertices[label_key]
    colors = _ply_colors(vertices)
    return _Raw(points, labels, None if colors is None else colors.astype(np.float32))


def _load_pcd(path: Path, mesh_samples: int, seed: int) -> _Raw:
    import open3d as o3d

    cloud = o3d.io.read_point_cloud(str(path), format="pcd")
    points = np.asarray(cloud.points, dtype=np.float64)
    if len(points) == 0:
        raise InputFileError(path, "PCD file holds no points (empty or unreadable)")
    colors = np.asarray(cloud.colors, dtype=np.float32) if cloud.has_colors() else None
    return _Raw(points, None, colors)


def _load_text(path: Path, mesh_samples: int, seed: int) -> _Raw:
    return _read_table(path, _text_rows(path))


def _load_pts(path: Path, mesh_samples: int, seed: int) -> _Raw:
    """Leica PTS: each block of points after a line holding its count; x y z [intensity] [r g b]."""
    rows = [row for row in _text_rows(path) if len(row.split()) != 1]  # the count lines
    if not rows:
        raise InputFileError(path, "PTS file holds no points (only point counts)")
    raw = _read_table(path, rows)
    layouts = {
        3: ["x", "y", "z"],
        4: ["x", "y", "z", "intensity"],
        6: ["x", "y", "z", "red", "green", "blue"],
        7: ["x", "y", "z", "intensity", "red", "green", "blue"],
    }
    count = raw.table.shape[1]
    if count not in layouts:
        raise InputFileError(
            path,
            f"expected 3, 4, 6 or 7 PTS columns (x y z [intensity] [r g b]), found {count}; "
            "name them with the sequence's 'columns:'",
        )
    return _Raw(raw.points, table=raw.table, header=layouts[count])


def _text_rows(path: Path) -> list[str]:
    text = path.read_text(encoding="utf-8", errors="replace")
    rows = [line.split("#", 1)[0].strip() for line in text.splitlines()]
    rows = [row for row in rows if row]
    if not rows:
        raise InputFileError(path, "scan file holds no points (only blank or comment lines)")
    return rows


def _read_table(path: Path, rows: list[str]) -> _Raw:
    """A table of numbers from text rows: comma, semicolon, tab or space separated."""
    delimiter = next((mark for mark in (",", ";", "\t") if mark in rows[0]), None)
    header = None
    if rows and not any(_is_number(word) for word in rows[0].split(delimiter)):
        header = header_columns(rows[0].split(delimiter))  # x y z …, CloudCompare's //X,Y,Z
        rows = rows[1:]
        if not rows:
            raise InputFileError(path, "scan file holds a header row and no points")
    widths = {len(row.split(delimiter)) for row in rows[:1000]}
    if len(widths) != 1:
        raise InputFileError(
            path, f"rows have differing column counts {sorted(widths)}; expected one of 3, 4, 6, 7"
        )
    try:
        table = np.loadtxt(rows, delimiter=delimiter, dtype=np.float64, ndmin=2)
    except ValueError as error:
        raise InputFileError(
            path,
            f"cannot read numeric columns ({error}); only the first line may be a header "
            "row of names",
        ) from None
    if header is not None and len(header) != table.shape[1]:
        header = None  # names that do not fit the columns say nothing
    return _Raw(table[:, :0], table=table, header=header)


# What a header row's names mean (lower case, without a leading // or #); other names are
# read past as ignore.
_HEADER_NAMES = {
    **{name: name for name in COLUMN_NAMES},
    "r": "red", "g": "green", "b": "blue",
    "labels": "label", "class": "label", "classification": "label", "segment": "label",
    "scalar_label": "label", "i": "intensity", "scalar_intensity": "intensity",
    "reflectance": "intensity",
}  # fmt: skip


def header_columns(names: list[str]) -> list[str] | None:
    """The ``columns`` a header row of names spells, or None when it does not name x, y and z.

    ``["//X", "Y", "Z", "R", "G", "B", "Nx"]`` → ``[x, y, z, red, green, blue, ignore]``.
    """
    columns = []
    for name in names:
        key = name.strip().lstrip("/#").strip().lower()
        columns.append(_HEADER_NAMES.get(key, "ignore"))
    return None if column_problem(columns) else columns


def _load_npy(path: Path, mesh_samples: int, seed: int) -> _Raw:
    try:
        array = np.load(path, allow_pickle=False)
    except (ValueError, OSError, zipfile.BadZipFile) as error:
        raise InputFileError(path, f"not a readable .npy array ({error})") from None
    if not isinstance(array, np.ndarray):  # numpy opens anything starting "PK" as an .npz
        array.close()
        raise InputFileError(path, "expected an .npy array, found a zip (.npz) archive")
    if array.ndim != 2:
        raise InputFileError(path, f"expected an (n, columns) array, found shape {array.shape}")
    return _Raw(array[:, :0], table=array.astype(np.float64))


def _load_npz(path: Path, mesh_samples: int, seed: int) -> _Raw:
    try:
        with np.load(path, allow_pickle=False) as archive:
            members = {name: archive[name] for name in archive.files}
    except (ValueError, OSError, zipfile.BadZipFile, EOFError) as error:
        raise InputFileError(path, f"not a readable .npz archive ({error})") from None
    if "points" not in members:
        raise InputFileError(path, f"no 'points' array; found {sorted(members)}")
    points = np.asarray(members["points"], dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3:
        raise InputFileError(path, f"'points' must be (n, 3), found shape {points.shape}")
    labels = members.get("labels")
    if labels is not None:
        if labels.shape != (len(points),):
            raise InputFileError(
                path, f"'labels' must be ({len(points)},), found shape {labels.shape}"
            )
        labels = np.asarray(labels)
    colors = members.get("colors")
    if colors is not None:
        if colors.shape != points.shape:
            raise InputFileError(
                path, f"'colors' must be ({len(points)}, 3), found shape {colors.shape}"
            )
        colors = colors.astype(np.float32)
    return _Raw(points, labels, colors)


def _load_ply_mesh(path: Path, mesh_samples: int, seed: int) -> _Raw:
    mesh = read_ply_mesh(path)
    vertices = _ply_coordinates(path, mesh.vertices)
    if not np.isfinite(vertices).all():
        raise InputFileError(path, "mesh vertices have non-finite coordinates (NaN or infinity)")
    triangles, _ = triangulate_polygons(vertices, mesh.faces.offsets, mesh.faces.values)
    return _sampled(path, vertices, triangles, _ply_colors(mesh.vertices), mesh_samples, seed)


def _load_mesh(path: Path, mesh_samples: int, seed: int) -> _Raw:
    import trimesh

    try:
        loaded = trimesh.load(path, force="mesh", process=False)
    except Exception as error:  # trimesh raises many types for corrupt files
        raise InputFileError(
            path, f"not a readable mesh ({type(error).__name__}: {error})"
        ) from None
    faces = getattr(loaded, "faces", None)
    if faces is None or len(faces) == 0:
        raise InputFileError(path, "mesh has no faces; cannot sample its surface")
    colors = None
    if getattr(loaded.visual, "kind", None) == "vertex":
        colors = unit_colors(np.asarray(loaded.visual.vertex_colors)[:, :3])
    vertices = np.asarray(loaded.vertices, dtype=np.float64)
    return _sampled(path, vertices, np.asarray(faces), colors, mesh_samples, seed)


def _sampled(path, vertices, triangles, colors, mesh_samples, seed) -> _Raw:
    area = surface_area(vertices, triangles) if len(triangles) else 0.0
    if not area > 0:
        raise InputFileError(
            path,
            f"mesh surface area is {area} ({len(triangles)} triangles); cannot sample it",
        )
    points, sampled_colors = sample_surface(vertices, triangles, mesh_samples, seed, colors)
    return _Raw(points, None, sampled_colors)


def _ply_coordinates(path: Path, vertices: dict[str, np.ndarray]) -> np.ndarray:
    """(n, 3) float64 ``x y z`` of PLY vertex properties, or an error naming what is missing."""
    missing = [axis for axis in "xyz" if axis not in vertices]
    if missing:
        raise InputFileError(
            path, f"PLY vertices lack {', '.join(missing)}; found properties {sorted(vertices)}"
        )
    return np.column_stack([vertices[axis].astype(np.float64) for axis in "xyz"])


def _ply_colors(vertices: dict[str, np.ndarray]) -> np.ndarray | None:
    """(n, 3) float RGB in [0, 1] of PLY vertex colours (8-bit integers or floats), or None."""
    if not all(channel in vertices for channel in ("red", "green", "blue")):
        return None
    return unit_colors(np.column_stack([vertices[c] for c in ("red", "green", "blue")]))


def unit_colors(values: np.ndarray) -> np.ndarray:
    """(n, 3) colours as float64 in [0, 1], whatever range the file stores them in.

    Integers are 8-bit (/ 255) unless a value exceeds 255, then 16-bit
    (/ 65535); floats are taken as [0, 1] unless a value exceeds 1, then as
    0–255.
    """
    values = np.asarray(values)
    largest = float(np.nanmax(values, initial=0))
    if np.issubdtype(values.dtype, np.integer):
        scale = 65535.0 if largest > 255 else 255.0
    else:
        scale = 255.0 if largest > 1 else 1.0
    return values.astype(np.float64) / scale


def _load_las(path: Path, mesh_samples: int, seed: int) -> _Raw:
    import laspy

    try:
        with laspy.open(path) as reader:
            header = reader.header
            compressed = bool(header.are_points_compressed)
            if compressed and not laspy.LazBackend.detect_available():
                raise InputFileError(
                    path,
                    "LAZ-compressed points, but no LAZ backend is installed; expected lazrs "
                    "(in otmorph's requirements.lock: rerun 'make setup', or "
                    "'pip install lazrs') or laszip",
                )
            if header.point_count == 0:
                raise InputFileError(path, "LAS file holds no points (its header counts 0)")
            las = reader.read()
    except InputFileError:
        raise
    except Exception as error:  # laspy raises many types for corrupt files
        raise InputFileError(
            path, f"not a readable LAS/LAZ file ({type(error).__name__}: {error})"
        ) from None
    if len(las.points) == 0:
        raise InputFileError(path, "LAS file holds no points")
    points = np.column_stack([np.asarray(las.x), np.asarray(las.y), np.asarray(las.z)]).astype(
        np.float64
    )
    names = set(las.point_format.dimension_names)
    colors = None
    if {"red", "green", "blue"} <= names:
        # LAS colours are 16-bit; many writers store 8-bit values in them
        stacked = np.column_stack([np.asarray(las[c]) for c in ("red", "green", "blue")])
        colors = unit_colors(stacked.astype(np.uint16)).astype(np.float32)
    extra = [dimension.name for dimension in las.point_format.extra_dimensions]
    label_key = next((name for name in _PLY_LABEL_NAMES if name in extra), "classification")
    labels = np.asarray(las[label_key])
    return _Raw(points, labels, colors)


def _load_e57(path: Path, mesh_samples: int, seed: int) -> _Raw:
    import pye57

    try:
        file = pye57.E57(str(path))
        try:
            # read_scan places each scan by its pose and turns spherical coordinates cartesian
            scans = [
                file.read_scan(
                    index, colors=_e57_has_colors(file, index), ignore_missing_fields=True
                )
                for index in range(file.scan_count)
            ]
        finally:
            file.close()
    except Exception as error:  # libE57Format raises its own types for corrupt files
        raise InputFileError(
            path, f"not a readable E57 file ({type(error).__name__}: {error})"
        ) from None
    scans = [scan for scan in scans if len(scan.get("cartesianX", ()))]
    if not scans:
        raise InputFileError(path, "E57 file holds no cartesian points")
    points = np.concatenate(
        [
            np.column_stack([scan[f"cartesian{axis}"] for axis in "XYZ"]).astype(np.float64)
            for scan in scans
        ]
    )
    colors = None
    if all("colorRed" in scan for scan in scans):
        stacked = np.concatenate(
            [
                np.column_stack([scan[f"color{c}"] for c in ("Red", "Green", "Blue")])
                for scan in scans
            ]
        )
        colors = unit_colors(stacked).astype(np.float32)
    return _Raw(points, None, colors)


def _e57_has_colors(file, index: int) -> bool:
    fields = file.get_header(index).point_fields
    return all(name in fields for name in ("colorRed", "colorGreen", "colorBlue"))


def _table_columns(path: Path, table: np.ndarray, columns: list[str] | None) -> _Raw:
    """A table's columns as points, labels and colours: as ``columns`` names them, else by count."""
    count = table.shape[1]
    if columns is None:
        inferred = {
            3: ["x", "y", "z"],
            4: ["x", "y", "z", "label"],
            6: ["x", "y", "z", "red", "green", "blue"],
            7: ["x", "y", "z", "red", "green", "blue", "label"],
        }
        if count not in inferred:
            raise InputFileError(
                path,
                f"expected 3 (x y z), 4 (x y z label), 6 (x y z r g b) or 7 (x y z r g b label) "
                f"columns, found {count}; name them with the sequence's 'columns:' "
                "(e.g. [x, y, z, intensity, ignore])",
            )
        columns = inferred[count]
    elif len(columns) != count:
        raise InputFileError(
            path, f"'columns: {columns}' names {len(columns)} columns, the file has {count}"
        )

    def column(name):
        return table[:, columns.index(name)]

    points = np.column_stack([column(axis) for axis in ("x", "y", "z")])
    labels = column("label") if "label" in columns else None
    colors = None
    if "red" in columns:
        rgb = np.column_stack([column(channel) for channel in ("red", "green", "blue")])
        colors = unit_colors(rgb).astype(np.float32)
    return _Raw(np.ascontiguousarray(points), labels, colors)


def _is_number(word: str) -> bool:
    try:
        float(word)
    except ValueError:
        return False
    return True


def _integral_labels(path: Path, values: np.ndarray) -> np.ndarray:
    values = np.asarray(values)
    if np.issubdtype(values.dtype, np.floating):
        if not np.all(np.isfinite(values)) or np.any(values != np.round(values)):
            raise InputFileError(path, "label column holds non-integer values")
    return values.astype(np.int64)


def _validate(path: Path, scan: Scan) -> None:
    points = scan.points
    if points.ndim != 2 or points.shape[1] != 3:
        raise InputFileError(path, f"expected (n, 3) coordinates, found shape {points.shape}")
    if len(points) == 0:
        raise InputFileError(path, "scan holds no points")
    finite = np.isfinite(points).all(axis=1)
    if not finite.all():
        bad = np.flatnonzero(~finite)
        raise InputFileError(
            path,
            f"{len(bad)} of {len(points)} points have non-finite coordinates "
            f"(NaN or infinity), first at point {bad[0]}",
        )
    distinct = _distinct_points(points, MIN_DISTINCT_POINTS)
    if distinct < MIN_DISTINCT_POINTS:
        found = (
            f"all {len(points)} points coincide at {points[0].tolist()}"
            if distinct == 1 and len(points) > 1
            else f"{len(points)} points, {distinct} of them distinct"
        )
        raise InputFileError(
            path,
            f"expected at least {MIN_DISTINCT_POINTS} distinct points (the fewest an alignment "
            f"and a segment's shape are defined by), found {found}",
        )
    if scan.colors is not None and not np.isfinite(scan.colors).all():
        raise InputFileError(path, "colour columns hold non-finite values")


def _distinct_points(points: np.ndarray, enough: int) -> int:
    """How many distinct rows ``points`` has, counting no further than ``enough`` (O(n))."""
    different = np.ones(len(points), dtype=bool)
    found = 0
    while found < enough and different.any():
        first = int(np.argmax(different))
        different &= (points != points[first]).any(axis=1)
        found += 1
    return found


_LOADERS: dict[str, Callable[[Path, int, int], _Raw]] = {
    ".ply": _load_ply,
    ".las": _load_las,
    ".laz": _load_las,
    ".e57": _load_e57,
    ".pcd": _load_pcd,
    ".xyz": _load_text,
    ".txt": _load_text,
    ".csv": _load_text,
    ".asc": _load_text,
    ".pts": _load_pts,
    ".npy": _load_npy,
    ".npz": _load_npz,
}
