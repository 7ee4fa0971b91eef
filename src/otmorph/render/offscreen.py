"""An offscreen OpenGL context through pyrender, on machines without a display.

pyrender picks its platform from ``PYOPENGL_PLATFORM`` when it is first
imported: EGL by default here (Debian ``libegl1 libegl-mesa0
libgl1-mesa-dri``, installed by ``make run``), ``osmesa`` if the user sets it
(``libosmesa6``; needs PyOpenGL ≥ 3.1.4, which the lock does not pin, so EGL
is the tested route). numpy 2 removed ``np.infty``, which pyrender 0.1.45
still uses; it is defined here before the import instead of editing
site-packages.
"""

from __future__ import annotations

import os

import numpy as np

PLATFORMS = ("egl", "osmesa")


def pyrender_module():
    """pyrender, imported with an offscreen platform and the numpy-2 shim."""
    os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
    platform = os.environ["PYOPENGL_PLATFORM"]
    if platform not in PLATFORMS:
        raise ValueError(
            f"PYOPENGL_PLATFORM: expected one of {PLATFORMS} for offscreen rendering, "
            f"found {platform!r}"
        )
    if not hasattr(np, "infty"):
        np.infty = np.inf  # noqa: NPY201 (removed in numpy 2; pyrender's Mesh.bounds reads it)
    import pyrender

    return pyrender


def offscreen_renderer(width: int, height: int):
    """A ``pyrender.OffscreenRenderer``; its GL context is current on return."""
    if width < 1 or height < 1:
        raise ValueError(f"width, height: expected ≥ 1, received {width} × {height}")
    pyrender = pyrender_module()
    try:
        return pyrender.OffscreenRenderer(width, height)
    except Exception as error:  # the platform libraries are missing or broken
        raise RuntimeError(
            f"no offscreen OpenGL context ({os.environ['PYOPENGL_PLATFORM']}): {error}. "
            "`make run` installs libegl1 libegl-mesa0 libgl1-mesa-dri on Debian."
        ) from error
