"""A Home as triangle batches: walls with their openings, floors, ceilings, glass, furniture.

Every triangle belongs to a :class:`Surface`: one room (the room it faces; ``-1`` for the
outside), one material key and a glass flag. The renderer merges surfaces by material for the
colour pass and by room for the semantic pass, so a wall between two rooms is two faces, each
labelled with the room it is seen from.

Walls follow :class:`simworld.home.Wall`: a centre line with a thickness, split at its openings
into solid rectangles (full-height pieces, lintels above doors and windows, sills below
windows). Each rectangle is a box; a face is labelled with the room just in front of it. Glass
walls become thin panes with a frame; window openings get a pane. Glass is excluded from the
semantic and depth passes: the camera sees the room behind it.

Large faces are subdivided (``cell`` metres) so that lighting baked per vertex
(:mod:`simworld.render.lighting`) has room to vary across a wall or floor.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import shapely

from simworld.render.furniture import furniture_parts

GLASS = "glass"
"""Material key of every glass pane."""
EXTERIOR = "exterior"
"""Material key of wall faces seen from outside the home."""
GROUND = "ground"
"""Material key of the ground around the home (seen through windows)."""
FRAME_ROLE = "metal"
SURFACE_KINDS: tuple[str, ...] = ("wall", "floor", "ceiling", "furniture")
"""What a non-glass surface inside the home is; the semantic pass labels pixels with it."""


@dataclass(frozen=True, eq=False)
class Surface:
    """Triangles sharing a room, a material and a glass flag.

    Attributes
    ----------
    room_id : int
        The room the triangles are seen from (-1: outside).
    material : str
        ``"wall:3"``, ``"floor:3"``, ``"ceiling:3"`` (room 3), ``"furniture:wood"``,
        :data:`GLASS`, :data:`EXTERIOR` or :data:`GROUND`.
    vertices : (N, 3) float
        Map frame, metres.
    normals : (N, 3) float
        Unit outward normals.
    uv : (N, 2) float
        Texture coordinates in metres (the renderer divides by the texture's scale).
    faces : (F, 3) int
        Counter-clockwise seen from the front.
    """

    room_id: int
    material: str
    vertices: np.ndarray
    normals: np.ndarray
    uv: np.ndarray
    faces: np.ndarray

    @property
    def glass(self) -> bool:
        return self.material == GLASS


def _quad(origin, u_vec, v_vec, cell: float):
    """A rectangle ``origin + a u_vec + b v_vec`` (a, b in [0, 1]), split into cells.

    The front (normal ``u x v``) sees counter-clockwise triangles. Returns vertices, normals,
    uv (metres along u and v) and faces.
    """
    origin, u_vec, v_vec = (np.asarray(a, dtype=float) for a in (origin, u_vec, v_vec))
    lu, lv = np.linalg.norm(u_vec), np.linalg.norm(v_vec)
    nu, nv = max(1, int(np.ceil(lu / cell))), max(1, int(np.ceil(lv / cell)))
    a, b = np.meshgrid(np.linspace(0, 1, nu + 1), np.linspace(0, 1, nv + 1), indexing="ij")
    vertices = origin + a.reshape(-1, 1) * u_vec + b.reshape(-1, 1) * v_vec
    normal = np.cross(u_vec, v_vec)
    normal /= np.linalg.norm(normal)
    idx = np.arange((nu + 1) * (nv + 1)).reshape(nu + 1, nv + 1)
    p00, p10, p01, p11 = idx[:-1, :-1], idx[1:, :-1], idx[:-1, 1:], idx[1:, 1:]
    faces = np.concatenate([np.stack([p00, p10, p11], -1).reshape(-1, 3),
                            np.stack([p00, p11, p01], -1).reshape(-1, 3)])
    uv = np.stack([a.ravel() * lu, b.ravel() * lv], axis=1)
    return vertices, np.broadcast_to(normal, vertices.shape).copy(), uv, faces


class _Collector:
    """Accumulates quads and meshes into surfaces keyed by (room, material)."""

    def __init__(self):
        self.parts: dict[tuple[int, str], list] = {}

    def add(self, room_id, material, vertices, normals, uv, faces):
        self.parts.setdefault((int(room_id), material), []).append((vertices, normals, uv, faces))

    def surfaces(self) -> tuple[Surface, ...]:
        out = []
        for (room_id, material), pieces in sorted(self.parts.items()):
            offsets = np.cumsum([0] + [len(p[0]) for p in pieces[:-1]])
            out.append(Surface(
                room_id, material,
                np.concatenate([p[0] for p in pieces]), np.concatenate([p[1] for p in pieces]),
                np.concatenate([p[2] for p in pieces]),
                np.concatenate([p[3] + o for p, o in zip(pieces, offsets, strict=True)])
                .astype(np.int32),
            ))
        return tuple(out)


def _wall_rectangles(wall) -> list[tuple[float, float, float, float]]:
    """Solid rectangles ``(s0, s1, z0, z1)`` of a wall, metres along it and up."""
    ends = [edge for o in wall.openings for edge in (o.start, o.end)]
    cuts = sorted({0.0, wall.length, *[min(max(e, 0.0), wall.length) for e in ends]})
    rects = []
    for s0, s1 in itertools.pairwise(cuts):
        if s1 - s0 < 1e-9:
            continue
        mid = 0.5 * (s0 + s1)
        gaps = sorted((max(o.bottom, 0.0), min(o.top, wall.height)) for o in wall.openings
                      if o.start <= mid <= o.end)
        z = 0.0
        for bottom, top in gaps:
            if bottom > z:
                rects.append((s0, s1, z, bottom))
            z = max(z, top)
        if z < wall.height:
            rects.append((s0, s1, z, wall.height))
    return rects


def _box_faces(collect, home, wall, s0, s1, z0, z1, half, material_of, cell, skip_top_bottom):
    d = np.append(wall.direction, 0.0)
    n = np.append(wall.normal, 0.0)
    up = np.array([0.0, 0.0, 1.0])
    base = np.append(wall.start, 0.0)
    p0 = base + s0 * d + z0 * up
    length, height = s1 - s0, z1 - z0
    faces = [  # (origin, u, v): normal u x v points out of the box
        (p0 + half * n + length * d, -length * d, height * up),   # +n face
        (p0 - half * n, length * d, height * up),                 # -n face
        (p0 + half * n, -2 * half * n, height * up),              # start end
        (p0 - half * n + length * d, 2 * half * n, height * up),  # far end
        (p0 - half * n + height * up, length * d, 2 * half * n),  # top
        (p0 + half * n, length * d, -2 * half * n),               # bottom
    ]
    for k, (origin, u_vec, v_vec) in enumerate(faces):
        if k >= 4 and (z1 >= wall.height if k == 4 else z0 <= 0.0) and skip_top_bottom:
            continue
        vertices, normals, uv, tris = _quad(origin, u_vec, v_vec, cell)
        centre = origin + 0.5 * (u_vec + v_vec)
        room = int(home.room_at((centre + 0.02 * normals[0])[:2]))
        material = material_of(room)
        # Texture u along the wall (across it on end faces), v up (across on top and bottom),
        # in wall coordinates so the pattern runs on continuously across pieces.
        along, across = (vertices - base) @ d, (vertices - base) @ n
        u = along if k in (0, 1, 4, 5) else across
        uv = np.stack([u, vertices[:, 2] if k < 4 else across], axis=1)
        collect.add(room, material, vertices, normals, uv, tris)


def _pane(collect, wall, s0, s1, z0, z1, thickness=0.02):
    d, n = np.append(wall.direction, 0.0), np.append(wall.normal, 0.0)
    p0 = np.append(wall.start, 0.0) + s0 * d + np.array([0, 0, z0])
    up = np.array([0.0, 0.0, 1.0]) * (z1 - z0)
    length = (s1 - s0) * d
    sides = ((p0 + thickness / 2 * n + length, -length), (p0 - thickness / 2 * n, length))
    for origin, u_vec in sides:
        vertices, normals, uv, tris = _quad(origin, u_vec, up, 10.0)
        collect.add(-1, GLASS, vertices, normals, uv, tris)


def build_surfaces(home, *, rng: np.random.Generator, cell: float = 0.5,
                   room_heights: np.ndarray | None = None) -> tuple[Surface, ...]:
    """Triangulate a home into surfaces.

    Parameters
    ----------
    home : simworld.home.Home
    rng : numpy.random.Generator
        Per-piece furniture variation.
    cell : float
        Metres: faces larger than this are subdivided for per-vertex lighting.
    room_heights : (R,) float, optional
        Ceiling height per room; defaults to :func:`ceiling_heights`.

    Returns
    -------
    tuple of Surface
    """
    collect = _Collector()
    heights = ceiling_heights(home) if room_heights is None else room_heights
    for wall in home.walls:
        half = 0.5 * wall.thickness
        if wall.glass:
            for s0, s1, z0, z1 in _wall_rectangles(wall):
                _pane(collect, wall, s0, s1, z0, z1)
                for zs in ((z0, z0 + 0.05), (z1 - 0.05, z1)):  # frame: base and head rails
                    _box_faces(collect, home, wall, s0, s1, *zs, 0.03,
                               lambda _r: f"furniture:{FRAME_ROLE}", 10.0, False)
            continue
        for s0, s1, z0, z1 in _wall_rectangles(wall):
            a = s0 - half if s0 <= 0.0 else s0  # extend at the wall ends so corners close
            b = s1 + half if s1 >= wall.length else s1
            _box_faces(collect, home, wall, a, b, z0, z1, half,
                       lambda r: f"wall:{r}" if r >= 0 else EXTERIOR, cell, True)
        for opening in wall.openings:
            if opening.kind == "window":
                _pane(collect, wall, opening.start, opening.end, opening.bottom, opening.top)
    for room in home.rooms:
        _floor_and_ceiling(collect, room, float(heights[room.id]), cell)
    for item in home.furniture:
        for role, mesh in furniture_parts(item, rng):
            normals = np.zeros_like(mesh.vertices)
            normals[mesh.faces.ravel()] = np.repeat(mesh.face_normals, 3, axis=0)
            room = item.room_id if item.room_id >= 0 else int(home.room_at(item.center))
            collect.add(room, f"furniture:{role}", np.asarray(mesh.vertices), normals,
                        mesh.metadata["uv_metres"], np.asarray(mesh.faces))
    _ground(collect, home)
    return collect.surfaces()


def _floor_and_ceiling(collect, room, height: float, cell: float) -> None:
    x0, y0, x1, y1 = room.shape.bounds
    xs, ys = np.arange(x0, x1, cell), np.arange(y0, y1, cell)
    cells = shapely.box(*np.meshgrid(xs, ys), np.meshgrid(xs + cell, ys + cell)[0],
                        np.meshgrid(xs + cell, ys + cell)[1]).ravel()
    pieces = shapely.intersection(cells, room.shape)
    triangles = []
    # A cell cut from a concave room can be several polygons, or touch it along a line only.
    polygons = [p for p in shapely.get_parts(pieces) if p.geom_type == "Polygon" and p.area > 1e-9]
    for polygon in polygons:
        for tri in shapely.get_parts(shapely.constrained_delaunay_triangles(polygon)):
            triangles.append(np.asarray(tri.exterior.coords)[:3])
    tris = np.array(triangles).reshape(-1, 3, 2)
    a, b = tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]
    ccw = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0] > 0
    tris[~ccw] = tris[~ccw][:, ::-1]
    flat = tris.reshape(-1, 2)
    faces = np.arange(len(flat)).reshape(-1, 3)
    for z, normal, material, order in ((0.0, 1.0, "floor", faces), (height, -1.0, "ceiling",
                                                                      faces[:, ::-1])):
        vertices = np.column_stack([flat, np.full(len(flat), z)])
        normals = np.tile([0.0, 0.0, normal], (len(flat), 1))
        collect.add(room.id, f"{material}:{room.id}", vertices, normals, flat.copy(), order.copy())


def _ground(collect, home, margin: float = 30.0) -> None:
    x0, y0, x1, y1 = home.bounds
    origin = np.array([x0 - margin, y0 - margin, -0.01])
    u_vec = np.array([x1 - x0 + 2 * margin, 0.0, 0.0])
    v_vec = np.array([0.0, y1 - y0 + 2 * margin, 0.0])
    vertices, normals, uv, tris = _quad(origin, u_vec, v_vec, 20.0)
    collect.add(-1, GROUND, vertices, normals, uv, tris)


def ceiling_heights(home) -> np.ndarray:
    """``(R,)`` metres: each room's ceiling at the lowest wall bounding it (2.5 m if none)."""
    heights = np.full(len(home.rooms), np.inf)
    for wall in home.walls:
        for room in wall.rooms:
            if room >= 0:
                heights[room] = min(heights[room], wall.height)
    heights[~np.isfinite(heights)] = 2.5
    return heights

