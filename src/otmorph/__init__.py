"""otmorph: interpolation of measured graphics data by optimal transport.

Two branches share one transport core:

* plants: time series of 3D scans of a growing plant become smooth growth
  animations (thesis chapter 4);
* paints: measured metallic car paints become compact statistical materials
  that can be inter- and extrapolated in real time (thesis chapters 2 and 3).
"""

import os

from otmorph import portable_kernels as _portable_kernels

# A BLAS reduction split over threads rounds differently with the thread count, so
# artifacts would depend on the machine's cores; otmorph's BLAS work is small (3 × 3
# maps, covariances, W2 costs of ≤ 400 points). Effective when otmorph is imported
# before numpy, as the workflow's scripts and the ``otmorph`` command do; set the
# variable yourself to override.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
# The same kernels on AVX-512 and AVX2 machines, so one set of artifacts holds on both.
_portable_kernels.pin_portable_kernels()


def _register_shader_definitions() -> None:
    """Put otmorph's Sdr shader definitions where USD looks for them.

    USD reads these settings once, when ``pxr`` is first imported, so this runs
    on importing otmorph (before any ``pxr`` import of ours); the car-paint
    materials then validate (``ShaderSdrCompliance``). Tf's notice that a
    setting differs from its default is silenced unless asked for.
    """
    folder = os.path.join(os.path.dirname(os.path.abspath(__file__)), "shaders")
    paths = [p for p in os.environ.get("PXR_SDR_FS_PLUGIN_SEARCH_PATHS", "").split(os.pathsep) if p]
    if folder not in paths:
        os.environ["PXR_SDR_FS_PLUGIN_SEARCH_PATHS"] = os.pathsep.join([*paths, folder])
    extensions = [
        e for e in os.environ.get("PXR_SDR_FS_PLUGIN_ALLOWED_EXTS", "").split(os.pathsep) if e
    ]
    if "usda" not in extensions:
        os.environ["PXR_SDR_FS_PLUGIN_ALLOWED_EXTS"] = os.pathsep.join([*extensions, "usda"])
    os.environ.setdefault("TF_ENV_SETTING_ALERTS_ENABLED", "0")


_register_shader_definitions()

__version__ = "0.1.0"
