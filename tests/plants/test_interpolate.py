"""Linear interpolation of point pairs and the frame schedule."""

import numpy as np
import pytest

from otmorph.plants.interpolate import PointPairs, frame_schedule, interpolate


def _pairs(rng, k=50):
    return PointPairs(
        rng.normal(size=(k, 3)),
        rng.normal(size=(k, 3)),
        np.zeros(k, dtype=np.int64),
        np.arange(k),
        np.arange(k),
        np.zeros(k, dtype=bool),
    )


def test_the_ends_are_exactly_the_two_clouds(rng):
    pairs = _pairs(rng)
    np.testing.assert_array_equal(interpolate(pairs, 0.0), pairs.start)
    np.testing.assert_array_equal(interpolate(pairs, 1.0), pairs.end)
    np.testing.assert_allclose(interpolate(pairs, 0.25), 0.75 * pairs.start + 0.25 * pairs.end)


def test_t_outside_the_interval_is_refused(rng):
    with pytest.raises(ValueError, match="t: expected a value in"):
        interpolate(_pairs(rng), 1.5)


def test_arrays_round_trip_and_concatenate(rng):
    first, second = _pairs(rng, 3), _pairs(rng, 4)
    both = PointPairs.concatenate([first, second])
    assert len(both) == 7
    again = PointPairs.from_arrays(both.arrays())
    for name, value in both.arrays().items():
        np.testing.assert_array_equal(getattr(again, name), value)
    assert len(PointPairs.concatenate([])) == 0


def test_frames_are_spaced_by_acquisition_time():
    frames = frame_schedule([0.0, 2.0, 3.0, 5.0], frames_per_time_unit=4)
    # 8 + 4 + 8 interval frames and one for the last scan
    assert len(frames) == 21
    assert [f.number for f in frames] == list(range(21))
    np.testing.assert_allclose(np.diff([f.time for f in frames]), 0.25)
    scan_frames = [f for f in frames if f.t == 0.0] + [frames[-1]]
    assert [f.time for f in scan_frames] == [0.0, 2.0, 3.0, 5.0]
    assert frames[-1].interval == 2 and frames[-1].t == 1.0


def test_a_short_interval_still_gets_a_frame():
    frames = frame_schedule([0.0, 0.01, 1.0], frames_per_time_unit=2)
    assert [f.interval for f in frames] == [0, 1, 1, 1]


def test_bad_schedules_are_refused():
    with pytest.raises(ValueError, match="times"):
        frame_schedule([0.0, 0.0], 4)
    with pytest.raises(ValueError, match="frames_per_time_unit"):
        frame_schedule([0.0, 1.0], 0)
