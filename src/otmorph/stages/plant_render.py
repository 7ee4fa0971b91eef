"""Plant previews: frames, an animated GIF and a contact sheet of a sequence (plant_render)."""

from __future__ import annotations

import io
import time
from pathlib import Path

import numpy as np

from otmorph.io.artifacts import write_bytes
from otmorph.io.images import write_png
from otmorph.render.plant_previews import contact_sheet, read_animation_frames, render_frames
from otmorph.stages.logs import Progress, stage_logger

FRAMES_PER_SECOND = 24  # the USD's time codes per second


def render_plant_previews(
    animation: str | Path,
    width: int,
    height: int,
    output_frames: str | Path,
    output_gif: str | Path,
    output_sheet: str | Path,
) -> None:
    """plant_render: every integer time code of ``animation`` (a plant USD) rendered offscreen.

    Writes ``output_frames/frame_FFFF.png`` (one per time code), ``output_gif``
    (24 frames per second, looping) and ``output_sheet`` (all frames, input
    scans on grey). Rendered pictures are not byte-compared across machines
    (Mesa's rasteriser may differ); the tests check them by statistics.
    """
    started = time.perf_counter()
    frames = read_animation_frames(animation)
    folder = Path(output_frames)
    folder.mkdir(parents=True, exist_ok=True)
    progress = Progress("rendering frames", len(frames))
    step = progress.every(max(1, len(frames) // 10))
    images = []
    for index, (frame, image) in enumerate(render_frames(frames, width, height)):
        write_png(folder / f"frame_{int(frame.time_code):04d}.png", image / 255.0)
        images.append(image)
        step(index + 1)
    seconds = time.perf_counter() - started
    write_png(output_sheet, contact_sheet(images) / 255.0)
    write_bytes(output_gif, _gif(images))
    stage_logger().info(
        "%d frames of %d × %d (%s points at most), %.0f ms per frame with reading",
        len(frames),
        width,
        height,
        max(len(frame.positions) for frame in frames),
        1e3 * seconds / len(frames),
    )


def _gif(images: list[np.ndarray]) -> bytes:
    from PIL import Image

    pictures = [
        Image.fromarray(image).quantize(colors=255, dither=Image.Dither.NONE) for image in images
    ]
    buffer = io.BytesIO()
    pictures[0].save(
        buffer,
        format="GIF",
        save_all=True,
        append_images=pictures[1:],
        duration=round(1000 / FRAMES_PER_SECOND),
        loop=0,
    )
    return buffer.getvalue()
