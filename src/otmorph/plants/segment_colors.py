"""Segment colours that follow the segments through time (as thesis Fig. 4.8).

The first scan's segments get colours 0 … S₀ − 1. In each scan interval a
segment of the later scan inherits the colour that most of its point pairs
come from, and each colour goes to one segment only: the one that received
most of its pairs (ties to the lower segment number). Segments left without
a colour, such as new leaves growing from a stem, get a new one. A pair's
colour then runs from its source segment's colour to its target segment's,
so a growing leaf starts in its parent's colour and turns into its own.
"""

from __future__ import annotations

import numpy as np

from otmorph.plants.interpolate import PointPairs
from otmorph.render.segmentation_figure import segment_colors


def propagate_segment_colors(
    segments: list[np.ndarray], pairs: list[PointPairs]
) -> list[np.ndarray]:
    """A colour number per segment of every scan, carried along the transport.

    Parameters
    ----------
    segments : list of (n_i,) int
        The segment of every point of each scan (the point order the
        transport used).
    pairs : list of PointPairs
        Interval i's pairs, from scan i to scan i + 1.

    Returns
    -------
    list of (S_i,) int64
        Colour numbers, 0 … total − 1; S_i = max segment + 1 of scan i.
    """
    if len(pairs) != len(segments) - 1:
        raise ValueError(
            f"pairs: expected {len(segments) - 1} intervals for {len(segments)} scans, "
            f"received {len(pairs)}"
        )
    segments = [np.asarray(labels, dtype=np.int64) for labels in segments]
    colors = [np.arange(int(segments[0].max(initial=-1)) + 1, dtype=np.int64)]
    next_color = len(colors[0])
    for interval, interval_pairs in enumerate(pairs):
        source_segments, target_segments = segments[interval], segments[interval + 1]
        count = int(target_segments.max(initial=-1)) + 1
        real = interval_pairs.target_point >= 0
        source_color = colors[-1][source_segments[interval_pairs.source_point[real]]]
        target = target_segments[interval_pairs.target_point[real]]
        # pairs per (target segment, source colour), in a fixed order
        keys, votes = np.unique(np.column_stack([target, source_color]), axis=0, return_counts=True)
        assigned = np.full(count, -1, dtype=np.int64)
        taken = set()
        # strongest links first; ties: lower target segment, then lower colour
        for index in np.lexsort((keys[:, 1], keys[:, 0], -votes)):
            segment, color = int(keys[index, 0]), int(keys[index, 1])
            if assigned[segment] < 0 and color not in taken:
                assigned[segment] = color
                taken.add(color)
        for segment in np.flatnonzero(assigned < 0):
            assigned[segment] = next_color
            next_color += 1
        colors.append(assigned)
    return colors


def pair_colors(
    palette: np.ndarray,
    source_colors: np.ndarray,
    target_colors: np.ndarray,
    source_segments: np.ndarray,
    target_segments: np.ndarray,
    pairs: PointPairs,
) -> tuple[np.ndarray, np.ndarray]:
    """Start and end colours (k, 3) of every pair: its source and target segment's colours.

    A pair to a virtual decay target keeps its source colour.
    """
    start = palette[source_colors[source_segments[pairs.source_point]]]
    virtual = pairs.target_point < 0
    end_segment = target_segments[np.where(virtual, 0, pairs.target_point)]
    end = np.where(virtual[:, None], start, palette[target_colors[end_segment]])
    return start, end


def scan_pair_colors(
    pairs: PointPairs, colors_p: np.ndarray | None, colors_q: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray]:
    """Start and end colours (k, 3) of each pair: the scans' own, else one per match.

    Parameters
    ----------
    pairs : PointPairs
        One interval's pairs.
    colors_p, colors_q : (n, 3) and (m, 3) float in [0, 1], or None
        The two scans' colours in the transport's point order. A pair without
        a real target (decay) keeps its start colour; a grown pair starts at
        its anchor point's.
    """
    if colors_p is not None and colors_q is not None:
        start = np.asarray(colors_p, dtype=np.float64)[pairs.source_point]
        end = np.asarray(colors_q, dtype=np.float64)[np.maximum(pairs.target_point, 0)]
        end = np.where((pairs.target_point < 0)[:, None], start, end)
        return start, end
    palette = segment_colors(int(pairs.match.max(initial=-1)) + 1)
    color = palette[pairs.match] if len(pairs) else np.zeros((0, 3))
    return color, color
