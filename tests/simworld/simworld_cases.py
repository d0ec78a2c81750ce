"""Small homes with hand-checkable geometry, shared by the simworld tests."""

from __future__ import annotations

import numpy as np

from simworld.home import Furniture
from simworld.walls import DoorSpec, RoomSpec, build_home


def box_home(width: float = 4.0, depth: float = 3.0, *, thickness: float = 0.0, furniture=()):
    """One rectangular room ``[0, width] x [0, depth]`` (two rooms need a door; one needs none)."""
    room = RoomSpec("bedroom", np.array([[0, 0], [width, 0], [width, depth], [0, depth]]))
    return build_home([room], [], furniture=furniture, wall_thickness=thickness, name="box")


def two_rooms(*, door: bool = True, glass: bool = False, thickness: float = 0.1, door_width=0.9):
    """Rooms ``[0, 4] x [0, 3]`` (bedroom) and ``[4, 8] x [0, 3]`` (kitchen); door at (4, 1.5)."""
    a = RoomSpec("bedroom", np.array([[0, 0], [4, 0], [4, 3], [0, 3]]), "left")
    b = RoomSpec("kitchen", np.array([[4, 0], [8, 0], [8, 3], [4, 3]]), "right", glass=glass)
    doors = [DoorSpec(np.array([4.0, 1.5]), door_width)] if door else []
    c = RoomSpec("corridor", np.array([[0, 3], [8, 3], [8, 4.5], [0, 4.5]]), "hall")
    doors += [DoorSpec(np.array([2.0, 3.0])), DoorSpec(np.array([6.0, 3.0]))]
    return build_home([a, b, c], doors, wall_thickness=thickness, name="two_rooms")


def table(center, size=(1.0, 0.6), height=0.75, yaw=0.0):
    return Furniture("table", np.asarray(center, float), np.asarray(size, float), yaw, height)
