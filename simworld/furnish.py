"""Furniture per room category: boxes against walls or in the middle, never blocking the way.

Each category has a template of items (kind, size, height, placement). An item is tried at
random poses; it is kept only if it lies inside its room clear of the walls, overlaps no other
item, keeps every door's approach clear, and leaves the room's free space (shrunk by the
robot's radius) in one piece that still contains every door approach, so tours can always
pass.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import shapely
from shapely.geometry import Point, Polygon

from pliss.validation import as_generator
from simworld.home import Furniture, Home

# kind, (length, width) m, height m, placement ("wall": back against a wall, "centre")
TEMPLATES: dict[str, list[tuple[str, tuple[float, float], float, str]]] = {
    "bedroom": [("bed", (2.0, 1.5), 0.55, "wall"), ("wardrobe", (1.2, 0.6), 2.0, "wall"),
                ("nightstand", (0.45, 0.4), 0.5, "wall")],
    "kitchen": [("counter", (2.4, 0.6), 0.9, "wall"), ("fridge", (0.7, 0.7), 1.8, "wall"),
                ("table", (1.2, 0.8), 0.75, "centre")],
    "living_room": [("sofa", (2.0, 0.9), 0.8, "wall"), ("tv_stand", (1.6, 0.45), 0.6, "wall"),
                    ("coffee_table", (1.0, 0.6), 0.45, "centre"),
                    ("armchair", (0.9, 0.9), 0.8, "wall")],
    "bathroom": [("bathtub", (1.7, 0.75), 0.55, "wall"), ("toilet", (0.7, 0.45), 0.8, "wall"),
                 ("sink", (0.6, 0.45), 0.85, "wall")],
    "dining_room": [("dining_table", (1.8, 0.9), 0.75, "centre"),
                    ("sideboard", (1.6, 0.5), 0.9, "wall")],
    "corridor": [("shelf", (1.0, 0.35), 1.8, "wall")],
    "office": [("desk", (1.4, 0.7), 0.75, "wall"), ("bookshelf", (1.0, 0.4), 1.9, "wall"),
               ("cabinet", (0.8, 0.5), 1.1, "wall")],
    "lab": [("bench", (2.4, 0.8), 0.9, "wall"), ("bench", (2.4, 0.8), 0.9, "wall"),
            ("shelf", (1.2, 0.5), 2.0, "wall"), ("desk", (1.4, 0.7), 0.75, "wall")],
    "printer_room": [("printer", (1.0, 0.7), 1.1, "wall"), ("cabinet", (1.0, 0.5), 1.2, "wall")],
    "meeting_room": [("meeting_table", (2.4, 1.1), 0.75, "centre")],
    "lobby": [("sofa", (2.0, 0.9), 0.8, "wall"), ("reception_desk", (1.8, 0.7), 1.1, "wall")],
}

ROBOT_RADIUS = 0.3
"""Metres of clearance kept free for tours (robot radius plus margin)."""
DOOR_CLEARANCE = 1.0
"""Metres kept free in front of each door."""


def _box(center, size, yaw) -> Polygon:
    return Polygon(Furniture("box", center, size, yaw).footprint)


def _wall_pose(room: Polygon, size, rng, gap: float) -> tuple[np.ndarray, float] | None:
    ring = np.asarray(room.exterior.coords)[:-1]
    lengths = np.linalg.norm(np.roll(ring, -1, axis=0) - ring, axis=1)
    usable = np.flatnonzero(lengths > size[0] + 0.2)
    if not len(usable):
        return None
    k = rng.choice(usable, p=lengths[usable] / lengths[usable].sum())
    a, b = ring[k], ring[(k + 1) % len(ring)]
    d = (b - a) / lengths[k]
    inward = np.array([-d[1], d[0]])  # rooms are counter-clockwise: interior on the left
    s = rng.uniform(size[0] / 2 + 0.1, lengths[k] - size[0] / 2 - 0.1)
    center = a + s * d + (gap + size[1] / 2) * inward
    return center, float(np.arctan2(d[1], d[0]))


def _free_space_ok(room: Polygon, boxes: list[Polygon], approaches: list[Point],
                   inset: float) -> bool:
    free = room.buffer(-(inset + ROBOT_RADIUS))
    if boxes:
        free = free.difference(shapely.union_all(boxes).buffer(ROBOT_RADIUS))
    if free.is_empty or free.geom_type != "Polygon":
        return False
    return all(free.buffer(0.05).contains(p) for p in approaches)


def furnish(home: Home, *, rng=None, tries: int = 25) -> Home:
    """A copy of ``home`` with furniture placed per room category (existing items kept).

    Parameters
    ----------
    home : Home
    rng : int or numpy.random.Generator, optional
        Seed.
    tries : int
        Random poses tried per item before it is left out (counted in
        ``home.extra["furniture_skipped"]``).
    """
    rng = as_generator(rng)
    inset = max((w.thickness for w in home.walls), default=0.0) / 2 + 0.02
    placed = list(home.furniture)
    skipped = 0
    for room in home.rooms:
        shape = room.shape
        doors = [d for d in home.doors if room.id in d.rooms]
        approaches, keep_out = [], []
        for door in doors:
            side = 1.0 if door.rooms[1] == room.id else -1.0
            approach = door.position + side * 0.6 * door.normal
            approaches.append(Point(approach))
            keep_out.append(Point(door.position + side * 0.5 * door.normal).buffer(DOOR_CLEARANCE))
        boxes = [_box(f.center, f.size, f.yaw) for f in placed if f.room_id == room.id]
        inner = shape.buffer(-inset)
        for kind, size, height, placement in TEMPLATES.get(room.category, []):
            for _ in range(tries):
                if placement == "wall":
                    pose = _wall_pose(shape, size, rng, inset + 0.01)
                    if pose is None:
                        continue
                    center, yaw = pose
                else:
                    center = np.array(room.centroid) + rng.normal(0, 0.3, size=2)
                    yaw = float(rng.choice([0.0, np.pi / 2]))
                box = _box(center, size, yaw)
                if (not inner.contains(box) or any(box.intersects(k) for k in keep_out)
                        or any(box.buffer(0.05).intersects(b) for b in boxes)
                        or not _free_space_ok(shape, [*boxes, box], approaches, inset)):
                    continue
                boxes.append(box)
                placed.append(Furniture(kind, center, size, yaw, height, room.id))
                break
            else:
                skipped += 1
    extra = {**home.extra, "furniture_skipped": home.extra.get("furniture_skipped", 0) + skipped}
    return replace(home, furniture=tuple(placed), extra=extra)
