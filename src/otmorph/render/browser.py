"""Headless Chromium for the viewer pages (tests and benchmarks), driven by Playwright.

Debian's ``chromium`` (``/usr/bin/chromium``, installed by ``make test``) is
launched offline: without the background-networking flags it keeps trying
to reach Google's hosts. WebGL2 then runs on SwiftShader (ANGLE's software
Vulkan) on a machine without a GPU; ``--enable-unsafe-swiftshader`` allows
it (Chromium has required the flag for software WebGL since version 137).
"""

from __future__ import annotations

import base64
import io
import os
import shutil
from pathlib import Path

import numpy as np

CHROMIUM_ARGUMENTS = (
    "--no-sandbox",  # as root in a container there is no user namespace to sandbox with
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-quic",
    "--no-first-run",
    "--disable-dev-shm-usage",  # containers often give /dev/shm only 64 MB
    "--enable-unsafe-swiftshader",
    "--use-angle=swiftshader",
)


def chromium_path() -> str | None:
    """The Chromium executable: ``$OTMORPH_CHROMIUM``, else ``chromium`` on the PATH, or None."""
    configured = os.environ.get("OTMORPH_CHROMIUM")
    if configured:
        return configured
    return shutil.which("chromium") or shutil.which("chromium-browser")


def launch_chromium(playwright):
    """A headless Chromium browser of ``playwright`` (a started ``sync_playwright()``)."""
    executable = chromium_path()
    if executable is None:
        raise FileNotFoundError(
            "chromium: not found (set OTMORPH_CHROMIUM, or install Debian's chromium package: "
            "make test does as root)"
        )
    return playwright.chromium.launch(executable_path=executable, args=list(CHROMIUM_ARGUMENTS))


def page_url(path: str | Path) -> str:
    """The ``file://`` address of a page on disk (opened as a user opens it, no server)."""
    return Path(path).resolve().as_uri()


def canvas_pixels(page, selector: str = "#view") -> np.ndarray:
    """(height, width, 3) uint8: what a page's canvas holds, one pixel per canvas pixel.

    Read as PNG through ``toDataURL`` (the canvas keeps its drawing buffer), so
    that neither the page's layout nor its CSS scaling shifts a pixel.
    """
    from PIL import Image

    address = page.eval_on_selector(selector, "canvas => canvas.toDataURL('image/png')")
    encoded = address.split(",", 1)[1]
    image = Image.open(io.BytesIO(base64.b64decode(encoded))).convert("RGB")
    return np.asarray(image)


__all__ = [
    "CHROMIUM_ARGUMENTS",
    "canvas_pixels",
    "chromium_path",
    "launch_chromium",
    "page_url",
]
