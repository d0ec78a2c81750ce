"""Video files through OpenCV: frames with a stride, timestamps from the container or a CSV.

Frames are grabbed one at a time; skipped ones (the stride) are grabbed but not decoded.
A frame's time is the container's presentation time (``CAP_PROP_POS_MSEC``), in seconds;
where a container gives none (a time that does not increase), frame index / frame rate is used
and counted in the import notes. A ``frame,t`` CSV (frame numbers from 0, the camera's own
times) replaces them.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np

from pliss.errors import PlissInputError
from pliss.io.images import read_timestamps_csv
from pliss.io.recording import FrameItem, ScanSpool, Tracks


class VideoRecording:
    """A video file opened for import.

    Parameters
    ----------
    path : path-like
        Any container and codec the OpenCV build reads (FFmpeg backend).
    timestamps : path-like, optional
        ``frame,t`` CSV: each frame's time in seconds (frames counted from 0), as a camera's
        log gives them; every frame imported needs one.
    """

    def __init__(self, path: str | os.PathLike, timestamps: str | os.PathLike | None = None):
        self.path = Path(path)
        self.name = str(self.path)
        if not self.path.is_file():
            raise PlissInputError("no such video file", source=self.name)
        self._timestamps = None if timestamps is None else str(timestamps)
        self._times = None if timestamps is None else _frame_times(timestamps)
        capture = self._open()
        count = int(capture.get(cv2.CAP_PROP_FRAME_COUNT))
        self.fps = float(capture.get(cv2.CAP_PROP_FPS))
        capture.release()
        self.has_images = True
        self.expected_frames = count if count > 0 else None
        self.tracks = Tracks()

    def _open(self) -> cv2.VideoCapture:
        capture = cv2.VideoCapture(str(self.path))
        if not capture.isOpened():
            raise PlissInputError("OpenCV cannot open this video (unknown container or codec)",
                                  source=self.name)
        return capture

    def read(self, spool: ScanSpool, stride: int) -> Iterator[FrameItem]:
        """Grab every frame, decode every ``stride``-th (a video has no scans)."""
        self.tracks = Tracks()
        capture = self._open()
        previous, guessed = -np.inf, 0
        try:
            index = 0
            while capture.grab():
                if index % stride == 0:
                    t = capture.get(cv2.CAP_PROP_POS_MSEC) / 1000.0
                    if self._times is not None:
                        if index not in self._times:
                            raise PlissInputError(f"no row for frame {index} of the video",
                                                  source=self._timestamps)
                        t = self._times[index]
                    elif t <= previous and self.fps > 0:  # the container gave no usable time
                        t, guessed = index / self.fps, guessed + 1
                    previous = t
                    ok, bgr = capture.retrieve()
                    if ok and bgr is not None:
                        image = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
                        yield FrameItem(t, image, str(index), "", index)
                    else:
                        yield FrameItem(t, None, str(index), "video frame failed to decode",
                                        index)
                index += 1
        finally:
            capture.release()
            if guessed:
                self.tracks.notes.append(f"{guessed} frame(s) without a container timestamp: "
                                         f"frame index / {self.fps:g} fps used")
            unused = [k for k in (self._times or {}) if k >= index]
            if unused:
                self.tracks.notes.append(f"{len(unused)} row(s) of {self._timestamps} name "
                                         f"frames the video does not have (it has {index})")


def _frame_times(path) -> dict[int, float]:
    """A ``frame,t`` CSV as frame number -> seconds (``0001`` is frame 1)."""
    table = read_timestamps_csv(path, key="frame")
    bad = next((key for key in table if not key.isdigit()), None)
    if bad is not None:
        raise PlissInputError(f"column 'frame': expected frame numbers from 0, got {bad!r}",
                              source=str(path))
    return {int(key): t for key, t in table.items()}
