"""Declarative homes: ``scenes/*.yaml`` files, validated field by field.

A scene file::

    name: albert_b_lab                 # optional, defaults to the file's stem
    wall_thickness: 0.15               # metres (optional, 0.1)
    wall_height: 2.8                   # metres (optional, 2.5)
    furnish: true                      # add furniture per category (optional, true)
    seed: 0                            # seed of that furniture (optional, 0)
    rooms:                             # rooms tile the footprint; ids follow this order
      - name: lab_1                    # unique, used by doors and furniture
        category: lab
        polygon: [[0, 0], [8, 0], [8, 6], [0, 6]]   # metres, either orientation
        enterable: true                # optional; false: looked into, never entered
        glass: false                   # optional; true: its walls to other rooms are glass
    doors:
      - between: [lab_1, corridor]     # the two rooms (checked against the wall)
        at: [4.0, 6.0]                 # centre, on their shared wall
        width: 1.0                     # optional, 0.9
    windows:                           # optional, on outside walls
      - at: [4.0, 0.0]
        width: 1.5
        sill: 0.9
        top: 2.1
    furniture:                         # optional, placed as given
      - kind: bench
        center: [2.0, 1.0]
        size: [2.4, 0.8]
        yaw: 0.0
        height: 0.9

Every error names the file and the field (``rooms[2].polygon``) and says what was expected.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import yaml

from pliss.errors import PlissInputError
from pliss.io.text import brief, read_text, yaml_problem
from pliss.places.frames import NEW_PLACE_PREFIX, ROOM_LABEL_PREFIX, TRANSITION
from simworld.furnish import furnish
from simworld.home import FURNITURE_KINDS, Furniture, Home
from simworld.walls import DoorSpec, RoomSpec, WindowSpec, build_home

SCENES_DIR = Path(__file__).resolve().parent / "scenes"
_TOP = {"name", "wall_thickness", "wall_height", "furnish", "seed", "rooms", "doors", "windows",
        "furniture", "description"}


class _Fields:
    """Typed access to a mapping whose errors name the file and the field path."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, field: str, expected: str, got) -> PlissInputError:
        return PlissInputError(f"{field}: expected {expected}, got {brief(got)}",
                               source=self.source)

    def mapping(self, value, field: str, allowed: set[str], required: tuple[str, ...] = ()):
        if not isinstance(value, dict):
            raise self.fail(field, "a mapping", value)
        unknown = sorted(set(value) - allowed)
        if unknown:
            raise self.fail(field, f"only the keys {sorted(allowed)}", f"unknown key(s) {unknown}")
        for key in required:
            if key not in value:
                raise PlissInputError(f"{field}: missing required key {key!r}", source=self.source)
        return value

    def number(self, value, field: str, *, positive: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
            raise self.fail(field, "a number", value)
        if positive and value <= 0:
            raise self.fail(field, "a number > 0", value)
        return float(value)

    def boolean(self, value, field: str) -> bool:
        if not isinstance(value, bool):
            raise self.fail(field, "true or false", value)
        return value

    def text(self, value, field: str) -> str:
        if not isinstance(value, str) or not value:
            raise self.fail(field, "a non-empty string", value)
        return value

    def points(self, value, field: str, n: int | None = None) -> np.ndarray:
        shape = "[x, y]" if n == 1 else "a list of [x, y] points"
        try:
            array = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise self.fail(field, shape, value) from None
        if n == 1:
            if array.shape != (2,) or not np.isfinite(array).all():
                raise self.fail(field, shape, value)
            return array
        if array.ndim != 2 or array.shape[1] != 2 or len(array) < 3 or not np.isfinite(array).all():
            raise self.fail(field, "a list of at least 3 [x, y] points", value)
        return array

    def sequence(self, value, field: str) -> list:
        if value is None:
            return []
        if not isinstance(value, list):
            raise self.fail(field, "a list", value)
        return value


MIN_WALL_HEIGHT, MAX_WALL_HEIGHT = 1.0, 10.0
"""Walls a scene may give, m (lower ones left no room for the features drawn on them)."""
RESERVED_CATEGORIES = (TRANSITION, "outside")  # "outside": Home.category_grid's beyond rooms
RESERVED_PREFIXES = (NEW_PLACE_PREFIX, ROOM_LABEL_PREFIX)


def parse_scene(data, source: str) -> Home:
    """Build a Home from a parsed scene mapping; ``source`` names the file in errors."""
    f = _Fields(source)
    data = f.mapping(data, "scene", _TOP, ("rooms",))
    name = f.text(data.get("name", Path(source).stem), "name")
    thickness = f.number(data.get("wall_thickness", 0.1), "wall_thickness", positive=True)
    height = f.number(data.get("wall_height", 2.5), "wall_height", positive=True)
    if not MIN_WALL_HEIGHT <= height <= MAX_WALL_HEIGHT:
        raise f.fail("wall_height", f"metres in [{MIN_WALL_HEIGHT}, {MAX_WALL_HEIGHT}]", height)
    rooms, index = [], {}
    for k, item in enumerate(f.sequence(data["rooms"], "rooms")):
        field = f"rooms[{k}]"
        item = f.mapping(item, field, {"name", "category", "polygon", "enterable", "glass"},
                         ("category", "polygon"))
        room_name = f.text(item.get("name", f"room_{k}"), f"{field}.name")
        if room_name in index:
            raise f.fail(f"{field}.name", "a name no other room has", room_name)
        index[room_name] = k
        category = f.text(item["category"], f"{field}.category")
        if category in RESERVED_CATEGORIES or category.startswith(RESERVED_PREFIXES):
            raise f.fail(f"{field}.category", "a room category (transition and outside name "
                         "the frames between and outside rooms, new-N and room-N the labels "
                         "runs give)", category)
        rooms.append(RoomSpec(
            category,
            f.points(item["polygon"], f"{field}.polygon"), room_name,
            f.boolean(item.get("enterable", True), f"{field}.enterable"),
            f.boolean(item.get("glass", False), f"{field}.glass")))
    doors = []
    for k, item in enumerate(f.sequence(data.get("doors"), "doors")):
        field = f"doors[{k}]"
        item = f.mapping(item, field, {"between", "at", "width", "height"}, ("at",))
        pair = None
        if "between" in item:
            between = item["between"]
            if not (isinstance(between, list) and len(between) == 2):
                raise f.fail(f"{field}.between", "two room names", between)
            for room_name in between:
                if room_name not in index:
                    raise f.fail(f"{field}.between", f"names of rooms among {sorted(index)}",
                                 room_name)
            pair = (index[between[0]], index[between[1]])
        door_height = f.number(item.get("height", min(2.0, height)), f"{field}.height",
                               positive=True)
        if door_height > height:
            raise f.fail(f"{field}.height", f"at most the wall_height {height}", door_height)
        doors.append(DoorSpec(
            f.points(item["at"], f"{field}.at", 1),
            f.number(item.get("width", 0.9), f"{field}.width", positive=True), pair,
            door_height, label=" - ".join(item.get("between", []))))
    windows = []
    for k, item in enumerate(f.sequence(data.get("windows"), "windows")):
        field = f"windows[{k}]"
        item = f.mapping(item, field, {"at", "width", "sill", "top"}, ("at",))
        sill = f.number(item.get("sill", 0.9), f"{field}.sill")
        top = f.number(item.get("top", min(2.1, height)), f"{field}.top", positive=True)
        if not 0.0 <= sill < top <= height:
            raise f.fail(f"{field}.sill/top", f"0 <= sill < top <= the wall_height {height}",
                         [sill, top])
        windows.append(WindowSpec(
            f.points(item["at"], f"{field}.at", 1),
            f.number(item.get("width", 1.2), f"{field}.width", positive=True), sill, top))
    furniture = []
    for k, item in enumerate(f.sequence(data.get("furniture"), "furniture")):
        field = f"furniture[{k}]"
        item = f.mapping(item, field, {"kind", "center", "size", "yaw", "height"},
                         ("kind", "center", "size"))
        size = f.points(item["size"], f"{field}.size", 1)
        if (size <= 0).any():
            raise f.fail(f"{field}.size", "two lengths > 0", item["size"])
        if item["kind"] not in FURNITURE_KINDS:
            raise f.fail(f"{field}.kind", f"one of {', '.join(FURNITURE_KINDS)}", item["kind"])
        furniture.append(Furniture(
            f.text(item["kind"], f"{field}.kind"), f.points(item["center"], f"{field}.center", 1),
            size, f.number(item.get("yaw", 0.0), f"{field}.yaw"),
            f.number(item.get("height", 0.8), f"{field}.height", positive=True)))
    home = build_home(rooms, doors, furniture=furniture, windows=windows,
                      wall_thickness=thickness, wall_height=height, name=name, source=source)
    if f.boolean(data.get("furnish", True), "furnish"):
        seed = data.get("seed", 0)
        if isinstance(seed, bool) or not isinstance(seed, int):
            raise f.fail("seed", "an integer", seed)
        home = furnish(home, rng=seed)
    return home


def load_scene(path: str | os.PathLike) -> Home:
    """Read and validate a scene file (see the module docstring).

    A bare name (``"albert_b_lab"``) finds a scene shipped in ``simworld/scenes``.
    """
    path = Path(path)
    if not path.exists() and (SCENES_DIR / f"{path.name}.yaml").exists():
        path = SCENES_DIR / f"{path.name}.yaml"
    if not path.exists():
        raise PlissInputError(f"no such scene file, nor a shipped scene of that name (shipped: "
                              f"{', '.join(list_scenes())})", source=str(path))
    text = read_text(path)
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise PlissInputError(f"malformed YAML {yaml_problem(exc)}", source=str(path)) from None
    return parse_scene(data, str(path))


def list_scenes() -> list[str]:
    """Names of the scenes shipped with simworld."""
    return sorted(p.stem for p in SCENES_DIR.glob("*.yaml"))
