"""The up axis of a scan sequence."""

from __future__ import annotations

UP_AXES = ("x", "y", "z")


def up_index(up_axis: str) -> int:
    """Column index of ``up_axis`` ("x", "y" or "z")."""
    if up_axis not in UP_AXES:
        raise ValueError(f"up_axis: expected one of {UP_AXES}, received {up_axis!r}")
    return UP_AXES.index(up_axis)
