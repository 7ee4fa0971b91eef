"""Point pairs of a scan interval, positions at any t, and the frame schedule (thesis §4.3.4).

The transport of one scan interval is a list of point pairs (start in P or a
virtual source, end in Q or a virtual target). Positions move linearly,
x(t) = (1 − t) start + t end, as in the thesis; every pair is one point of
the animation for the whole interval, so the interval has one fixed point
count. Frames are spaced by acquisition time.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import pairwise

import numpy as np


@dataclass(frozen=True)
class PointPairs:
    """The point pairs of one scan interval.

    Attributes
    ----------
    start, end : (k, 3) float64
        Positions at t = 0 and t = 1 (scan units).
    match : (k,) int64
        The segment match each pair belongs to (its number in the match artifact).
    source_point : (k,) int64
        Index into P of the start point (growth pairs start on duplicated P points).
    target_point : (k,) int64
        Index into Q of the end point; −1 for a virtual decay target.
    fade : (k,) bool
        Pairs of a segment that fades out over the interval.
    """

    start: np.ndarray
    end: np.ndarray
    match: np.ndarray
    source_point: np.ndarray
    target_point: np.ndarray
    fade: np.ndarray

    def __len__(self) -> int:
        return len(self.start)

    def arrays(self) -> dict[str, np.ndarray]:
        """The artifact arrays, keyed by attribute name."""
        return {name: getattr(self, name) for name in self.__dataclass_fields__}

    @classmethod
    def from_arrays(cls, arrays) -> PointPairs:
        return cls(**{name: np.asarray(arrays[name]) for name in cls.__dataclass_fields__})

    @classmethod
    def concatenate(cls, parts: list[PointPairs]) -> PointPairs:
        if not parts:
            return cls(
                np.zeros((0, 3)),
                np.zeros((0, 3)),
                *(np.zeros(0, dtype=np.int64) for _ in range(3)),
                np.zeros(0, dtype=bool),
            )
        return cls(
            **{
                name: np.concatenate([getattr(part, name) for part in parts])
                for name in cls.__dataclass_fields__
            }
        )


def interpolate(pairs: PointPairs, t: float) -> np.ndarray:
    """Positions (k, 3) at local time ``t`` ∈ [0, 1]: (1 − t) start + t end.

    t = 0 gives exactly the start points and t = 1 exactly the end points.
    """
    if not 0.0 <= t <= 1.0:
        raise ValueError(f"t: expected a value in [0, 1], received {t}")
    if t == 0.0:
        return pairs.start.copy()
    if t == 1.0:
        return pairs.end.copy()
    return (1.0 - t) * pairs.start + t * pairs.end


@dataclass(frozen=True)
class Frame:
    """One animation frame: its number, scan time, interval and local t."""

    number: int
    time: float
    interval: int
    t: float


def frame_schedule(times, frames_per_time_unit: float) -> list[Frame]:
    """Frames spaced by acquisition time, every scan time on a frame.

    Interval i (scans i → i + 1) gets max(1, round((t_{i+1} − t_i) ×
    frames_per_time_unit)) frames at local t = j / count, j = 0 … count − 1;
    a last frame shows the last scan (interval n − 2, t = 1).

    Parameters
    ----------
    times : (n,) float
        Strictly increasing scan times, n ≥ 2.
    frames_per_time_unit : float
        > 0.
    """
    times = np.asarray(times, dtype=np.float64)
    if times.ndim != 1 or len(times) < 2 or not (np.diff(times) > 0).all():
        raise ValueError(f"times: expected ≥ 2 strictly increasing values, received {times}")
    if not frames_per_time_unit > 0:
        raise ValueError(f"frames_per_time_unit: expected > 0, received {frames_per_time_unit}")
    frames = []
    for interval, (begin, end) in enumerate(pairwise(times)):
        count = max(1, round((end - begin) * frames_per_time_unit))
        for step in range(count):
            t = step / count
            frames.append(Frame(len(frames), float(begin + t * (end - begin)), interval, t))
    frames.append(Frame(len(frames), float(times[-1]), len(times) - 2, 1.0))
    return frames
