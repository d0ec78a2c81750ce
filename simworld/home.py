"""The Home: a one-floor building of labelled rooms, walls, doors and furniture.

Every simworld component (laser, features, trajectories, occupancy, renderer) reads this
model and nothing else; procedural generation (:mod:`simworld.generate`), declarative scenes
(:mod:`simworld.scene`) and imported floor plans (:mod:`simworld.floorplans`) all produce it
through :func:`simworld.walls.build_home`, which derives the walls from the room polygons.

The model, in the map frame (REP-103: x forward/east, y left/north, z up; metres, radians):

* **Rooms** tile the home's *footprint* without overlap. A room's polygon is ``(N, 2)``,
  counter-clockwise, without the closing vertex; neighbouring rooms share edges, and those
  shared edges are wall centre lines. ``Room.id`` equals the room's index in ``Home.rooms``.
  A room that is not ``enterable`` (a glass-walled meeting room) is looked into, never entered.
* **Walls** are straight centre-line segments ``start -> end`` with a ``thickness`` (the solid
  spans ``thickness / 2`` to each side) and a ``height``. Each wall lies on the boundary between
  two rooms (``rooms = (a, b)``, with ``-1`` for the outside; ``a`` lies to the right of
  ``start -> end``, ``b`` to the left, on the side of ``Wall.normal``). ``glass`` walls let
  the camera see through; what the laser does with glass is the laser's setting
  (:class:`simworld.laser.LaserModel`). A wall holds ``openings``: intervals measured in metres
  along the wall from ``start``, each with a ``bottom`` and ``top`` height; a door is an opening
  from the floor, a window one with a sill. At height ``z`` the solid pieces of a wall are the
  intervals not covered by an opening with ``bottom <= z < top``.
* **Doors** join two rooms: centre ``position`` on the wall centre line, ``width`` and ``height``,
  the ``rooms`` it joins, the index of its ``wall`` and the unit ``normal`` of that wall
  (pointing from ``rooms[0]`` into ``rooms[1]``). Every door is also an opening of its wall.
  The doors define the **room graph** (networkx): one node per room, one edge per pair of rooms
  a door joins, edge attribute ``doors`` (door indices).
* **Furniture** is an oriented box standing on the floor: ``center`` ``(2,)``, ``size``
  ``(2,)`` = (length along the box's own x, width along its y), ``yaw`` and ``height``, its
  ``kind`` (``bed``, ``table``, ...) and the ``room_id`` it stands in.

Labels. The robot's ground-truth label per frame is the room whose polygon contains its
position (:meth:`Home.room_at`), and that room's category, except within
``TRANSITION_DISTANCE`` (0.4 m) of a door's opening segment (the line across the doorway from
jamb to jamb) where the category is ``"transition"``, as in the VPC data; the room id stays the
containing room (:meth:`Home.labels_at`).

Rendering seam. A renderer is any object with ``render(home, pose) -> RenderedFrame`` (see
:class:`simworld.sequence_writer.Renderer`); it receives this Home and one robot pose
``[x, y, yaw]`` and returns the RGB image and the fraction of pixels showing each room.
:func:`simworld.sequence_writer.write_sequence` calls it once per frame.

Everything here is a frozen dataclass (``eq=False``: compared by identity, since they hold
arrays). Arrays are read-only copies.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import networkx as nx
import numpy as np
import shapely
from shapely.geometry import Polygon

CATEGORIES: tuple[str, ...] = (
    "bedroom", "kitchen", "living_room", "bathroom", "dining_room", "corridor", "office",
    "lab", "printer_room", "meeting_room", "lobby",
)
"""Room categories simworld knows, in label order."""

TRANSITION = "transition"
"""Category of frames in a doorway."""

TRANSITION_DISTANCE = 0.4
"""Metres: a pose this close to a door's opening segment is labelled :data:`TRANSITION`."""

OUTSIDE = -1
"""Room id of points outside every room."""


def _frozen_array(values, shape_tail: tuple[int, ...] = ()) -> np.ndarray:
    array = np.array(values, dtype=float)
    if shape_tail and array.shape[-len(shape_tail):] != shape_tail:
        raise ValueError(f"expected an array of shape (..., {shape_tail}), got {array.shape}")
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class Room:
    """One room: ``id``, ``category``, counter-clockwise ``polygon`` ``(N, 2)`` metres."""

    id: int
    category: str
    polygon: np.ndarray
    name: str = ""
    enterable: bool = True

    def __post_init__(self):
        object.__setattr__(self, "polygon", _frozen_array(self.polygon, (2,)))

    @cached_property
    def shape(self) -> Polygon:
        """The polygon as a shapely geometry."""
        return Polygon(self.polygon)

    @property
    def area(self) -> float:
        """Square metres."""
        return float(self.shape.area)

    @property
    def centroid(self) -> np.ndarray:
        """``(2,)`` metres."""
        return np.array(self.shape.centroid.coords[0])


@dataclass(frozen=True, eq=False)
class Opening:
    """A gap in a wall: ``[start, end]`` metres along the wall, heights ``[bottom, top)``."""

    start: float
    end: float
    bottom: float = 0.0
    top: float = 2.0
    kind: str = "door"  # "door" or "window"

    def covers_height(self, z: float) -> bool:
        """Whether the opening is open at height ``z`` metres."""
        return self.bottom <= z < self.top


@dataclass(frozen=True, eq=False)
class Wall:
    """A straight wall between ``rooms[0]`` and ``rooms[1]`` (``-1`` = outside)."""

    start: np.ndarray
    end: np.ndarray
    thickness: float = 0.1
    height: float = 2.5
    glass: bool = False
    openings: tuple[Opening, ...] = ()
    rooms: tuple[int, int] = (OUTSIDE, OUTSIDE)

    def __post_init__(self):
        object.__setattr__(self, "start", _frozen_array(self.start, (2,)))
        object.__setattr__(self, "end", _frozen_array(self.end, (2,)))
        object.__setattr__(self, "openings", tuple(sorted(self.openings, key=lambda o: o.start)))

    @property
    def length(self) -> float:
        return float(np.hypot(*(self.end - self.start)))

    @property
    def direction(self) -> np.ndarray:
        """``(2,)`` unit vector from ``start`` to ``end``."""
        return (self.end - self.start) / self.length

    @property
    def normal(self) -> np.ndarray:
        """``(2,)`` unit vector to the left of ``direction``."""
        d = self.direction
        return np.array([-d[1], d[0]])

    def point_at(self, s: float) -> np.ndarray:
        """``(2,)`` point ``s`` metres along the wall from ``start``."""
        return self.start + s * self.direction

    def solid_intervals(self, z: float) -> list[tuple[float, float]]:
        """Intervals ``[(a, b), ...]`` metres along the wall that are solid at height ``z``."""
        if not 0.0 <= z < self.height:
            return []
        pieces, cursor = [], 0.0
        for opening in self.openings:
            if not opening.covers_height(z):
                continue
            if opening.start > cursor + 1e-9:
                pieces.append((cursor, opening.start))
            cursor = max(cursor, opening.end)
        if cursor < self.length - 1e-9:
            pieces.append((cursor, self.length))
        return pieces


@dataclass(frozen=True, eq=False)
class Door:
    """A door of ``width`` metres centred at ``position`` ``(2,)`` joining ``rooms``."""

    position: np.ndarray
    width: float
    rooms: tuple[int, int]
    wall: int
    normal: np.ndarray
    height: float = 2.0

    def __post_init__(self):
        object.__setattr__(self, "position", _frozen_array(self.position, (2,)))
        object.__setattr__(self, "normal", _frozen_array(self.normal, (2,)))

    @property
    def jambs(self) -> np.ndarray:
        """``(2, 2)``: the two ends of the opening segment across the doorway, metres."""
        along = np.array([self.normal[1], -self.normal[0]])
        half = 0.5 * self.width * along
        return np.stack([self.position - half, self.position + half])


FURNITURE_KINDS = (
    "armchair", "bathtub", "bed", "bench", "bookshelf", "cabinet", "chair", "coffee_table",
    "counter", "desk", "dining_table", "dresser", "fridge", "meeting_table", "monitor",
    "nightstand", "oven", "printer", "reception_desk", "shelf", "sideboard", "sink", "sofa",
    "stove", "table", "toilet", "tv_stand", "tv_unit", "wardrobe",
)
"""The kinds of furniture a home may hold (each has a mesh builder in
:mod:`simworld.render.furniture`)."""


@dataclass(frozen=True, eq=False)
class Furniture:
    """An oriented box on the floor: ``center`` ``(2,)``, ``size`` ``(2,)``, ``yaw``, ``height``."""

    kind: str
    center: np.ndarray
    size: np.ndarray
    yaw: float = 0.0
    height: float = 0.8
    room_id: int = OUTSIDE

    def __post_init__(self):
        object.__setattr__(self, "center", _frozen_array(self.center, (2,)))
        object.__setattr__(self, "size", _frozen_array(self.size, (2,)))

    @property
    def footprint(self) -> np.ndarray:
        """``(4, 2)`` corners, counter-clockwise, metres."""
        half = 0.5 * self.size
        local = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * half
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        return local @ np.array([[c, s], [-s, c]]) + self.center


@dataclass(frozen=True, eq=False)
class Home:
    """A home: rooms, walls, doors and furniture (see the module docstring).

    Attributes
    ----------
    rooms : tuple of Room
        Tiling the footprint; ``rooms[k].id == k``.
    walls : tuple of Wall
        Centre lines on the rooms' shared and outer edges, with their openings.
    doors : tuple of Door
        Each joins two rooms through an opening of one wall.
    furniture : tuple of Furniture
        Boxes standing on the floor.
    name : str
        What the home is called in outputs.
    source : str
        Where it came from (a scene file, a floor plan, a generator's seed).
    extra : dict
        Whatever its source adds (the generator's parameters, a floor plan's own fields).
    """

    rooms: tuple[Room, ...]
    walls: tuple[Wall, ...]
    doors: tuple[Door, ...]
    furniture: tuple[Furniture, ...] = ()
    name: str = "home"
    source: str = ""
    extra: dict = field(default_factory=dict)

    def __post_init__(self):
        for k, room in enumerate(self.rooms):
            if room.id != k:
                raise ValueError(f"rooms[{k}]: expected id {k}, got {room.id}")

    # -- shape -----------------------------------------------------------------------------
    @cached_property
    def footprint(self) -> Polygon:
        """The union of the room polygons (shapely)."""
        return shapely.union_all([room.shape for room in self.rooms])

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(x_min, y_min, x_max, y_max)`` metres of the footprint, walls included."""
        x0, y0, x1, y1 = self.footprint.bounds
        pad = max((w.thickness for w in self.walls), default=0.0) / 2
        return (x0 - pad, y0 - pad, x1 + pad, y1 + pad)

    @property
    def category_names(self) -> tuple[str, ...]:
        """Categories present, in :data:`CATEGORIES` order (unknown ones after, sorted)."""
        present = {room.category for room in self.rooms}
        known = [c for c in CATEGORIES if c in present]
        return tuple(known + sorted(present - set(CATEGORIES)))

    @cached_property
    def room_graph(self) -> nx.Graph:
        """Rooms as nodes (attribute ``category``), doors as edges (attribute ``doors``)."""
        graph = nx.Graph()
        for room in self.rooms:
            graph.add_node(room.id, category=room.category, enterable=room.enterable)
        for k, door in enumerate(self.doors):
            a, b = door.rooms
            if graph.has_edge(a, b):
                graph.edges[a, b]["doors"] = (*graph.edges[a, b]["doors"], k)
            else:
                graph.add_edge(a, b, doors=(k,))
        return graph

    # -- labels ----------------------------------------------------------------------------
    def room_at(self, xy) -> np.ndarray:
        """Room id containing each point ``(..., 2)`` metres -> ``(...)`` int, -1 outside.

        A point on an edge shared by two rooms goes to the lower id.
        """
        xy = np.asarray(xy, dtype=float)
        flat = xy.reshape(-1, 2)
        ids = np.full(len(flat), OUTSIDE, dtype=np.int64)
        for room in reversed(self.rooms):
            shapely.prepare(room.shape)  # idempotent; makes point queries fast
            inside = shapely.intersects_xy(room.shape, flat[:, 0], flat[:, 1])
            ids[inside] = room.id
        return ids.reshape(xy.shape[:-1])

    def door_distance(self, xy) -> np.ndarray:
        """Distance ``(...)`` metres from points ``(..., 2)`` to the nearest door opening."""
        xy = np.asarray(xy, dtype=float)
        flat = xy.reshape(-1, 2)
        if not self.doors:
            return np.full(xy.shape[:-1], np.inf)
        jambs = np.stack([door.jambs for door in self.doors])  # (D, 2, 2)
        a, b = jambs[:, 0], jambs[:, 1]
        ab = b - a
        rel = flat[:, None, :] - a[None]
        s = np.clip(np.einsum("ndk,dk->nd", rel, ab) / np.einsum("dk,dk->d", ab, ab), 0.0, 1.0)
        nearest = a[None] + s[..., None] * ab[None]
        distance = np.linalg.norm(flat[:, None, :] - nearest, axis=-1).min(axis=1)
        return distance.reshape(xy.shape[:-1])

    def labels_at(self, xy) -> tuple[np.ndarray, np.ndarray]:
        """Ground-truth labels of points ``(T, 2)``: room ids ``(T,)`` int and categories ``(T,)``.

        The category is ``"transition"`` within :data:`TRANSITION_DISTANCE` of a door and
        ``"outside"`` outside every room.
        """
        ids = self.room_at(xy)
        names = np.array([room.category for room in self.rooms] + ["outside"], dtype=object)
        categories = names[np.where(ids >= 0, ids, len(self.rooms))]
        categories[self.door_distance(xy) <= TRANSITION_DISTANCE] = TRANSITION
        return ids, categories

    # -- geometry for sensors --------------------------------------------------------------
    def wall_pieces(self, z: float = 0.3) -> list[tuple[np.ndarray, bool]]:
        """The solid parts of every wall at height ``z`` as rectangles.

        Returns
        -------
        list of (corners (4, 2) float, glass bool)
            Counter-clockwise corners in metres. Pieces that end at a wall end are extended
            by ``thickness / 2`` so that walls meeting at a corner close it.
        """
        pieces = []
        for wall in self.walls:
            n = wall.normal
            half = 0.5 * wall.thickness
            for a, b in wall.solid_intervals(z):
                a_ext = a - half if a == 0.0 else a
                b_ext = b + half if b >= wall.length else b
                p0, p1 = wall.point_at(a_ext), wall.point_at(b_ext)
                corners = np.stack([p0 - half * n, p1 - half * n, p1 + half * n, p0 + half * n])
                pieces.append((corners, wall.glass))
        return pieces

    def wall_segments(self, z: float = 0.3, *, faces: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """The solid parts of every wall at height ``z`` as line segments, for ray casting.

        Parameters
        ----------
        z : float
            Height in metres (the laser's mounting height).
        faces : bool
            With thickness, each solid piece becomes the four edges of its rectangle
            (:meth:`wall_pieces`); otherwise, or at zero thickness, its centre line.

        Returns
        -------
        segments : (S, 2, 2) float
            ``segments[k] = [[x0, y0], [x1, y1]]`` metres.
        glass : (S,) bool
            Whether segment ``k`` belongs to a glass wall.
        """
        segments, glass = [], []
        for wall in self.walls:
            for a, b in wall.solid_intervals(z):
                if faces and wall.thickness > 0:
                    continue
                segments.append((wall.point_at(a), wall.point_at(b)))
                glass.append(wall.glass)
        if faces:
            for corners, is_glass in self.wall_pieces(z):
                if np.allclose(corners[0], corners[3]):
                    continue  # zero thickness: the centre line is already in
                segments.extend((corners[i], corners[(i + 1) % 4]) for i in range(4))
                glass.extend([is_glass] * 4)
        return np.array(segments, dtype=float).reshape(-1, 2, 2), np.array(glass, dtype=bool)

    def furniture_segments(self, z: float = 0.3) -> np.ndarray:
        """Edges ``(S, 2, 2)`` metres of every piece of furniture taller than ``z``."""
        segments = []
        for item in self.furniture:
            if item.height > z:
                corners = item.footprint
                segments.extend((corners[i], corners[(i + 1) % 4]) for i in range(4))
        return np.array(segments, dtype=float).reshape(-1, 2, 2)

    def obstacle_segments(self, z: float = 0.3) -> tuple[np.ndarray, np.ndarray]:
        """Walls then furniture at height ``z``: segments ``(S, 2, 2)`` and glass flags ``(S,)``."""
        walls, glass = self.wall_segments(z)
        furniture = self.furniture_segments(z)
        return (np.concatenate([walls, furniture]),
                np.concatenate([glass, np.zeros(len(furniture), dtype=bool)]))

    def sided_obstacle_segments(self, z: float = 0.3) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`obstacle_segments` plus ``closed`` ``(S,)`` bool: the segment is an edge of a
        counter-clockwise wall-piece or furniture outline, so only its outer (right) side can
        be seen from outside the solid (ray casters may skip it from the inner side)."""
        walls, glass = self.wall_segments(z)
        furniture = self.furniture_segments(z)
        thin = sum(
            len(w.solid_intervals(z)) for w in self.walls if w.thickness == 0.0
        )  # centre lines come first in wall_segments
        closed = np.ones(len(walls) + len(furniture), dtype=bool)
        closed[:thin] = False
        return (np.concatenate([walls, furniture]),
                np.concatenate([glass, np.zeros(len(furniture), dtype=bool)]), closed)
