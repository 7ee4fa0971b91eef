"""Text strips and colour bars for otmorph's figures, drawn with Pillow's bundled font.

The font is the one Pillow ships (``ImageFont.load_default``), so a figure's
bytes depend only on the locked Pillow version, not on the fonts a machine has.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

TEXT_HEIGHT = 22
FONT_SIZE = 14
BAR_HEIGHT = 14
ALIGNMENTS = ("left", "centre", "right")


def text_strip(
    text: str, width: int, height: int = TEXT_HEIGHT, align: str = "centre"
) -> np.ndarray:
    """A (height, width, 3) float image in [0, 1]: dark ``text`` on white.

    ``align`` is one of :data:`ALIGNMENTS`; text wider than ``width`` is cut.
    """
    from PIL import Image, ImageDraw, ImageFont

    if width < 1 or height < 1:
        raise ValueError(f"width, height: expected ≥ 1 pixels, received {width} × {height}")
    if align not in ALIGNMENTS:
        raise ValueError(f"align: expected one of {ALIGNMENTS}, received {align!r}")
    image = Image.new("RGB", (width, height), (255, 255, 255))
    draw = ImageDraw.Draw(image)
    font = ImageFont.load_default(size=FONT_SIZE)
    left, top, right, bottom = draw.textbbox((0, 0), text, font=font)
    free = width - (right - left)
    x = {"left": 4, "centre": max(free // 2, 0), "right": max(free - 4, 0)}[align] - left
    draw.text((x, (height - (bottom - top)) // 2 - top), text, fill=(20, 20, 20), font=font)
    return np.asarray(image, dtype=np.float64) / 255.0


def colour_bar(
    ramp: Callable[[np.ndarray], np.ndarray], width: int, low: str, high: str, title: str
) -> np.ndarray:
    """A labelled horizontal colour bar, (2 TEXT_HEIGHT + BAR_HEIGHT, width, 3) in [0, 1].

    Parameters
    ----------
    ramp : callable
        (k,) values in [0, 1] → (k, 3) colours in [0, 1].
    width : int
        Pixels; the bar takes the middle two thirds.
    low, high, title : str
        The labels under the bar's two ends, and above it.
    """
    bar_width = max(2 * width // 3, 16)
    start = (width - bar_width) // 2
    bar = np.ones((BAR_HEIGHT, width, 3))
    bar[:, start : start + bar_width] = ramp(np.linspace(0.0, 1.0, bar_width))[None]
    labels = np.ones((TEXT_HEIGHT, width, 3))
    labels[:, start:] = text_strip(low, width - start, align="left")
    labels[:, : start + bar_width] = np.minimum(
        labels[:, : start + bar_width], text_strip(high, start + bar_width, align="right")
    )
    return np.concatenate([text_strip(title, width), bar, labels], axis=0)
