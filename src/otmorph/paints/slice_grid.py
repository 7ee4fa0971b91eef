"""The angular grid of a flake BTF (the AxF CarPaint2 slice layout).

A flake BTF stores one 2D slice per angle combination (θ_F, θ_I): θ_F is the
angle between half vector and surface normal (θ_h in the thesis), θ_I the
angle between half vector and incoming direction. Slices are grouped by θ_I
row: row ``i`` holds ``thetaFI_sliceLUT[i + 1] - thetaFI_sliceLUT[i]`` slices
for θ_F indices ``0, 1, …``; fewer θ_F steps are stored at larger θ_I.

Angles follow the AxF convention, uniform steps over the quarter circle:
θ_F,j = j · 90° / num_thetaF and θ_I,i = i · 90° / num_thetaI.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SliceGrid:
    """Slice layout of one paint.

    Attributes
    ----------
    num_thetaF, num_thetaI : int
        Number of angular steps over 90° for θ_F and θ_I.
    max_thetaI : int
        Number of θ_I rows that hold slices.
    thetaFI_sliceLUT : tuple of int, length max_thetaI + 1
        First slice index of each θ_I row; the last entry is the slice count.
    """

    num_thetaF: int
    num_thetaI: int
    max_thetaI: int
    thetaFI_sliceLUT: tuple[int, ...]

    def __post_init__(self) -> None:
        lut = tuple(int(v) for v in self.thetaFI_sliceLUT)
        object.__setattr__(self, "thetaFI_sliceLUT", lut)
        for name in ("num_thetaF", "num_thetaI", "max_thetaI"):
            value = getattr(self, name)
            if not isinstance(value, int | np.integer) or value < 1:
                raise ValueError(
                    f"slice_grid.{name}: expected a positive integer, received {value!r}"
                )
        if self.max_thetaI > self.num_thetaI:
            raise ValueError(
                f"slice_grid.max_thetaI: expected at most num_thetaI = {self.num_thetaI}, "
                f"received {self.max_thetaI}"
            )
        if len(lut) != self.max_thetaI + 1:
            raise ValueError(
                f"slice_grid.thetaFI_sliceLUT: expected max_thetaI + 1 = {self.max_thetaI + 1} "
                f"entries, received {len(lut)}"
            )
        if lut[0] != 0:
            raise ValueError(f"slice_grid.thetaFI_sliceLUT: must start at 0, starts at {lut[0]}")
        counts = np.diff(lut)
        if np.any(counts < 1) or np.any(counts > self.num_thetaF):
            raise ValueError(
                f"slice_grid.thetaFI_sliceLUT: each row must hold 1..num_thetaF = "
                f"{self.num_thetaF} slices, rows hold {counts.tolist()}"
            )

    @property
    def num_slices(self) -> int:
        """Total number of flake slices."""
        return self.thetaFI_sliceLUT[-1]

    def slice_indices(self) -> np.ndarray:
        """(num_slices, 2) int: the (θ_F index, θ_I index) of each slice, in slice order."""
        rows = []
        for theta_i in range(self.max_thetaI):
            start, stop = self.thetaFI_sliceLUT[theta_i], self.thetaFI_sliceLUT[theta_i + 1]
            rows.extend((theta_f, theta_i) for theta_f in range(stop - start))
        return np.array(rows, dtype=np.int64).reshape(-1, 2)

    def slice_angles(self) -> np.ndarray:
        """(num_slices, 2) float64: (θ_F, θ_I) of each slice, radians."""
        indices = self.slice_indices().astype(np.float64)
        steps = np.array([0.5 * np.pi / self.num_thetaF, 0.5 * np.pi / self.num_thetaI])
        return indices * steps

    def to_dict(self) -> dict[str, object]:
        return {
            "num_thetaF": self.num_thetaF,
            "num_thetaI": self.num_thetaI,
            "max_thetaI": self.max_thetaI,
            "thetaFI_sliceLUT": list(self.thetaFI_sliceLUT),
        }

    @classmethod
    def from_dict(cls, values: dict[str, object]) -> SliceGrid:
        expected = {"num_thetaF", "num_thetaI", "max_thetaI", "thetaFI_sliceLUT"}
        if not isinstance(values, dict) or set(values) != expected:
            found = sorted(values) if isinstance(values, dict) else type(values).__name__
            raise ValueError(f"slice_grid: expected keys {sorted(expected)}, found {found}")
        return cls(
            num_thetaF=values["num_thetaF"],
            num_thetaI=values["num_thetaI"],
            max_thetaI=values["max_thetaI"],
            thetaFI_sliceLUT=tuple(values["thetaFI_sliceLUT"]),
        )
