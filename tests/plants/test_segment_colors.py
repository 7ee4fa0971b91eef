"""Segment colours carried along the transport: kept by continuing segments, new for new ones."""

import numpy as np

from otmorph.plants.interpolate import PointPairs
from otmorph.plants.segment_colors import pair_colors, propagate_segment_colors


def _pairs(source_point, target_point):
    count = len(source_point)
    return PointPairs(
        np.zeros((count, 3)),
        np.ones((count, 3)),
        np.zeros(count, dtype=np.int64),
        np.asarray(source_point),
        np.asarray(target_point),
        np.zeros(count, dtype=bool),
    )


def test_continuing_segments_keep_their_colour_and_new_ones_get_new_colours():
    # scan 0: stem (points 0–3, segment 0), leaf (4–5, segment 1)
    # scan 1: the segments renumbered (leaf 0, stem 1), a new leaf 2 growing from the stem
    segments = [np.array([0, 0, 0, 0, 1, 1]), np.array([1, 1, 1, 1, 0, 0, 2, 2])]
    pairs = _pairs([0, 1, 2, 3, 4, 5, 3, 3], [0, 1, 2, 3, 4, 5, 6, 7])
    colors = propagate_segment_colors(segments, pairs=[pairs])
    np.testing.assert_array_equal(colors[0], [0, 1])
    np.testing.assert_array_equal(colors[1], [1, 0, 2])  # leaf keeps 1, stem keeps 0, new 2


def test_a_split_segment_passes_its_colour_to_the_larger_part():
    segments = [np.zeros(6, dtype=int), np.array([0, 0, 0, 0, 1, 1])]
    pairs = _pairs(np.arange(6), np.arange(6))
    colors = propagate_segment_colors(segments, [pairs])
    np.testing.assert_array_equal(colors[1], [0, 1])


def test_pair_colours_run_from_source_to_target_segment_and_decay_keeps_its_own():
    segments = [np.array([0, 0, 1]), np.array([0, 0])]
    pairs = _pairs([0, 1, 2], [0, 1, -1])  # point 2's segment decays
    colors = propagate_segment_colors(segments, [pairs])
    palette = np.eye(3)
    start, end = pair_colors(palette, colors[0], colors[1], segments[0], segments[1], pairs)
    np.testing.assert_array_equal(start, palette[[0, 0, 1]])
    np.testing.assert_array_equal(end, palette[[0, 0, 1]])
