"""Synchronisation: poses interpolated to frame timestamps, scans matched by nearest time.

Pure array functions. Times are seconds; poses ``[x m, y m, yaw rad]``.
"""

from __future__ import annotations

import numpy as np

from pliss.io.recording import PoseTrack


def wrap_angle(angle: np.ndarray) -> np.ndarray:
    """Wrap radians into ``[-pi, pi)``; values already inside are returned unchanged."""
    angle = np.asarray(angle, dtype=float)
    inside = (angle >= -np.pi) & (angle < np.pi)
    wrapped = np.where(inside, angle, (angle + np.pi) % (2.0 * np.pi) - np.pi)
    # The modulo rounds a value just below -pi (or an odd multiple of pi) up to +pi.
    return np.where(wrapped >= np.pi, wrapped - 2.0 * np.pi, wrapped)


def yaw_from_quaternion(x: float, y: float, z: float, w: float) -> float:
    """Yaw (rotation about z, CCW, radians) of the quaternion ``(x, y, z, w)``."""
    return float(np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))


def sorted_track(track: PoseTrack) -> PoseTrack:
    """The track in time order (stable), keeping the last pose of duplicated timestamps."""
    order = np.argsort(track.times, kind="stable")
    times, poses = track.times[order], track.poses[order]
    keep = np.append(times[1:] != times[:-1], True) if len(times) else np.zeros(0, bool)
    return PoseTrack(times[keep], poses[keep])


class PoseInterpolator:
    """Poses at query times by linear interpolation, yaw unwrapped across +-pi.

    Parameters
    ----------
    track : PoseTrack
        Timed poses, any order (sorted once here).
    max_gap : float
        A query whose bracketing poses lie more than this many seconds apart gets no pose.
    """

    def __init__(self, track: PoseTrack, *, max_gap: float = np.inf):
        track = sorted_track(track)
        self.times = track.times
        self.poses = track.poses
        self.max_gap = float(max_gap)
        # Unwrapping makes a turn through +-pi interpolate the short way round.
        self._yaw = np.unwrap(track.poses[:, 2]) if len(track) else np.zeros(0)

    def __call__(self, query_times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return ``poses (M, 3)`` (``nan`` rows where none) and ``valid (M,)`` bool.

        A query equal to a track time gets that pose exactly (yaw wrapped into [-pi, pi));
        queries outside the track get none (no extrapolation).
        """
        query = np.atleast_1d(np.asarray(query_times, dtype=float))
        out = np.full((len(query), 3), np.nan)
        times = self.times
        if len(times) == 0 or len(query) == 0:
            return out, np.zeros(len(query), dtype=bool)
        right = np.clip(np.searchsorted(times, query, side="left"), 0, len(times) - 1)
        left = np.clip(right - 1, 0, len(times) - 1)
        exact = times[right] == query
        gap = times[right] - times[left]
        inside = (query >= times[0]) & (query <= times[-1])
        valid = inside & (exact | (gap <= self.max_gap))
        weight = np.where(gap > 0, (query - times[left]) / np.where(gap > 0, gap, 1.0), 0.0)
        columns = (self.poses[:, 0], self.poses[:, 1], self._yaw)
        for column, values in enumerate(columns):
            mixed = values[left] + weight * (values[right] - values[left])
            out[:, column] = np.where(exact, self.poses[right, column], mixed)
        out[:, 2] = wrap_angle(out[:, 2])  # unchanged when already in [-pi, pi)
        out[~valid] = np.nan
        return out, valid


def interpolate_poses(
    track: PoseTrack, query_times: np.ndarray, *, max_gap: float = np.inf
) -> tuple[np.ndarray, np.ndarray]:
    """One-shot :class:`PoseInterpolator`: ``(poses (M, 3), valid (M,))`` at ``query_times``."""
    return PoseInterpolator(track, max_gap=max_gap)(query_times)


class NearestMatcher:
    """Index of the nearest candidate time to each query, within a tolerance.

    Parameters
    ----------
    times : (S,) float
        Candidate timestamps (e.g. scans) in seconds, any order (sorted once here).
    tolerance : float
        Largest accepted ``|times[i] - query|`` in seconds. Ties go to the earlier candidate.
    """

    def __init__(self, times: np.ndarray, *, tolerance: float):
        times = np.asarray(times, dtype=float)
        self._order = np.argsort(times, kind="stable")
        self._sorted = times[self._order]
        self.tolerance = float(tolerance)

    def __call__(self, query_times: np.ndarray) -> np.ndarray:
        """``(M,)`` int indexes into the original ``times``; ``-1`` where none is close enough."""
        query = np.atleast_1d(np.asarray(query_times, dtype=float))
        ordered = self._sorted
        if len(ordered) == 0:
            return np.full(len(query), -1, dtype=np.int64)
        right = np.clip(np.searchsorted(ordered, query, side="left"), 0, len(ordered) - 1)
        left = np.clip(right - 1, 0, len(ordered) - 1)
        take_left = np.abs(query - ordered[left]) <= np.abs(ordered[right] - query)
        best = np.where(take_left, left, right)
        ok = np.abs(ordered[best] - query) <= self.tolerance
        return np.where(ok, self._order[best], -1).astype(np.int64)


def match_nearest(times: np.ndarray, query_times: np.ndarray, *, tolerance: float) -> np.ndarray:
    """One-shot :class:`NearestMatcher`: ``(M,)`` indexes into ``times``, ``-1`` for none."""
    return NearestMatcher(times, tolerance=tolerance)(query_times)


def median_rate(times: np.ndarray) -> float:
    """Frames per second from the median step of sorted ``times`` (0 when undefined)."""
    steps = np.diff(np.sort(np.asarray(times, dtype=float)))
    steps = steps[steps > 0]
    return float(1.0 / np.median(steps)) if len(steps) else 0.0
