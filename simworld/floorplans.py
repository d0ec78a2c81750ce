"""Real floor plans as Homes: the R2V vector annotations and HouseExpo JSON.

R2V (``x_min y_min x_max y_max category d1 d2`` per line, pixels, tab-separated). Wall rows
are segments; they are extended by ``snap`` pixels so near-miss joints close, noded, and
polygonised into faces. A face holding a room-label box takes its category (see
``R2V_CATEGORIES``); an unlabelled face of 2 m^2 or more becomes a ``corridor`` (the hall
R2V leaves unlabelled); smaller unlabelled faces merge into the neighbour they share most
wall with. Door rows become doors on the wall their centre lies on (doors on an outside wall,
the entrance, are counted, not placed). Icon rows of fixtures become furniture. The pixel
scale is not in the format: it is set so the median door is ``door_width`` (0.85 m) wide.
Rooms no door reaches are dropped and counted.

HouseExpo (``verts``: the outer contour in metres, ``room_category``: name -> boxes). The
contour is split into rooms by the boxes, the smallest box first so nested rooms win;
parts of the contour in no box merge into their longest-bordering room. HouseExpo draws no
inner walls between rooms, so those boundaries are open passages (``open_walls``).

Faces with holes are cut through each hole so every room is a simple polygon. What an import
dropped or merged is counted in ``home.extra["import_report"]``.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import networkx as nx
import numpy as np
import shapely
from shapely.geometry import LineString, MultiLineString, Polygon, box
from shapely.ops import split

from pliss.errors import PlissInputError
from pliss.io.text import JSON_ERRORS, read_text
from simworld.furnish import furnish
from simworld.home import Furniture, Home
from simworld.walls import DoorSpec, RoomSpec, build_home, check_extent, cross2, derive_walls

R2V_CATEGORIES = {
    "bedroom": "bedroom", "kitchen": "kitchen", "living_room": "living_room",
    "bathroom": "bathroom", "restroom": "bathroom", "washing_room": "bathroom",
    "corridor": "corridor", "closet": "closet", "balcony": "balcony", "PS": "utility",
}
R2V_FIXTURES = {"washing_basin": ("sink", 0.85), "cooking_counter": ("counter", 0.9),
                "bathtub": ("bathtub", 0.55), "toilet": ("toilet", 0.8)}
HOUSEEXPO_CATEGORIES = {
    "living_room": "living_room", "kitchen": "kitchen", "bedroom": "bedroom",
    "bathroom": "bathroom", "toilet": "bathroom", "dining_room": "dining_room",
    "hallway": "corridor", "corridor": "corridor", "aisle": "corridor", "office": "office",
    "study": "office", "room": "room", "storage": "storage", "lobby": "lobby",
}


def _simple_parts(geometry) -> list[Polygon]:
    """Polygons without holes covering ``geometry`` (holes cut through by vertical lines)."""
    parts = [g for g in getattr(geometry, "geoms", [geometry]) if g.geom_type == "Polygon"]
    out = []
    while parts:
        poly = parts.pop()
        if poly.area < 1e-6:
            continue
        if not poly.interiors:
            out.append(shapely.set_precision(poly, 1e-6))
            continue
        x = Polygon(poly.interiors[0]).centroid.x
        _, y0, _, y1 = poly.bounds
        pieces = split(poly, LineString([(x, y0 - 1), (x, y1 + 1)]))
        parts.extend(g for g in pieces.geoms if g.geom_type == "Polygon")
    return out


def _merge_small(regions: list[tuple[str, Polygon]], small: list[Polygon]):
    """Merge each of ``small`` into the region it shares the longest boundary with."""
    merged = 0
    for piece in small:
        shared = [piece.boundary.intersection(r.boundary).length for _, r in regions]
        if shared and max(shared) > 1e-6:
            k = int(np.argmax(shared))
            regions[k] = (regions[k][0], regions[k][1].union(piece))
            merged += 1
    return merged


def _room_specs(regions: list[tuple[str, Polygon]], report: dict) -> list[RoomSpec]:
    """Simple-polygon rooms from regions; parts too thin for a robot (under 0.5 m across)
    merge into the neighbour they share most boundary with."""
    parts = [(cat, p) for cat, geom in regions for p in _simple_parts(geom)]
    keep = [(c, p) for c, p in parts if not p.buffer(-0.25).is_empty]
    thin = [p for c, p in parts if p.buffer(-0.25).is_empty]
    merged = _merge_small(keep, thin)
    report["merged_thin_parts"] = merged
    report["dropped_thin_parts"] = len(thin) - merged
    return [RoomSpec(cat, np.asarray(p.exterior.coords)[:-1])
            for cat, geom in keep for p in _simple_parts(geom) if p.area > 1e-3]


def _r2v_rows(path: Path):
    rows = []
    for line_no, line in enumerate(read_text(path).splitlines(), 1):
        fields = line.strip().split()
        if not fields:
            continue
        if len(fields) < 5:
            raise PlissInputError(
                f"line {line_no}: expected 'x_min y_min x_max y_max category ...', got {line!r}",
                source=str(path))
        try:
            coords = [float(v) for v in fields[:4]]
        except ValueError:
            coords = [np.nan]
        if not np.isfinite(coords).all():
            raise PlissInputError(f"line {line_no}: expected four finite pixel coordinates, "
                                  f"got {fields[:4]}", source=str(path))
        rows.append((line_no, coords, fields[4]))
    return rows


def load_r2v(path: str | os.PathLike, *, door_width: float = 0.85, snap: float = 3.0,
             wall_thickness: float = 0.12) -> Home:
    """Import an R2V vector floor plan (see the module docstring)."""
    path = Path(path)
    rows = _r2v_rows(path)
    walls = [c for _, c, kind in rows if kind == "wall"]
    doors = [c for _, c, kind in rows if kind == "door"]
    labels = [(c, kind) for _, c, kind in rows if kind in R2V_CATEGORIES]
    if not walls:
        raise PlissInputError("no wall rows: expected line segments with category 'wall'",
                              source=str(path))
    if not doors:
        raise PlissInputError("no door rows: cannot scale the plan or join its rooms",
                              source=str(path))
    lengths = [np.hypot(c[2] - c[0], c[3] - c[1]) for c in doors]
    if not np.median(lengths) > 0:
        raise PlissInputError("the door rows have zero length (their median): cannot scale "
                              "the plan, whose doors are taken to be door_width wide",
                              source=str(path))
    scale = door_width / float(np.median(lengths))  # metres per pixel
    # Flip y: image rows grow downwards, REP-103 y grows to the left of x (up on the page).
    y_top = max(max(c[1], c[3]) for _, c, _ in rows)

    def to_m(x: float, y: float) -> tuple[float, float]:
        return (x * scale, (y_top - y) * scale)

    lines = []
    for c in walls:
        a, b = np.array(to_m(c[0], c[1])), np.array(to_m(c[2], c[3]))
        d = b - a
        n = np.hypot(*d)
        if n == 0:
            continue
        ext = snap * scale * d / n
        lines.append(LineString([a - ext, b + ext]))
    if not lines:
        raise PlissInputError("every wall row has zero length", source=str(path))
    check_extent(np.concatenate([line.coords for line in lines]),
                 f"the walls (at {scale:.3g} m a pixel, from the doors)", str(path))
    faces = list(shapely.polygonize(list(shapely.node(MultiLineString(lines)).geoms)).geoms)
    report = {"scale_m_per_px": scale, "faces": len(faces), "merged_faces": 0,
              "dropped_rooms": [], "skipped_doors": 0, "ignored_rows": 0}
    regions, small = [], []
    for face in faces:
        inside = [kind for c, kind in labels
                  if face.contains(shapely.Point(to_m(0.5 * (c[0] + c[2]), 0.5 * (c[1] + c[3]))))]
        if inside:
            regions.append((R2V_CATEGORIES[inside[0]], face))
        elif face.area >= 2.0:
            regions.append(("corridor", face))
        else:
            small.append(face)
    report["merged_faces"] = _merge_small(regions, small)
    specs = _room_specs(regions, report)
    furniture = []
    for _, c, kind in rows:
        if kind in R2V_FIXTURES:
            (x0, y0), (x1, y1) = to_m(c[0], c[1]), to_m(c[2], c[3])
            name, height = R2V_FIXTURES[kind]
            furniture.append(Furniture(name, [(x0 + x1) / 2, (y0 + y1) / 2],
                                       [abs(x1 - x0), abs(y1 - y0)], 0.0, height))
        elif kind not in R2V_CATEGORIES and kind not in ("wall", "door"):
            report["ignored_rows"] += 1
    door_specs = []
    raw = derive_walls(specs, source=str(path))
    for c in doors:
        p = 0.5 * (np.array(to_m(c[0], c[1])) + np.array(to_m(c[2], c[3])))
        width = float(np.hypot(c[2] - c[0], c[3] - c[1]) * scale)
        spec = _fit_door(p, width, raw, tolerance=max(0.06, (snap + 1.0) * scale))
        if spec is None:
            report["skipped_doors"] += 1
        else:
            door_specs.append(spec)
    specs, door_specs = _keep_reachable(specs, door_specs, report)
    kept = [Polygon(s.polygon) for s in specs]
    inside = [f for f in furniture if any(p.contains(shapely.Point(f.center)) for p in kept)]
    report["dropped_fixtures"] = len(furniture) - len(inside)
    furniture = inside
    return build_home(specs, door_specs, furniture=furniture, wall_thickness=wall_thickness,
                      name=path.stem, source=str(path), extra={"import_report": report})


def _fit_door(p, width, raw_walls, tolerance: float = 0.06) -> DoorSpec | None:
    """A door at ``p`` on the inner wall under it, narrowed and shifted to fit; None if none."""
    best, best_offset = None, tolerance
    for start, end, pair in raw_walls:
        if -1 in pair:
            continue
        d = end - start
        length = float(np.hypot(*d))
        s = float(np.dot(p - start, d) / length)
        offset = abs(float(cross2(d / length, p - start)))
        if offset <= best_offset and 0 <= s <= length:
            best, best_offset = (start, d, length, s), offset
    if best is not None:
        start, d, length, s = best
        w = min(width, length - 0.02)
        s = float(np.clip(s, w / 2 + 0.01, length - w / 2 - 0.01))
        return DoorSpec(start + s * d / length, w, None)
    return None


def _keep_reachable(specs, door_specs, report):
    """Keep the door-connected group of rooms with the largest area; count the rest."""
    raw = derive_walls(specs)
    graph = nx.Graph()
    graph.add_nodes_from(range(len(specs)))
    for door in door_specs:
        for start, end, pair in raw:
            if -1 in pair:
                continue
            d = end - start
            if abs(float(cross2(d / np.hypot(*d), door.position - start))) < 1e-6:
                s = float(np.dot(door.position - start, d) / np.hypot(*d))
                if 0 <= s <= np.hypot(*d):
                    graph.add_edge(*pair)
                    break
    area = {k: Polygon(s.polygon).area for k, s in enumerate(specs)}
    best = max(nx.connected_components(graph), key=lambda c: sum(area[k] for k in c))
    report["dropped_rooms"] = [specs[k].category for k in sorted(set(graph) - best)]
    keep = [specs[k] for k in sorted(best)]
    kept_shape = shapely.union_all([Polygon(s.polygon) for s in keep]).buffer(1e-6)
    doors = [d for d in door_specs if kept_shape.contains(shapely.Point(d.position))]
    return keep, doors


def load_houseexpo(path: str | os.PathLike, *, furnished: bool = True, rng=0,
                   wall_thickness: float = 0.05) -> Home:
    """Import a HouseExpo JSON plan (see the module docstring)."""
    path = Path(path)
    try:
        data = json.loads(read_text(path))
    except JSON_ERRORS as exc:
        raise PlissInputError(f"cannot parse the JSON ({exc})", source=str(path)) from None
    for key in ("verts", "room_category"):
        if not isinstance(data, dict) or key not in data:
            raise PlissInputError(f"missing field {key!r}", source=str(path))
    try:
        verts = np.asarray(data["verts"], dtype=float)
    except (TypeError, ValueError):
        raise PlissInputError("field 'verts': expected a list of [x, y]",
                              source=str(path)) from None
    if verts.ndim != 2 or verts.shape[1] != 2 or len(verts) < 3 or not np.isfinite(verts).all():
        raise PlissInputError(f"field 'verts': expected at least 3 finite [x, y], got "
                              f"{verts.shape[0] if verts.ndim else 0} of shape {verts.shape}",
                              source=str(path))
    check_extent(verts, "field 'verts'", str(path))
    if not isinstance(data["room_category"], dict):
        raise PlissInputError("field 'room_category': expected an object of category: boxes, "
                              f"got {type(data['room_category']).__name__}", source=str(path))
    contour = Polygon(verts)
    if not contour.is_valid:
        raise PlissInputError("field 'verts': the contour is not a simple polygon",
                              source=str(path))
    contour = shapely.set_precision(contour.simplify(0.02), 1e-4)
    boxes = []
    for name, items in data["room_category"].items():
        if not isinstance(items, list):
            raise PlissInputError(f"field 'room_category.{name}': expected a list of boxes",
                                  source=str(path))
        for k, b in enumerate(items):
            numbers = isinstance(b, list) and len(b) == 4 and all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v)
                for v in b)
            if not numbers:
                raise PlissInputError(f"field 'room_category.{name}[{k}]': expected "
                                      f"[x1, y1, x2, y2] in metres, got {b!r}", source=str(path))
            x0, x1 = sorted(b[::2])
            y0, y1 = sorted(b[1::2])
            category = HOUSEEXPO_CATEGORIES.get(name.lower(), name.lower())
            boxes.append((category, box(x0, y0, x1, y1)))
    boxes.sort(key=lambda cb: cb[1].area)
    regions, taken = [], Polygon()
    for category, b in boxes:
        part = shapely.set_precision(b.intersection(contour).difference(taken), 1e-4)
        if part.area > 0.5:
            regions.append((category, part))
            taken = taken.union(part)
    if not regions:
        raise PlissInputError("no room box overlaps the contour", source=str(path))
    left = _simple_parts(shapely.set_precision(contour.difference(taken), 1e-4))
    report = {"boxes": len(boxes), "rooms_from_boxes": len(regions),
              "merged_leftovers": _merge_small(regions, left)}
    specs = _room_specs(regions, report)
    home = build_home(specs, [], wall_thickness=wall_thickness, open_walls=True,
                      name=path.stem, source=str(path), extra={"import_report": report})
    return furnish(home, rng=rng) if furnished else home


def load_plan(path: str | os.PathLike, plan_format: str | None = None) -> Home:
    """Import ``path`` as ``"r2v"`` or ``"houseexpo"`` (default: by suffix, ``.txt`` R2V and
    ``.json`` HouseExpo; another suffix needs the format named)."""
    path = Path(path)
    by_suffix = {".txt": "r2v", ".json": "houseexpo"}
    if plan_format is None and path.suffix.lower() not in by_suffix:
        raise PlissInputError(f"plan format: a {path.suffix or 'suffix-less'!r} file is neither "
                              "R2V (.txt) nor HouseExpo (.json) by name; give --plan-format",
                              source=str(path))
    plan_format = plan_format or by_suffix[path.suffix.lower()]
    if plan_format not in ("r2v", "houseexpo"):
        raise PlissInputError(f"plan format: expected 'r2v' or 'houseexpo', got {plan_format!r}")
    if not path.is_file():
        raise PlissInputError("no such floor-plan file", source=str(path))
    return load_r2v(path) if plan_format == "r2v" else load_houseexpo(path)
