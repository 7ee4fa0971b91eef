"""Triangles from polygons of any length, convex or not.

Convex polygons (nearly every face a modeller writes) are split as fans,
vectorised per polygon length; the rest go through ear clipping
(``mapbox_earcut``) in the polygon's own plane, so a concave polygon is
covered exactly by its own area and nothing outside it.
"""

from __future__ import annotations

import numpy as np


def triangulate_polygons(
    vertices: np.ndarray, offsets: np.ndarray, indices: np.ndarray
) -> tuple[np.ndarray, int]:
    """Triangulate every polygon of a mesh.

    Parameters
    ----------
    vertices : (n, 3) float64
        Vertex positions.
    offsets : (f + 1,) int64
        Polygon p's vertices are ``indices[offsets[p]:offsets[p + 1]]``.
    indices : (offsets[-1],) int64
        Vertex indices, each in [0, n).

    Returns
    -------
    triangles : (t, 3) int64
        Vertex indices, in polygon order, each polygon's triangles oriented as
        the polygon.
    skipped : int
        Polygons with fewer than 3 vertices (no surface).
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    offsets = np.asarray(offsets, dtype=np.int64)
    indices = np.asarray(indices, dtype=np.int64)
    if vertices.ndim != 2 or vertices.shape[1] != 3:
        raise ValueError(f"vertices: expected shape (n, 3), received {vertices.shape}")
    if offsets.ndim != 1 or len(offsets) == 0 or offsets[0] != 0 or offsets[-1] != len(indices):
        raise ValueError(
            f"offsets: expected (f + 1,) from 0 to len(indices) = {len(indices)}, received "
            f"shape {offsets.shape}"
        )
    lengths = np.diff(offsets)
    if np.any(lengths < 0):
        raise ValueError("offsets: expected non-decreasing offsets")
    if len(indices) and (indices.min() < 0 or indices.max() >= len(vertices)):
        raise ValueError(f"indices: expected values in [0, {len(vertices)}), received others")
    pieces, owners = [], []
    for length in np.unique(lengths[lengths >= 3]):
        polygons = np.flatnonzero(lengths == length)
        corners = indices[offsets[polygons, None] + np.arange(length)]  # (p, length)
        if length == 3:
            triangles, owner = corners, polygons
        else:
            triangles, owner = _triangulate_equal_length(vertices, corners, polygons)
        pieces.append(triangles)
        owners.append(owner)
    if not pieces:
        return np.zeros((0, 3), dtype=np.int64), int(np.sum(lengths < 3))
    triangles, owner = np.concatenate(pieces), np.concatenate(owners)
    order = np.argsort(owner, kind="stable")  # back to polygon order
    return triangles[order].astype(np.int64), int(np.sum(lengths < 3))


def _triangulate_equal_length(vertices, corners, polygons):
    """Polygons of one length ≥ 4: fans where convex, ear clipping elsewhere."""
    import mapbox_earcut

    length = corners.shape[1]
    points = vertices[corners]  # (p, length, 3)
    planar = _in_own_plane(points)  # (p, length, 2), counter-clockwise
    edges = np.roll(planar, -1, axis=1) - planar
    turns = (
        edges[:, :, 0] * np.roll(edges, -1, axis=1)[:, :, 1]
        - edges[:, :, 1] * np.roll(edges, -1, axis=1)[:, :, 0]
    )
    convex = np.all(turns >= 0, axis=1)
    fan = np.stack(
        [
            np.repeat(corners[convex, :1], length - 2, axis=1),
            corners[convex, 1:-1],
            corners[convex, 2:],
        ],
        axis=2,
    ).reshape(-1, 3)
    triangles, owners = [fan], [np.repeat(polygons[convex], length - 2)]
    for row in np.flatnonzero(~convex):
        ears = mapbox_earcut.triangulate_float64(
            np.ascontiguousarray(planar[row]), np.array([length], dtype=np.uint32)
        ).reshape(-1, 3)
        triangles.append(corners[row][ears.astype(np.int64)])
        owners.append(np.full(len(ears), polygons[row]))
    return np.concatenate(triangles), np.concatenate(owners)


def _in_own_plane(points: np.ndarray) -> np.ndarray:
    """(p, length, 3) polygons → (p, length, 2) coordinates in each one's plane.

    The plane's normal is Newell's (robust for non-planar and concave
    polygons), so the 2-D polygon runs counter-clockwise.
    """
    following = np.roll(points, -1, axis=1)
    normal = np.stack(
        [
            np.sum((points[..., 1] - following[..., 1]) * (points[..., 2] + following[..., 2]), 1),
            np.sum((points[..., 2] - following[..., 2]) * (points[..., 0] + following[..., 0]), 1),
            np.sum((points[..., 0] - following[..., 0]) * (points[..., 1] + following[..., 1]), 1),
        ],
        axis=1,
    )
    size = np.linalg.norm(normal, axis=1, keepdims=True)
    normal = np.where(size > 0, normal / np.where(size > 0, size, 1.0), [0.0, 0.0, 1.0])
    # any direction not parallel to the normal gives the plane's first axis
    helper = np.where(np.abs(normal[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    first = np.cross(helper, normal)
    first /= np.linalg.norm(first, axis=1, keepdims=True)
    second = np.cross(normal, first)
    centred = points - points.mean(axis=1, keepdims=True)
    return np.stack(
        [np.einsum("plk,pk->pl", centred, first), np.einsum("plk,pk->pl", centred, second)],
        axis=2,
    )
