"""Preview pictures of a plant animation, rendered offscreen with pyrender from its USD.

Rendering the exported ``animation.usdc`` itself (rather than the frames
artifact) shows what a DCC tool will show. One orthographic camera frames
the whole sequence: it looks horizontally at the plant from the −Y side,
raised by :data:`ELEVATION_DEGREES`, Z up; points are drawn unlit in their
segment colours. The contact sheet puts input-scan frames on grey, as the
thesis' figures do, and interpolated frames on white.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from otmorph.render.offscreen import offscreen_renderer, pyrender_module

ELEVATION_DEGREES = 15.0
SCAN_BACKGROUND = (0.78, 0.78, 0.78)
FRAME_BACKGROUND = (1.0, 1.0, 1.0)
MARGIN = 1.08  # the framing box grown by 8 %


@dataclass(frozen=True)
class AnimationFrame:
    """Points and colours of one integer time code, and whether it shows an input scan.

    ``positions`` are (k, 3) float64 world (stage) coordinates.
    """

    time_code: float
    positions: np.ndarray
    colors: np.ndarray
    is_scan: bool


def read_animation_frames(path) -> list[AnimationFrame]:
    """Every integer time code of an otmorph plant USD, start to end, in stage (Z-up) space."""
    from pxr import Usd, UsdGeom

    from otmorph.io.usd import POINTS_PRIM

    stage = Usd.Stage.Open(str(path))
    points = UsdGeom.Points(stage.GetPrimAtPath(POINTS_PRIM))
    color = UsdGeom.PrimvarsAPI(points).GetPrimvar("displayColor")
    to_world = UsdGeom.Xformable(points.GetPrim())
    scans = stage.GetRootLayer().customLayerData.get("otmorph", {}).get("scans", {})
    scan_codes = {float(scan["timeCode"]) for scan in scans.values()}
    frames = []
    start, end = int(stage.GetStartTimeCode()), int(stage.GetEndTimeCode())
    for code in range(start, end + 1):
        time = Usd.TimeCode(code)
        matrix = np.array(to_world.ComputeLocalToWorldTransform(time), dtype=np.float64)
        positions = np.asarray(points.GetPointsAttr().Get(time), dtype=np.float64)
        world = positions @ matrix[:3, :3] + matrix[3, :3]  # USD matrices act on row vectors
        frames.append(
            AnimationFrame(
                float(code),
                world,
                np.asarray(color.Get(time), dtype=np.float32),
                float(code) in scan_codes,
            )
        )
    return frames


def camera_pose(frames: list[AnimationFrame], aspect: float) -> tuple[np.ndarray, float]:
    """A camera-to-world pose and the orthographic half height framing every frame.

    The frame fits the points' extent as the camera sees it (width/height ``aspect``).
    """
    points = np.concatenate([frame.positions for frame in frames if len(frame.positions)])
    points = points.astype(np.float64)
    elevation = math.radians(ELEVATION_DEGREES)
    # looking along +Y (from the −Y side), tilted down by the elevation
    back = np.array([0.0, -math.cos(elevation), math.sin(elevation)])
    up = np.array([0.0, math.sin(elevation), math.cos(elevation)])
    right = np.cross(up, back)
    across, upward, depth = points @ right, points @ up, points @ back
    centre = (
        0.5 * (across.min() + across.max()) * right
        + 0.5 * (upward.min() + upward.max()) * up
        + 0.5 * (depth.min() + depth.max()) * back
    )
    half_height = max(0.5 * np.ptp(upward), 0.5 * np.ptp(across) / aspect) * MARGIN or 1.0
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2] = right, up, back
    pose[:3, 3] = centre + (np.ptp(depth) + half_height) * back
    return pose, float(half_height)


def render_frames(
    frames: list[AnimationFrame], width: int = 640, height: int = 480, point_size: float = 2.0
):
    """Render each frame; yields (frame, (height, width, 3) uint8) in order."""
    pyrender = pyrender_module()
    aspect = width / height
    # rendered about the frames' centre: OpenGL's float32 would blur georeferenced coordinates
    everything = np.concatenate([frame.positions for frame in frames if len(frame.positions)])
    centre = 0.5 * (everything.min(axis=0) + everything.max(axis=0))
    frames = [
        dataclasses.replace(frame, positions=(frame.positions - centre).astype(np.float32))
        for frame in frames
    ]
    pose, half_height = camera_pose(frames, aspect)
    renderer = offscreen_renderer(width, height)
    renderer.point_size = point_size
    try:
        for frame in frames:
            background = SCAN_BACKGROUND if frame.is_scan else FRAME_BACKGROUND
            scene = pyrender.Scene(bg_color=[*background, 1.0], ambient_light=[1.0, 1.0, 1.0])
            if len(frame.positions):
                scene.add(pyrender.Mesh.from_points(frame.positions, colors=frame.colors))
            camera = pyrender.OrthographicCamera(
                xmag=half_height * aspect, ymag=half_height, znear=0.01, zfar=1e4 * half_height
            )
            scene.add(camera, pose=pose)
            color, _ = renderer.render(scene, flags=pyrender.RenderFlags.FLAT)
            yield frame, np.asarray(color[:, :, :3], dtype=np.uint8)
    finally:
        renderer.delete()


def contact_sheet(images: list[np.ndarray], columns: int = 6, scale: int = 4) -> np.ndarray:
    """Thumbnails (1/``scale`` size) of ``images`` in a grid, 4 px white gaps, uint8."""
    thumbnails = [image[::scale, ::scale] for image in images]
    height, width = thumbnails[0].shape[:2]
    rows = math.ceil(len(thumbnails) / columns)
    gap = 4
    sheet = np.full(
        (rows * height + (rows + 1) * gap, columns * width + (columns + 1) * gap, 3),
        255,
        dtype=np.uint8,
    )
    for index, thumbnail in enumerate(thumbnails):
        row, column = divmod(index, columns)
        top, left = gap + row * (height + gap), gap + column * (width + gap)
        sheet[top : top + height, left : left + width] = thumbnail
    return sheet
