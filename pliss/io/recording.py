"""What every recording reader hands the importer: a small protocol and its value types.

A reader is read in one streaming pass: :meth:`Recording.read` yields the images one at a
time while it files everything small on the way (poses and mounts in :attr:`Recording.tracks`,
laser scans in a :class:`ScanSpool` on disk). Nothing holds a whole recording in memory.
"""

from __future__ import annotations

from array import array
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import numpy as np

from pliss.errors import PlissInputError
from pliss.io.sequence import LaserInfo, Mount


@dataclass(frozen=True)
class PoseTrack:
    """Timed robot poses from odometry, a pose topic, a laser log or a trajectory file.

    Attributes
    ----------
    times : (N,) float
        Seconds.
    poses : (N, 3) float
        ``[x m, y m, yaw rad]`` in the map (or odometry) frame, REP-103.
    """

    times: np.ndarray
    poses: np.ndarray

    def __len__(self) -> int:
        return len(self.times)


@dataclass(frozen=True)
class FrameItem:
    """One image of the recording, in source order.

    Attributes
    ----------
    t : float
        Timestamp in seconds.
    image : (H, W, 3) uint8 RGB or None
        ``None`` when the image could not be decoded; ``skip_reason`` says why.
    key : str
        The image's name in its source (file name; the message or frame index otherwise).
    skip_reason : str
        Empty for a good image.
    index : int
        Position in the source stream, 0-based, before any stride or skip.
    """

    t: float
    image: np.ndarray | None
    key: str = ""
    skip_reason: str = ""
    index: int = -1


@dataclass
class Tracks:
    """What a reader found besides images (mutable while the reader fills it)."""

    poses: PoseTrack | None = None
    laser: LaserInfo | None = None
    camera_mount: Mount | None = None
    hfov: float | None = None  # radians, when the recording says
    skipped: Counter = field(default_factory=Counter)  # reason -> count
    notes: list[str] = field(default_factory=list)


class Recording(Protocol):
    """The reader protocol the importer consumes."""

    name: str
    has_images: bool
    expected_frames: int | None  # for the progress bar; None when unknown
    tracks: Tracks  # complete once read() is exhausted

    def read(self, spool: ScanSpool, stride: int) -> Iterator[FrameItem]:
        """Yield every ``stride``-th image; append scans to ``spool``; fill ``tracks``."""
        ...


class ScanSpool:
    """Laser scans appended to a raw float32 file as they are read; memory stays flat.

    Parameters
    ----------
    folder : path-like
        A scratch folder (removed by its owner).
    """

    def __init__(self, folder: str | Path):
        self.path = Path(folder) / "scans.f32"
        self._handle = self.path.open("wb")
        self._times = array("d")  # 8 bytes per scan
        self.n_beams: int | None = None

    def append(self, t: float, ranges: np.ndarray, *, source: str) -> None:
        """Append one scan ``ranges`` ``(B,)`` metres taken at ``t`` seconds."""
        ranges = np.asarray(ranges, dtype=np.float32).ravel()
        if self.n_beams is None:
            self.n_beams = len(ranges)
        elif len(ranges) != self.n_beams:
            raise PlissInputError(
                f"scan at t={t:.6f}: expected {self.n_beams} beams like the first scan, got "
                f"{len(ranges)}", source=source)
        self._handle.write(ranges.tobytes())
        self._times.append(float(t))

    def __len__(self) -> int:
        return len(self._times)

    @property
    def times(self) -> np.ndarray:
        """``(S,)`` scan timestamps in seconds, in the order appended."""
        return np.frombuffer(self._times, dtype=float).copy()

    def ranges(self) -> np.ndarray:
        """``(S, B)`` float32 read-only memory map of every appended scan."""
        self._handle.flush()
        if not self._times:
            return np.zeros((0, self.n_beams or 0), dtype=np.float32)
        return np.memmap(self.path, dtype=np.float32, mode="r", shape=(len(self), self.n_beams))

    def close(self) -> None:
        self._handle.close()
