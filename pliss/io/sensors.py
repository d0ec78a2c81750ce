"""The sensors a Sequence describes: a camera, a planar laser, and their mounts on the robot.

Value types only (``sequence.json``'s ``camera`` and ``laser`` blocks, docs/dataset-format.md);
:mod:`pliss.io.sequence` reads them and re-exports them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Mount:
    """A sensor's pose on the robot (REP-103 base frame: x forward, y left, z up).

    Attributes
    ----------
    x, y, z : float
        Metres.
    yaw, pitch : float
        Radians; yaw CCW about z, pitch positive looking down.
    """

    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    yaw: float = 0.0
    pitch: float = 0.0


@dataclass(frozen=True)
class CameraInfo:
    """A pinhole camera: image size, horizontal field of view and mount.

    Attributes
    ----------
    width, height : int
        Pixels.
    hfov : float
        Horizontal field of view, radians.
    mount : Mount
        Its pose on the robot (the optical axis along the mount's yaw and pitch).
    """

    width: int
    height: int
    hfov: float  # radians
    mount: Mount = field(default_factory=Mount)

    @property
    def focal(self) -> float:
        """Focal length in pixels (square pixels)."""
        return 0.5 * self.width / np.tan(0.5 * self.hfov)

    @property
    def vfov(self) -> float:
        """Vertical field of view in radians."""
        return 2.0 * np.arctan(0.5 * self.height / self.focal)


@dataclass(frozen=True)
class LaserInfo:
    """A planar laser in the ``sensor_msgs/LaserScan`` convention.

    Attributes
    ----------
    angle_min, angle_increment : float
        Radians in the laser frame, counter-clockwise from its x axis.
    n_beams : int
    range_min, range_max : float
        Metres; readings outside are no return.
    mount : Mount
        Its pose on the robot.
    """

    angle_min: float
    angle_increment: float
    n_beams: int
    range_min: float
    range_max: float
    mount: Mount = field(default_factory=Mount)

    @property
    def angles(self) -> np.ndarray:
        """``(B,)`` beam angles in radians in the laser frame."""
        return self.angle_min + self.angle_increment * np.arange(self.n_beams)
