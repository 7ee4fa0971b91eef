"""Seeded points on a triangle mesh's surface, uniform by area, with interpolated colours."""

from __future__ import annotations

import numpy as np


def sample_surface(
    vertices: np.ndarray,
    triangles: np.ndarray,
    count: int,
    seed: int,
    vertex_colors: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray | None]:
    """Draw ``count`` points uniformly by area on a triangle mesh (trimesh's sampler).

    Parameters
    ----------
    vertices : (n, 3) float64
    triangles : (t, 3) int64
        Indices into ``vertices``; degenerate triangles get no points.
    count : int
        ≥ 1.
    seed : int
        The same seed gives the same points.
    vertex_colors : (n, 3) float, optional
        Interpolated barycentrically at the drawn points.

    Returns
    -------
    points : (count, 3) float64
    colors : (count, 3) float32 or None
    """
    import trimesh

    vertices = np.asarray(vertices, dtype=np.float64)
    triangles = np.asarray(triangles, dtype=np.int64)
    if vertices.ndim != 2 or vertices.shape[1] != 3:
        raise ValueError(f"vertices: expected shape (n, 3), received {vertices.shape}")
    if triangles.ndim != 2 or triangles.shape[1] != 3:
        raise ValueError(f"triangles: expected shape (t, 3), received {triangles.shape}")
    if count < 1:
        raise ValueError(f"count: expected ≥ 1, received {count}")
    if vertex_colors is not None and np.shape(vertex_colors) != vertices.shape:
        raise ValueError(
            f"vertex_colors: expected shape {vertices.shape}, received {np.shape(vertex_colors)}"
        )
    mesh = trimesh.Trimesh(vertices, triangles, process=False, validate=False)
    points, faces, barycentric = trimesh.sample.sample_surface(
        mesh, count, seed=seed, return_barycentric=True
    )
    colors = None
    if vertex_colors is not None:
        corners = np.asarray(vertex_colors, dtype=np.float64)[triangles[faces]]  # (count, 3, 3)
        colors = np.einsum("pc,pck->pk", barycentric, corners).astype(np.float32)
    return np.asarray(points, dtype=np.float64), colors


def surface_area(vertices: np.ndarray, triangles: np.ndarray) -> float:
    """Total area of the triangles (scan units squared)."""
    corners = np.asarray(vertices, dtype=np.float64)[np.asarray(triangles, dtype=np.int64)]
    cross = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    return float(0.5 * np.linalg.norm(cross, axis=1).sum())
