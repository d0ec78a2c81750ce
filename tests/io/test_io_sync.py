"""Pose interpolation (yaw unwrapping), nearest-scan matching, quaternion yaw: by hand."""

from __future__ import annotations

import numpy as np
import pytest

from pliss.io.recording import PoseTrack
from pliss.io.sync import (
    interpolate_poses,
    match_nearest,
    median_rate,
    sorted_track,
    wrap_angle,
    yaw_from_quaternion,
)


def _track(times, poses):
    return PoseTrack(np.asarray(times, float), np.asarray(poses, float))


def test_exact_times_give_the_exact_pose_and_midpoints_are_linear():
    track = _track([0.0, 1.0, 3.0], [[0, 0, 0.1], [1.0, 2.0, 0.3], [3.0, 0.0, -0.1]])
    poses, valid = interpolate_poses(track, [0.0, 1.0, 3.0, 0.5, 2.0])
    assert valid.all()
    assert np.array_equal(poses[:3], track.poses)
    np.testing.assert_allclose(poses[3], [0.5, 1.0, 0.2], atol=1e-15)
    np.testing.assert_allclose(poses[4], [2.0, 1.0, 0.1], atol=1e-15)


def test_yaw_is_unwrapped_across_pi():
    track = _track([0.0, 1.0], [[0, 0, 3.0], [0, 0, -3.0]])  # a 0.283 rad CCW turn through pi
    poses, _ = interpolate_poses(track, [0.5, 0.25])
    assert abs(abs(poses[0, 2]) - np.pi) < 1e-12
    expected = wrap_angle(3.0 + 0.25 * (2 * np.pi - 6.0))
    assert poses[1, 2] == pytest.approx(expected, abs=1e-12)
    assert np.all((poses[:, 2] >= -np.pi) & (poses[:, 2] < np.pi))


def test_no_extrapolation_and_no_pose_across_long_gaps():
    track = _track([0.0, 1.0, 5.0], [[0, 0, 0], [1, 0, 0], [5, 0, 0]])
    poses, valid = interpolate_poses(track, [-0.1, 0.5, 3.0, 5.0, 5.1], max_gap=2.0)
    assert valid.tolist() == [False, True, False, True, False]
    assert np.isnan(poses[~valid]).all()


def test_unsorted_tracks_and_duplicates():
    track = _track([2.0, 0.0, 1.0, 1.0], [[2, 0, 0], [0, 0, 0], [9, 9, 9], [1, 0, 0]])
    ordered = sorted_track(track)
    assert ordered.times.tolist() == [0.0, 1.0, 2.0]
    assert ordered.poses[1].tolist() == [1, 0, 0]  # the last of a duplicated stamp wins
    poses, _ = interpolate_poses(track, [1.5])
    np.testing.assert_allclose(poses[0], [1.5, 0, 0])


def test_nearest_within_tolerance_and_ties_go_earlier():
    times = np.array([0.3, 0.0, 0.1])  # any order; indexes refer to it
    index = match_nearest(times, [0.0, 0.04, 0.05, 0.26, 0.5, -0.2], tolerance=0.05)
    assert index.tolist() == [1, 1, 1, 0, -1, -1]
    assert match_nearest(np.zeros(0), [1.0], tolerance=1.0).tolist() == [-1]


def test_quaternion_yaw_and_wrap():
    for yaw in (-3.0, -1.0, 0.0, 0.5, 3.1):
        assert yaw_from_quaternion(0, 0, np.sin(yaw / 2), np.cos(yaw / 2)) == pytest.approx(yaw)
    assert wrap_angle(np.pi) == pytest.approx(-np.pi)
    assert wrap_angle(0.25) == 0.25
    # Just below -pi the modulo rounds up to +pi, outside [-pi, pi).
    below = np.nextafter(-np.pi, -np.inf)
    assert (np.pi + below) % (2 * np.pi) - np.pi == np.pi
    assert -np.pi <= float(wrap_angle(below)) < np.pi
    assert float(wrap_angle(3 * np.pi)) == -np.pi


def test_written_yaw_lies_in_minus_pi_to_pi(tmp_path):
    from pliss.io.sequence import Sequence
    from pliss.io.sequence_writer import SequenceWriter

    with SequenceWriter(tmp_path / "seq", n_frames=3, frame_rate=1.0) as writer:
        writer.write_poses(np.arange(3.0), np.array([[0, 0, np.pi], [0, 0, 1.5 * np.pi],
                                                     [0, 0, 0.5]]))
    yaw = Sequence(tmp_path / "seq").poses[:, 2]
    np.testing.assert_allclose(yaw, [-np.pi, -0.5 * np.pi, 0.5])
    assert ((yaw >= -np.pi) & (yaw < np.pi)).all()
    assert median_rate([0.0, 0.1, 0.2, 0.3]) == pytest.approx(10.0)
    assert median_rate([1.0]) == 0.0


def test_poses_of_another_shape_are_named(tmp_path):
    from pliss.errors import PlissInputError
    from pliss.io.sequence_writer import SequenceWriter

    with pytest.raises(PlissInputError, match=r"poses: expected shape \(3, 3\) \[x, y, yaw\], "
                                              r"got \(3, 2\)"):
        with SequenceWriter(tmp_path / "seq", n_frames=3, frame_rate=1.0) as writer:
            writer.write_poses(np.arange(3.0), np.zeros((3, 2)))
    assert not (tmp_path / "seq").exists()
