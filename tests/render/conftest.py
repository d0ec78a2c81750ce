"""Shared fixtures of the rendering tests: a GL backend (or a clear skip) and tiny homes."""

from __future__ import annotations

import numpy as np
import pytest

from pliss.io.sequence import CameraInfo, Mount
from simworld.render.platform import BackendUnavailableError, select_backend
from simworld.walls import DoorSpec, RoomSpec, build_home


@pytest.fixture(scope="session")
def gl_backend() -> str:
    """The backend this test process renders with; skips the test when none works."""
    try:
        return select_backend("auto")
    except BackendUnavailableError as exc:
        pytest.skip(f"no offscreen GL backend: {exc}")


@pytest.fixture
def small_camera() -> CameraInfo:
    """80x60 pixels, 65 degrees, 1.2 m up, pitched 0.1 rad down."""
    return CameraInfo(width=80, height=60, hfov=float(np.deg2rad(65.0)),
                      mount=Mount(z=1.2, pitch=0.1))


def box_home(width: float = 4.0, depth: float = 3.0):
    """One empty room ``[0, width] x [0, depth]``, walls 0.1 m thick and 2.5 m high."""
    polygon = [(0, 0), (width, 0), (width, depth), (0, depth)]
    return build_home([RoomSpec("bedroom", np.array(polygon, dtype=float))], [])


def two_room_home(*, glass: bool = False):
    """Rooms 0 = [0, 4] x [0, 3] and 1 = [4, 8] x [0, 3] joined by a door at (4, 1.5), or by
    a glass wall with a door at (4, 2.4)."""
    rooms = [RoomSpec("office", np.array([(0, 0), (4, 0), (4, 3), (0, 3)], dtype=float)),
             RoomSpec("meeting_room", np.array([(4, 0), (8, 0), (8, 3), (4, 3)], dtype=float))]
    if glass:  # a glass wall with a door near its end at y = 2.4
        return build_home(rooms, [DoorSpec(np.array([4.0, 2.4]), width=0.8)], glass_pairs=[(0, 1)])
    return build_home(rooms, [DoorSpec(np.array([4.0, 1.5]), width=1.0)])
