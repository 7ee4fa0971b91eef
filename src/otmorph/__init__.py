"""otmorph: interpolation of measured graphics data by optimal transport.

Two branches share one transport core:

* plants: time series of 3D scans of a growing plant become smooth growth
  animations (thesis chapter 4);
* paints: measured metallic car paints become compact statistical materials
  that can be inter- and extrapolated in real time (thesis chapters 2 and 3).
"""

import os

# A BLAS reduction split over threads rounds differently with the thread count, so
# artifacts would depend on the machine's cores; otmorph's BLAS work is small (3 × 3
# maps, covariances, W2 costs of ≤ 400 points). Effective when otmorph is imported
# before numpy, as the workflow's scripts and the ``otmorph`` command do; set the
# variable yourself to override.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

__version__ = "0.1.0"
