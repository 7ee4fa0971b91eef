"""otmorph: interpolation of measured graphics data by optimal transport.

Two branches share one transport core:

* plants: time series of 3D scans of a growing plant become smooth growth
  animations (thesis chapter 4);
* paints: measured metallic car paints become compact statistical materials
  that can be inter- and extrapolated in real time (thesis chapters 2 and 3).
"""

__version__ = "0.1.0"
