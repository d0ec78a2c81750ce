"""Home meshes: areas, openings and labels of the triangle batches (no GL needed)."""

from __future__ import annotations

import numpy as np
from conftest import box_home, two_room_home

from simworld.render.meshes import GLASS, build_surfaces
from simworld.walls import RoomSpec, build_home


def _area(surface) -> float:
    v = surface.vertices[surface.faces]
    return float(0.5 * np.linalg.norm(np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]), axis=1).sum())


def _by(surfaces, material):
    return [s for s in surfaces if s.material == material]


def test_floor_and_ceiling_cover_a_concave_room_exactly():
    polygon = np.array([(0, 0), (5, 0), (5, 2), (2, 2), (2, 5), (0, 5)], dtype=float)
    home = build_home([RoomSpec("living_room", polygon)], [])
    surfaces = build_surfaces(home, rng=np.random.default_rng(0))
    assert np.isclose(_area(_by(surfaces, "floor:0")[0]), 16.0)
    ceiling = _by(surfaces, "ceiling:0")[0]
    assert np.isclose(_area(ceiling), 16.0)
    assert np.allclose(ceiling.normals, [0, 0, -1]) and np.allclose(ceiling.vertices[:, 2], 2.5)
    # Counter-clockwise seen from the front: the winding agrees with the stored normals.
    for surface in surfaces:
        v = surface.vertices[surface.faces]
        winding = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
        assert np.all(np.einsum("ij,ij->i", winding, surface.normals[surface.faces[:, 0]]) > 0)


def test_box_room_walls_face_the_room_and_have_its_area():
    surfaces = build_surfaces(box_home(4.0, 3.0), rng=np.random.default_rng(0))
    inner = _by(surfaces, "wall:0")[0]
    # Inner faces run along each centre line extended by half a wall at both ends (so corners
    # close; the ends hide inside the crossing wall): (4 + 0.1) and (3 + 0.1) m, 2.5 m high.
    assert np.isclose(_area(inner), 2 * (4.1 + 3.1) * 2.5, rtol=1e-9)
    centre = np.array([2.0, 1.5])
    to_centre = np.column_stack([centre - inner.vertices[:, :2], np.zeros(len(inner.vertices))])
    assert np.all(np.einsum("ij,ij->i", inner.normals, to_centre) > 0)


def test_door_is_an_opening_and_glass_is_separate():
    surfaces = build_surfaces(two_room_home(), rng=np.random.default_rng(0))
    walls = [s for s in surfaces if s.material.startswith("wall:")]
    # No wall triangle has its centroid inside the doorway (x = 4, y in [1, 2], z < 2).
    for surface in walls:
        c = surface.vertices[surface.faces].mean(axis=1)
        in_door = ((np.abs(c[:, 0] - 4.0) < 0.05) & (c[:, 1] > 1.0) & (c[:, 1] < 2.0)
                   & (c[:, 2] < 2.0))
        assert not in_door.any()
    assert {s.room_id for s in walls} == {0, 1}
    glass = build_surfaces(two_room_home(glass=True), rng=np.random.default_rng(0))
    panes = _by(glass, GLASS)
    assert panes and all(s.room_id == -1 for s in panes)
    # Pane: wall length 3 m minus the 0.8 m door, 2.5 m high (less above the door), two sides.
    expected = 2 * ((3.0 - 0.8) * 2.5 + 0.8 * 0.5)
    assert np.isclose(sum(_area(s) for s in panes), expected)
