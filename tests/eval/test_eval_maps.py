"""Scoring maps: the cells of a room."""

from __future__ import annotations

from pliss.eval.maps import room_mask
from pliss.io.mapserver import GridGeometry


def test_a_room_s_cells_leave_out_its_holes():
    """A 4 x 4 m room with a 2 x 2 m courtyard (a hole of rooms.geojson) at 0.5 m cells:
    64 cells less the 16 whose centres lie in the hole."""
    geometry = GridGeometry((10, 10), 0.5, (-1.0, -1.0))
    square = [[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]]
    room = {"polygon": square, "holes": [[[1.0, 1.0], [3.0, 1.0], [3.0, 3.0], [1.0, 3.0]]]}
    mask = room_mask(room, geometry)
    assert mask.sum() == 64 - 16
    xs, ys = geometry.cell_centers()
    assert not mask[(xs > 1) & (xs < 3) & (ys > 1) & (ys < 3)].any()
    assert mask[(xs > 0) & (xs < 4) & (ys > 0) & (ys < 1)].all()
    assert room_mask({"polygon": square}, geometry).sum() == 64
    assert room_mask({"polygon": square, "holes": []}, geometry).sum() == 64
