"""Polygon meshes: triangulation of any polygon and seeded sampling of their surfaces."""
