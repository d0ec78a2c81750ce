"""Furniture meshes from trimesh primitives, one builder per kind.

A :class:`simworld.home.Furniture` is an oriented box (``size`` = length along its own x,
width along its y, ``height``), placed with its back (local -y) against a wall when it
stands at one. A builder turns that box into parts in the box's *local* frame (x in
``[-L/2, L/2]``, y in ``[-W/2, W/2]``, z up from the floor), each part tagged with a material
*role* (``wood``, ``upholstery``, ``ceramic``, ... see
:data:`simworld.render.materials.ROLE_WEIGHTS`). A few details reach above the box where the
real object would (a headboard, a television on its stand, wall cabinets over a counter);
everything stays inside the footprint, so the laser's boxes remain exact.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable

import numpy as np
import trimesh

from pliss.errors import PlissInputError

Part = tuple[str, trimesh.Trimesh]
"""``(role, mesh)`` in the furniture's local frame, metres."""


def _box(role: str, x0, x1, y0, y1, z0, z1) -> Part:
    extents = (max(x1 - x0, 1e-3), max(y1 - y0, 1e-3), max(z1 - z0, 1e-3))
    centre = np.array([x0 + x1, y0 + y1, z0 + z1]) / 2
    return role, trimesh.creation.box(extents, trimesh.transformations.translation_matrix(centre))


def _cylinder(role: str, x, y, radius, z0, z1, sections: int = 12) -> Part:
    mesh = trimesh.creation.cylinder(radius=radius, height=z1 - z0, sections=sections)
    mesh.apply_translation((x, y, (z0 + z1) / 2))
    return role, mesh


def _legs(role, L, W, z1, thick=0.05, inset=0.04) -> list[Part]:
    xs = (-L / 2 + inset, L / 2 - inset - thick)
    ys = (-W / 2 + inset, W / 2 - inset - thick)
    return [_box(role, x, x + thick, y, y + thick, 0.0, z1) for x in xs for y in ys]


def _front_gaps(L, W, z0, z1, n_doors) -> list[Part]:
    # Dark seams between cabinet doors and a handle per door, on the front (+y) face.
    parts = []
    edges = np.linspace(-L / 2, L / 2, n_doors + 1)
    for x in edges[1:-1]:
        parts.append(_box("screen", x - 0.006, x + 0.006, W / 2, W / 2 + 0.004, z0, z1))
    for a, b in itertools.pairwise(edges):
        x = b - 0.06 if b < L / 2 else a + 0.06
        zc = z1 - 0.12 if z1 - z0 < 1.0 else (z0 + z1) / 2
        parts.append(_box("metal", x - 0.01, x + 0.01, W / 2, W / 2 + 0.02, zc - 0.06, zc + 0.06))
    return parts


def bed(L, W, H, rng) -> list[Part]:
    frame = min(0.3, 0.5 * H)
    return [
        _box("wood", -L / 2, L / 2, -W / 2, W / 2, 0.0, frame),
        _box("bedding", -L / 2 + 0.05, L / 2 - 0.02, -W / 2 + 0.03, W / 2 - 0.03, frame, H),
        _box("upholstery", -L / 2 + 0.65, L / 2, -W / 2, W / 2, H - 0.1, H + 0.03),
        _box("bedding", -L / 2 + 0.1, -L / 2 + 0.5, -W / 2 + 0.1, W / 2 - 0.1, H, H + 0.12),
        _box("wood", -L / 2, -L / 2 + 0.06, -W / 2, W / 2, 0.0, max(H + 0.45, 0.95)),
    ]


def wardrobe(L, W, H, rng) -> list[Part]:
    parts = [_box("wood", -L / 2, L / 2, -W / 2, W / 2, 0.0, H)]
    return parts + _front_gaps(L, W, 0.05, H - 0.05, max(2, round(L / 0.5)))


def cabinet(L, W, H, rng) -> list[Part]:
    parts = [_box("wood", -L / 2, L / 2, -W / 2, W / 2, 0.02, H),
             _box("screen", -L / 2 + 0.02, L / 2 - 0.02, -W / 2 + 0.02, W / 2 - 0.02, 0.0, 0.02)]
    parts += _front_gaps(L, W, 0.05, H - 0.03, max(1, round(L / 0.45)))
    if H < 1.0:  # a sideboard or nightstand carries something
        parts.append(_cylinder("ceramic", L / 4, 0.0, 0.07, H, H + 0.22))
    return parts


def counter(L, W, H, rng) -> list[Part]:
    top = 0.04
    parts = [_box("wood", -L / 2, L / 2, -W / 2, W / 2 - 0.02, 0.1, H - top),
             _box("screen", -L / 2, L / 2, -W / 2, W / 2 - 0.06, 0.0, 0.1),
             _box("top", -L / 2, L / 2, -W / 2, W / 2, H - top, H)]
    parts += _front_gaps(L, W - 0.02, 0.12, H - top - 0.02, max(2, round(L / 0.6)))
    # Hob with four burners on the left, sink and tap on the right, wall cabinets above.
    hx = -L / 2 + 0.4
    parts.append(_box("screen", hx - 0.3, hx + 0.3, -0.25, 0.25, H, H + 0.01))
    for dx in (-0.15, 0.15):
        for dy in (-0.12, 0.12):
            parts.append(_cylinder("metal", hx + dx, dy, 0.08, H + 0.01, H + 0.02))
    sx = L / 2 - 0.45
    parts.append(_box("metal", sx - 0.3, sx + 0.3, -0.2, 0.2, H, H + 0.005))
    parts.append(_cylinder("metal", sx, -W / 2 + 0.08, 0.015, H, H + 0.3, sections=8))
    parts.append(_box("metal", sx - 0.015, sx + 0.015, -W / 2 + 0.08, -W / 2 + 0.22,
                      H + 0.27, H + 0.3))
    parts.append(_box("wood", -L / 2, L / 2, -W / 2, -W / 2 + 0.35, H + 0.55, H + 1.2))
    return parts


def stove(L, W, H, rng) -> list[Part]:
    parts = [_box("metal", -L / 2, L / 2, -W / 2, W / 2, 0.0, H),
             _box("screen", -L / 2 + 0.05, L / 2 - 0.05, W / 2, W / 2 + 0.005, 0.15, H - 0.25)]
    for dx in (-L / 5, L / 5):
        for dy in (-W / 5, W / 5):
            parts.append(_cylinder("screen", dx, dy, min(L, W) / 8, H, H + 0.015))
    return parts


def fridge(L, W, H, rng) -> list[Part]:
    split = 0.62 * H
    return [
        _box("metal", -L / 2, L / 2, -W / 2, W / 2, 0.0, H),
        _box("screen", -L / 2, L / 2, W / 2, W / 2 + 0.004, split - 0.01, split + 0.01),
        _box("plastic", L / 2 - 0.1, L / 2 - 0.07, W / 2, W / 2 + 0.04, split + 0.1, split + 0.5),
        _box("plastic", L / 2 - 0.1, L / 2 - 0.07, W / 2, W / 2 + 0.04, split - 0.4, split - 0.1),
    ]


def table(L, W, H, rng, *, chairs: bool = False) -> list[Part]:
    parts = [_box("wood", -L / 2, L / 2, -W / 2, W / 2, H - 0.04, H)]
    parts += _legs("wood", L, W, H - 0.04)
    if H < 0.55:  # a coffee table: lower shelf
        parts.append(_box("wood", -L / 2 + 0.06, L / 2 - 0.06, -W / 2 + 0.06, W / 2 - 0.06,
                          0.1, 0.13))
    if chairs:
        n = max(1, int((L - 0.3) // 0.6))
        for x in np.linspace(-L / 2 + L / (2 * n), L / 2 - L / (2 * n), n):
            for side in (-1.0, 1.0):
                parts += chair(0.42, 0.42, 0.95, rng, x=x, y=side * (W / 2 - 0.21), facing=-side)
    return parts


def chair(L, W, H, rng, *, x: float = 0.0, y: float = 0.0, facing: float = 1.0) -> list[Part]:
    seat = 0.45
    back = -facing * (W / 2 - 0.02)  # backrest on the side away from where the chair faces
    parts = [_box("wood", x - L / 2, x + L / 2, y - W / 2, y + W / 2, seat - 0.04, seat)]
    legs = _legs("wood", L, W, seat - 0.04, 0.035, 0.02)
    parts += [(r, m.apply_translation((x, y, 0))) for r, m in legs]
    parts.append(_box("wood", x - L / 2, x + L / 2, y + back - 0.02, y + back + 0.02, seat, H))
    return parts


def sofa(L, W, H, rng) -> list[Part]:
    seat, arm = 0.42, 0.16
    parts = [_box("upholstery", -L / 2, L / 2, -W / 2, W / 2, 0.06, seat),
             _box("screen", -L / 2 + 0.05, L / 2 - 0.05, -W / 2 + 0.05, W / 2 - 0.05, 0.0, 0.06),
             _box("upholstery", -L / 2, L / 2, -W / 2, -W / 2 + 0.22, seat, H)]
    for x0 in (-L / 2, L / 2 - arm):
        parts.append(_box("upholstery", x0, x0 + arm, -W / 2, W / 2, seat, seat + 0.2))
    n = max(1, round((L - 2 * arm) / 0.7))
    edges = np.linspace(-L / 2 + arm, L / 2 - arm, n + 1)
    for a, b in itertools.pairwise(edges):
        parts.append(_box("bedding", a + 0.1, b - 0.1, -W / 2 + 0.2, -W / 2 + 0.32,
                          seat, seat + 0.35))
    return parts


def tv_unit(L, W, H, rng) -> list[Part]:
    parts = [_box("wood", -L / 2, L / 2, -W / 2, W / 2, 0.0, H)]
    parts += _front_gaps(L, W, 0.05, H - 0.05, max(2, round(L / 0.5)))
    width = 0.8 * L
    height = width * 9 / 16
    parts.append(_box("screen", -0.1, 0.1, -0.1, 0.05, H, H + 0.08))
    parts.append(_box("screen", -width / 2, width / 2, -0.05, -0.01, H + 0.08, H + 0.08 + height))
    parts.append(_box("plastic", -width / 2, width / 2, -0.06, -0.05, H + 0.08, H + 0.08 + height))
    return parts


def bathtub(L, W, H, rng) -> list[Part]:
    rim = 0.08
    return [
        _box("ceramic", -L / 2, L / 2, -W / 2, W / 2, 0.0, 0.12),
        _box("ceramic", -L / 2, L / 2, -W / 2, -W / 2 + rim, 0.12, H),
        _box("ceramic", -L / 2, L / 2, W / 2 - rim, W / 2, 0.12, H),
        _box("ceramic", -L / 2, -L / 2 + rim, -W / 2, W / 2, 0.12, H),
        _box("ceramic", L / 2 - rim, L / 2, -W / 2, W / 2, 0.12, H),
        _cylinder("metal", -L / 2 + 0.2, -W / 2 + 0.04, 0.02, H, H + 0.15, sections=8),
    ]


def toilet(L, W, H, rng) -> list[Part]:
    radius = min(0.2, W / 2 - 0.02, L / 2 - 0.02)
    bowl_y = W / 2 - radius - 0.01
    return [
        _box("ceramic", -0.2, 0.2, -W / 2, -W / 2 + 0.17, 0.35, H),
        _cylinder("ceramic", 0.0, -W / 2 + 0.12, 0.09, 0.0, 0.4),
        _cylinder("ceramic", 0.0, bowl_y, radius, 0.0, 0.4, sections=16),
        _cylinder("plastic", 0.0, bowl_y, radius + 0.01, 0.4, 0.43, sections=16),
    ]


def sink(L, W, H, rng) -> list[Part]:
    return [
        _cylinder("ceramic", 0.0, -W / 4, 0.09, 0.0, H - 0.15),
        _box("ceramic", -L / 2, L / 2, -W / 2, W / 2, H - 0.15, H),
        _box("metal", -L / 2 + 0.08, L / 2 - 0.08, -W / 2 + 0.12, W / 2 - 0.06, H, H + 0.003),
        _cylinder("metal", 0.0, -W / 2 + 0.06, 0.015, H, H + 0.2, sections=8),
        _box("metal", -L / 2, L / 2, -W / 2, -W / 2 + 0.02, H + 0.35, H + 1.0),  # mirror
    ]


def shelf(L, W, H, rng) -> list[Part]:
    side = 0.03
    parts = [_box("wood", -L / 2, -L / 2 + side, -W / 2, W / 2, 0.0, H),
             _box("wood", L / 2 - side, L / 2, -W / 2, W / 2, 0.0, H),
             _box("wood", -L / 2, L / 2, -W / 2, -W / 2 + 0.02, 0.0, H)]
    levels = np.arange(0.0, H - 0.1, 0.38)
    for z in levels:
        parts.append(_box("wood", -L / 2 + side, L / 2 - side, -W / 2, W / 2, z, z + 0.025))
        if z + 0.33 < H:
            fill = float(rng.uniform(0.5, 0.95)) * (L - 2 * side)
            x0 = -L / 2 + side + float(rng.uniform(0, L - 2 * side - fill))
            top = z + 0.025 + float(rng.uniform(0.2, 0.3))
            parts.append(_box("books", x0, x0 + fill, -W / 2 + 0.03, W / 2 - 0.04, z + 0.025, top))
    return parts


def monitor(L, W, H, rng, *, z0: float = 0.0) -> list[Part]:
    width = min(0.6, 0.9 * L)
    height = width * 0.6
    return [_box("plastic", -0.12, 0.12, -0.1, 0.08, z0, z0 + 0.02),
            _box("plastic", -0.03, 0.03, -0.06, -0.02, z0, z0 + 0.12),
            _box("plastic", -width / 2, width / 2, -0.06, -0.03, z0 + 0.1, z0 + 0.1 + height),
            _box("screen", -width / 2 + 0.015, width / 2 - 0.015, -0.03, -0.025,
                 z0 + 0.115, z0 + 0.085 + height)]


def desk(L, W, H, rng) -> list[Part]:
    parts = [_box("wood", -L / 2, L / 2, -W / 2, W / 2, H - 0.035, H),
             _box("wood", -L / 2, -L / 2 + 0.04, -W / 2, W / 2, 0.0, H - 0.035),
             _box("wood", L / 2 - 0.04, L / 2, -W / 2, W / 2, 0.0, H - 0.035),
             _box("wood", -L / 2 + 0.04, L / 2 - 0.04, -W / 2, -W / 2 + 0.03, 0.3, H - 0.035)]
    screen = monitor(L, W, H, rng, z0=H)
    parts += [(r, m.apply_translation((0.0, -W / 2 + 0.2, 0.0))) for r, m in screen]
    parts.append(_box("plastic", -0.22, 0.22, 0.0, 0.15, H, H + 0.02))  # keyboard
    return parts


def reception_desk(L, W, H, rng) -> list[Part]:
    return [*desk(L, W, 0.75, rng), _box("wood", -L / 2, L / 2, W / 2 - 0.04, W / 2, 0.0, H)]


def bench(L, W, H, rng) -> list[Part]:
    parts = [_box("plastic", -L / 2, L / 2, -W / 2, W / 2 - 0.03, 0.05, H - 0.04),
             _box("top", -L / 2, L / 2, -W / 2, W / 2, H - 0.04, H)]
    parts += _front_gaps(L, W - 0.03, 0.08, H - 0.06, max(2, round(L / 0.6)))
    # Lab equipment: an instrument box and bottles, placed by the home's seed.
    x = float(rng.uniform(-L / 2 + 0.3, 0.0))
    parts.append(_box("plastic", x - 0.25, x + 0.25, -W / 2 + 0.05, -W / 2 + 0.45, H, H + 0.35))
    parts.append(_box("screen", x - 0.2, x + 0.05, -W / 2 + 0.45, -W / 2 + 0.455,
                      H + 0.1, H + 0.3))
    for k in range(3):
        parts.append(_cylinder("ceramic", 0.3 + 0.15 * k, 0.0, 0.04, H, H + 0.18, sections=8))
    return parts


def printer(L, W, H, rng) -> list[Part]:
    return [
        _box("plastic", -L / 2, L / 2, -W / 2, W / 2, 0.05, H - 0.12),
        _box("screen", -L / 2 + 0.05, L / 2 - 0.05, -W / 2 + 0.05, W / 2 - 0.05, 0.0, 0.05),
        _box("metal", -L / 2, L / 2, -W / 2, W / 2, H - 0.12, H),
        _box("screen", -L / 2, L / 2, W / 2, W / 2 + 0.004, 0.3, 0.31),
        _box("screen", -L / 2, L / 2, W / 2, W / 2 + 0.004, 0.55, 0.56),
        _box("screen", L / 2 - 0.3, L / 2 - 0.05, W / 2 - 0.2, W / 2 - 0.02, H, H + 0.03),
        _box("ceramic", -L / 2 + 0.1, -L / 2 + 0.4, -0.15, 0.15, H - 0.2, H - 0.18),
    ]


BUILDERS: dict[str, Callable[..., list[Part]]] = {
    "bed": bed, "wardrobe": wardrobe, "cabinet": cabinet, "nightstand": cabinet,
    "sideboard": cabinet, "dresser": cabinet, "counter": counter, "stove": stove, "oven": stove,
    "fridge": fridge, "table": table, "coffee_table": table,
    "dining_table": lambda L, W, H, rng: table(L, W, H, rng, chairs=True),
    "meeting_table": lambda L, W, H, rng: table(L, W, H, rng, chairs=True),
    "chair": chair, "sofa": sofa, "armchair": sofa, "tv_unit": tv_unit, "tv_stand": tv_unit,
    "bathtub": bathtub, "toilet": toilet, "sink": sink, "shelf": shelf, "bookshelf": shelf,
    "desk": desk, "reception_desk": reception_desk, "monitor": monitor, "bench": bench,
    "printer": printer,
}
"""Furniture kind -> builder ``(L, W, H, rng) -> [(role, mesh), ...]``; an explicit registry."""


def furniture_parts(item, rng: np.random.Generator) -> list[Part]:
    """The parts of one piece of furniture in the map frame.

    Parameters
    ----------
    item : simworld.home.Furniture
    rng : numpy.random.Generator
        Small per-piece variation (books on a shelf, equipment on a bench).

    Returns
    -------
    list of (role, trimesh.Trimesh)
        Meshes in the map frame, metres.

    Raises
    ------
    PlissInputError
        If the kind has no builder; the message lists the known kinds.
    """
    builder = BUILDERS.get(item.kind)
    if builder is None:
        raise PlissInputError(
            f"furniture kind {item.kind!r} (room {item.room_id}): no mesh builder; expected one "
            f"of {', '.join(sorted(BUILDERS))}"
        )
    length, width = (float(v) for v in item.size)
    parts = builder(length, width, float(item.height), rng)
    c, s = np.cos(item.yaw), np.sin(item.yaw)
    transform = np.array([[c, -s, 0, item.center[0]], [s, c, 0, item.center[1]],
                          [0, 0, 1, 0], [0, 0, 0, 1.0]])
    placed = []
    for role, mesh in parts:
        mesh = mesh.copy()
        mesh.unmerge_vertices()  # one vertex per face corner: per-face texture coordinates
        uv = triplanar_uv(mesh.vertices, mesh.face_normals, mesh.faces)
        mesh.apply_transform(transform)
        mesh.metadata["uv_metres"] = uv  # in the piece's own frame, so grain follows it
        placed.append((role, mesh))
    return placed


def triplanar_uv(vertices: np.ndarray, face_normals: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Texture coordinates in metres by projecting each face on its dominant axis plane.

    Parameters
    ----------
    vertices : (V, 3) float
        Unmerged: every vertex belongs to one face.
    face_normals : (F, 3) float
    faces : (F, 3) int

    Returns
    -------
    (V, 2) float
        Metres; divide by a texture's scale for repeats.
    """
    axis = np.abs(face_normals).argmax(axis=1)  # (F,)
    vertex_axis = np.zeros(len(vertices), dtype=int)
    vertex_axis[faces.ravel()] = np.repeat(axis, 3)
    # Normal along x: (y, z); along y: (x, z); along z: (x, y). Vertical surfaces keep z as v.
    u_index = np.where(vertex_axis == 0, 1, 0)
    v_index = np.where(vertex_axis == 2, 1, 2)
    rows = np.arange(len(vertices))
    return np.stack([vertices[rows, u_index], vertices[rows, v_index]], axis=1)
