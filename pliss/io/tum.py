"""TUM RGB-D trajectory files: ``timestamp tx ty tz qx qy qz qw`` per line, ``#`` comments.

Read into a planar :class:`~pliss.io.recording.PoseTrack` (x, y and the yaw of the quaternion);
written back with ``z = 0`` and a rotation about z only.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from pliss.errors import PlissInputError
from pliss.io.atomic import write_text
from pliss.io.recording import PoseTrack
from pliss.io.sync import wrap_angle, yaw_from_quaternion
from pliss.io.text import read_text


def read_tum(path: str | os.PathLike) -> PoseTrack:
    """Read a TUM trajectory; a malformed line raises naming its number.

    A timestamp given twice is kept once when its poses agree (to 1e-9) and refused, naming
    both lines, when they do not.
    """
    path = Path(path)
    lines = read_text(path).splitlines()
    times, poses, first_line = [], [], {}
    for number, line in enumerate(lines, start=1):
        text = line.strip()
        if not text or text.startswith("#"):
            continue
        fields = text.replace(",", " ").split()
        try:
            values = [float(v) for v in fields]
        except ValueError:
            values = []
        if len(values) != 8 or not np.all(np.isfinite(values)):
            raise PlissInputError(f"line {number}: expected 8 finite numbers "
                                  f"'timestamp tx ty tz qx qy qz qw', got {text[:80]!r}",
                                  source=str(path))
        t, x, y, _, qx, qy, qz, qw = values
        norm = float(np.linalg.norm([qx, qy, qz, qw]))
        if norm < 1e-9:
            raise PlissInputError(f"line {number}: the quaternion is zero, no orientation",
                                  source=str(path))
        pose = (x, y, yaw_from_quaternion(qx / norm, qy / norm, qz / norm, qw / norm))
        if t in first_line:
            earlier = poses[first_line[t][1]]
            turn = abs(float(wrap_angle(pose[2] - earlier[2])))
            if not (np.allclose(pose[:2], earlier[:2], rtol=0.0, atol=1e-9) and turn <= 1e-9):
                raise PlissInputError(f"line {number}: timestamp {t!r} has another pose on line "
                                      f"{first_line[t][0]}", source=str(path))
            continue
        first_line[t] = (number, len(poses))
        times.append(t)
        poses.append(pose)
    if not times:
        raise PlissInputError("the trajectory has no poses", source=str(path))
    return PoseTrack(np.asarray(times), np.asarray(poses).reshape(-1, 3))


def write_tum(path: str | os.PathLike, track: PoseTrack) -> None:
    """Write ``track`` as a TUM trajectory (atomic)."""
    rows = ["# timestamp tx ty tz qx qy qz qw"]
    for t, (x, y, yaw) in zip(track.times, track.poses, strict=True):
        values = (t, x, y, 0.0, 0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2))
        rows.append(" ".join(repr(float(v)) for v in values))
    write_text(path, "\n".join(rows) + "\n")
