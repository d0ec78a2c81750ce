"""Build a :class:`~simworld.home.Home` from room polygons and door positions.

Generators, scenes and floor-plan importers describe a home as rooms that tile a footprint
plus doors placed on the boundaries between rooms; this module derives the walls (every
boundary edge, split where another room's corner touches it and merged along straight runs),
places the doors and windows as openings, and checks the invariants every Home must meet:
valid simple polygons, no overlaps, doors on a wall two rooms share, and every room
reachable through doors. Errors are :class:`~pliss.errors.PlissInputError` naming the source
and the element.
"""

from __future__ import annotations

import itertools
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass

import networkx as nx
import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.validation import explain_validity

from pliss.errors import PlissInputError
from simworld.home import OUTSIDE, Door, Furniture, Home, Opening, Room, Wall

TOLERANCE = 1e-6
"""Metres: points closer than this are the same point."""


MIN_OPEN_PASSAGE = 0.3
"""Metres: with ``open_walls``, shorter boundary pieces between rooms stay solid walls."""


def cross2(a, b) -> float:
    """The z component of the cross product of two 2D vectors."""
    return float(a[0] * b[1] - a[1] * b[0])


@dataclass(frozen=True)
class RoomSpec:
    """A room before walls exist: category, polygon ``(N, 2)`` metres, optional flags."""

    category: str
    polygon: np.ndarray
    name: str = ""
    enterable: bool = True
    glass: bool = False  # its walls to other rooms are glass


@dataclass(frozen=True)
class DoorSpec:
    """A door centred at ``position`` ``(2,)`` metres on a shared wall, ``width`` metres.

    ``rooms`` (indices), when given, is checked against the rooms the wall separates.
    """

    position: np.ndarray
    width: float = 0.9
    rooms: tuple[int, int] | None = None
    height: float = 2.0
    label: str = ""


@dataclass(frozen=True)
class WindowSpec:
    """A window centred at ``position`` on an outside wall, ``width`` m, sill and top heights."""

    position: np.ndarray
    width: float = 1.2
    sill: float = 0.9
    top: float = 2.1


MAX_COORDINATE = 1e5
"""Metres from the origin a home may reach (100 km): beyond, its geometry loses the millimetres
that walls and doors are matched to."""
MAX_EXTENT = 200.0
"""Metres a home may span either way (its planning and map grids grow with the square)."""


def check_extent(points, what: str, source: str) -> None:
    """Refuse ``points`` ``(N, 2)`` metres beyond ``MAX_COORDINATE`` or spanning more than
    ``MAX_EXTENT``, naming ``what`` they are."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    if not len(points):
        return
    far = float(np.abs(points).max())
    if far > MAX_COORDINATE:
        raise PlissInputError(f"{what}: a coordinate of {far:.4g} m; expected at most "
                              f"{MAX_COORDINATE:g} m from the origin", source=source)
    span = points.max(axis=0) - points.min(axis=0)
    if span.max() > MAX_EXTENT:
        raise PlissInputError(f"{what}: spans {span[0]:.4g} x {span[1]:.4g} m; expected at "
                              f"most {MAX_EXTENT:g} m either way", source=source)


def _checked_polygon(spec: RoomSpec, index: int, source: str) -> np.ndarray:
    label = f"rooms[{index}]" + (f" ({spec.name})" if spec.name else "")
    points = np.asarray(spec.polygon, dtype=float)
    if points.ndim != 2 or points.shape[1] != 2 or len(points) < 3:
        raise PlissInputError(
            f"{label}.polygon: expected at least 3 [x, y] vertices, got shape {points.shape}",
            source=source,
        )
    if not np.isfinite(points).all():
        raise PlissInputError(f"{label}.polygon: expected finite coordinates", source=source)
    check_extent(points, f"{label}.polygon", source)
    if np.allclose(points[0], points[-1]):
        points = points[:-1]
    shape = Polygon(points)
    if not shape.is_valid:
        raise PlissInputError(
            f"{label}.polygon: not a simple polygon ({explain_validity(shape)})", source=source
        )
    if shape.area <= TOLERANCE:
        raise PlissInputError(f"{label}.polygon: zero area", source=source)
    return points[::-1].copy() if not shape.exterior.is_ccw else points.copy()


def _check_overlaps(rooms: list[Room], source: str) -> None:
    shapes = [room.shape for room in rooms]
    tree = shapely.STRtree(shapes)
    for i, j in zip(*tree.query(shapes, predicate="intersects"), strict=True):
        if i < j and shapes[i].intersection(shapes[j]).area > 1e-4:
            raise PlissInputError(
                f"rooms[{i}] ({rooms[i].name or rooms[i].category}) and rooms[{j}] "
                f"({rooms[j].name or rooms[j].category}) overlap by "
                f"{shapes[i].intersection(shapes[j]).area:.3f} m^2; rooms must tile the footprint",
                source=source,
            )


def _elementary_edges(rooms: list[Room]) -> dict[tuple, list[int]]:
    """Split every polygon edge at every vertex lying on it; map edge key -> room ids."""
    vertices = np.unique(np.concatenate([room.polygon for room in rooms]).round(9), axis=0)
    edges: dict[tuple, list[int]] = defaultdict(list)
    for room in rooms:
        ring = room.polygon
        for a, b in zip(ring, np.roll(ring, -1, axis=0), strict=True):
            ab = b - a
            length2 = float(ab @ ab)
            rel = vertices - a
            s = rel @ ab / length2
            off = np.abs(rel[:, 0] * ab[1] - rel[:, 1] * ab[0]) / np.sqrt(length2)
            on = (off < TOLERANCE) & (s > TOLERANCE) & (s < 1 - TOLERANCE)
            cuts = np.concatenate([[0.0], np.sort(s[on]), [1.0]])
            for s0, s1 in itertools.pairwise(cuts):
                p = tuple((a + s0 * ab).round(9))
                q = tuple((a + s1 * ab).round(9))
                edges[(p, q) if p < q else (q, p)].append(room.id)
    return edges


def _side_rooms(start, end, ids, rooms: list[Room]) -> tuple[int, int]:
    """(room to the right, room to the left) of ``start -> end`` among ``ids``."""
    mid = 0.5 * (np.asarray(start) + np.asarray(end))
    d = np.asarray(end) - np.asarray(start)
    normal = np.array([-d[1], d[0]]) / np.hypot(*d)
    right, left = OUTSIDE, OUTSIDE
    for rid in ids:
        probe = mid + 1e-4 * normal
        if rooms[rid].shape.contains(shapely.Point(probe)):
            left = rid
        else:
            right = rid
    return right, left


def _merge_runs(edges: dict[tuple, list[int]], rooms: list[Room]) -> list[tuple]:
    """Merge collinear touching elementary edges with the same two rooms into walls."""
    groups: dict[tuple, list] = defaultdict(list)
    for (p, q), ids in edges.items():
        if len(ids) > 2:
            raise PlissInputError(f"edge {p}-{q} is shared by rooms {ids}; rooms overlap")
        d = np.subtract(q, p)
        angle = np.arctan2(d[1], d[0]) % np.pi
        angle = 0.0 if angle > np.pi - 1e-9 else angle
        direction = np.array([np.cos(angle), np.sin(angle)])
        offset = float(cross2(direction, p))
        key = (tuple(sorted(ids)), round(angle, 6), round(offset, 6))
        s0, s1 = sorted((float(np.dot(direction, p)), float(np.dot(direction, q))))
        groups[key].append((s0, s1, direction, offset))
    walls = []
    for (ids, _, _), runs in sorted(groups.items(), key=lambda kv: str(kv[0])):
        runs.sort(key=lambda r: r[0])
        cur0, cur1, direction, offset = runs[0]
        normal = np.array([-direction[1], direction[0]])
        for s0, s1, _, _ in [*runs[1:], (np.inf, np.inf, None, None)]:
            if s0 - cur1 > TOLERANCE:
                start = (cur0 * direction + offset * normal).round(9) + 0.0
                end = (cur1 * direction + offset * normal).round(9) + 0.0
                walls.append((start, end, _side_rooms(start, end, ids, rooms)))
                cur0 = s0
            cur1 = max(cur1, s1)
    return walls


def derive_walls(room_specs: Sequence[RoomSpec], *, source: str = "") -> list[tuple]:
    """The walls of tiling rooms before doors: ``[(start (2,), end (2,), (right, left)), ...]``."""
    polygons = [_checked_polygon(spec, k, source) for k, spec in enumerate(room_specs)]
    rooms = [Room(k, spec.category, poly) for k, (spec, poly)
             in enumerate(zip(room_specs, polygons, strict=True))]
    _check_overlaps(rooms, source)
    return _merge_runs(_elementary_edges(rooms), rooms)


def build_home(
    room_specs: Sequence[RoomSpec],
    door_specs: Sequence[DoorSpec],
    *,
    furniture: Sequence[Furniture] = (),
    windows: Sequence[WindowSpec] = (),
    glass_pairs: Sequence[tuple[int, int]] = (),
    wall_thickness: float = 0.1,
    wall_height: float = 2.5,
    open_walls: bool = False,
    name: str = "home",
    source: str = "",
    extra: dict | None = None,
) -> Home:
    """Derive walls from tiling rooms, place doors and windows, and validate.

    Parameters
    ----------
    room_specs : sequence of RoomSpec
        Rooms; room ``k`` gets id ``k``.
    door_specs : sequence of DoorSpec
        Doors, each centred on a wall that two rooms share.
    furniture : sequence of Furniture
        Boxes; their ``room_id`` is set from the room containing their centre.
    windows : sequence of WindowSpec
        Windows on outside walls.
    glass_pairs : sequence of (int, int)
        Pairs of rooms whose shared walls are glass (besides rooms with ``glass=True``).
    wall_thickness, wall_height : float
        Metres.
    open_walls : bool
        Walls between two rooms are open passages (one opening over their whole length, a
        door at their middle), as in plans that give rooms but no inner walls; pieces shorter
        than ``MIN_OPEN_PASSAGE`` stay solid.
    name, source : str
        The home's name and where it came from (used in error messages).

    Raises
    ------
    PlissInputError
        Invalid polygon, overlapping rooms, a door or window not on a suitable wall, or a
        room that no door leads to.
    """
    source = source or name
    polygons = [_checked_polygon(spec, k, source) for k, spec in enumerate(room_specs)]
    rooms = [
        Room(k, spec.category, poly, spec.name or f"{spec.category}_{k}", spec.enterable)
        for k, (spec, poly) in enumerate(zip(room_specs, polygons, strict=True))
    ]
    if not rooms:
        raise PlissInputError("rooms: expected at least one room, got none", source=source)
    check_extent(np.concatenate(polygons), "rooms", source)
    _check_overlaps(rooms, source)
    glass_rooms = {k for k, spec in enumerate(room_specs) if spec.glass}
    glass_set = {tuple(sorted(p)) for p in glass_pairs}
    raw_walls = _merge_runs(_elementary_edges(rooms), rooms)
    openings: list[list[Opening]] = [[] for _ in raw_walls]
    doors: list[Door] = []

    def find_wall(position, label: str, want_inner: bool) -> tuple[int, float]:
        best, best_d, best_s = -1, np.inf, 0.0
        for k, (start, end, pair) in enumerate(raw_walls):
            if want_inner != (OUTSIDE not in pair):
                continue
            d = end - start
            length = np.hypot(*d)
            s = float(np.dot(position - start, d) / length)
            dist = abs(float(cross2(d / length, position - start)))
            if -TOLERANCE <= s <= length + TOLERANCE and dist < best_d:
                best, best_d, best_s = k, dist, s
        if best < 0 or best_d > 0.05:
            where = "a wall shared by two rooms" if want_inner else "an outside wall"
            raise PlissInputError(
                f"{label} at {np.round(position, 3).tolist()}: not on {where}"
                + (f" (nearest is {best_d:.3f} m away)" if best >= 0 else ""),
                source=source,
            )
        return best, best_s

    def fit(k: int, s: float, width: float, label: str) -> tuple[float, float]:
        start, end, _ = raw_walls[k]
        length = float(np.hypot(*(end - start)))
        a, b = s - width / 2, s + width / 2
        if a < -TOLERANCE or b > length + TOLERANCE:
            raise PlissInputError(
                f"{label}: width {width:.2f} m does not fit on the wall from "
                f"{np.round(start, 3).tolist()} to {np.round(end, 3).tolist()} "
                f"(length {length:.2f} m, centre at {s:.2f} m)",
                source=source,
            )
        return max(a, 0.0), min(b, length)

    if open_walls:
        door_specs = list(door_specs) + [
            DoorSpec(0.5 * (start + end), float(np.hypot(*(end - start))), height=wall_height)
            for start, end, pair in raw_walls
            if OUTSIDE not in pair and np.hypot(*(end - start)) >= MIN_OPEN_PASSAGE
        ]
    for k, spec in enumerate(door_specs):
        label = f"doors[{k}]" + (f" ({spec.label})" if spec.label else "")
        position = np.asarray(spec.position, dtype=float)
        if not (np.isfinite(position).all() and position.shape == (2,)):
            raise PlissInputError(f"{label}.position: expected [x, y], got {spec.position}",
                                  source=source)
        if not spec.width > 0:
            raise PlissInputError(f"{label}.width: expected > 0, got {spec.width}", source=source)
        w, s = find_wall(position, label, want_inner=True)
        pair = raw_walls[w][2]
        if spec.rooms is not None and set(spec.rooms) != set(pair):
            names = [rooms[r].name for r in pair]
            raise PlissInputError(
                f"{label}: said to join rooms {list(spec.rooms)} but its wall separates rooms "
                f"{list(pair)} {names}",
                source=source,
            )
        a, b = fit(w, s, spec.width, label)
        openings[w].append(Opening(a, b, 0.0, spec.height, "door"))
        start, end, _ = raw_walls[w]
        d = (end - start) / np.hypot(*(end - start))
        doors.append(Door(start + 0.5 * (a + b) * d, b - a, pair, w, np.array([-d[1], d[0]]),
                          spec.height))
    for k, spec in enumerate(windows):
        label = f"windows[{k}]"
        w, s = find_wall(np.asarray(spec.position, dtype=float), label, want_inner=False)
        a, b = fit(w, s, spec.width, label)
        openings[w].append(Opening(a, b, spec.sill, spec.top, "window"))
    walls = []
    for (start, end, pair), holes in zip(raw_walls, openings, strict=True):
        inner = OUTSIDE not in pair
        glass = inner and (bool(glass_rooms & set(pair)) or tuple(sorted(pair)) in glass_set)
        walls.append(Wall(start, end, wall_thickness, wall_height, glass, tuple(holes), pair))
    placed = []
    for k, item in enumerate(furniture):
        rid = -1
        for room in rooms:
            if room.shape.contains(shapely.Point(item.center)):
                rid = room.id
        if rid < 0:
            raise PlissInputError(
                f"furniture[{k}] ({item.kind}) at {np.round(item.center, 3).tolist()}: not inside "
                "any room", source=source)
        placed.append(Furniture(item.kind, item.center, item.size, item.yaw, item.height, rid))
    home = Home(tuple(rooms), tuple(walls), tuple(doors), tuple(placed), name, source,
                dict(extra or {}))
    check_reachable(home)
    return home


def check_reachable(home: Home) -> None:
    """Raise unless every room can be reached from every other through doors."""
    graph = home.room_graph
    if nx.is_connected(graph):
        return
    parts = sorted(nx.connected_components(graph), key=len, reverse=True)
    cut = sorted(set().union(*parts[1:]))
    names = [f"{home.rooms[r].name} ({home.rooms[r].category})" for r in cut]
    raise PlissInputError(
        f"rooms {cut} {names}: no door leads to them from the rest of the home",
        source=home.source or home.name,
    )
