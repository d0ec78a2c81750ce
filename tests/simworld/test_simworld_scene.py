"""Shipped scenes and the errors a bad scene file gets."""

from __future__ import annotations

import numpy as np
import pytest

from pliss.errors import PlissInputError
from simworld.scene import SCENES_DIR, load_scene


def test_albert_b_like_lab():
    home = load_scene("albert_b_lab")
    categories = [r.category for r in home.rooms]
    assert categories.count("lab") >= 4 and "corridor" in categories
    assert "printer_room" in categories
    x0, y0, x1, y1 = home.footprint.bounds
    assert (x1 - x0, y1 - y0) == pytest.approx((25.0, 15.0))
    corridor = categories.index("corridor")
    others = [k for k, c in enumerate(categories) if c != "corridor"]
    assert all(home.room_graph.has_edge(corridor, k) for k in others)


def test_office_with_glass_meeting_rooms():
    home = load_scene(SCENES_DIR / "glass_office.yaml")
    meeting = [r for r in home.rooms if r.category == "meeting_room"]
    assert len(meeting) == 2 and not any(r.enterable for r in meeting)
    ids = {r.id for r in meeting}
    glass = [w for w in home.walls if w.glass]
    assert glass and all(ids & set(w.rooms) for w in glass)
    office = next(r.id for r in home.rooms if r.category == "office")
    assert any(set(w.rooms) == {office, m} for w in glass for m in ids)


def write(tmp_path, text):
    path = tmp_path / "scene.yaml"
    path.write_text(text)
    return path


GOOD = """
rooms:
  - {name: a, category: kitchen, polygon: [[0, 0], [4, 0], [4, 4], [0, 4]]}
  - {name: b, category: bedroom, polygon: [[4, 0], [8, 0], [8, 4], [4, 4]]}
doors:
  - {between: [a, b], at: [4, 2]}
"""


@pytest.mark.parametrize("text,message", [
    ("rooms: [ {name: a", r"malformed YAML at line 1, column 18: expected ',' or '}', but got "
                          r"'<stream end>'$"),
    ("rooms: \x01\n", r"malformed YAML character #x0001 at offset 7 is not allowed$"),
    ("rooms: 3", r"rooms: expected a list, got 3"),
    ("doors: []", r"scene: missing required key 'rooms'"),
    (GOOD.replace("[4, 4], [0, 4]]}", "[0, 4], [4, 4]]}"),
     r"rooms\[0\] \(a\)\.polygon: not a simple"),
    (GOOD.replace("at: [4, 2]", "at: [2, 2]"),
     r"doors\[0\] \(a - b\) at \[2.0, 2.0\]: not on a wall"),
    (GOOD.replace("between: [a, b]", "between: [a, c]"), r"doors\[0\]\.between: expected names"),
    (GOOD.replace("category: kitchen,", "category: kitchen, colour: red,"),
     r"rooms\[0\]: expected only the keys"),
    (GOOD + "wall_height: -1\n", r"wall_height: expected a number > 0, got -1"),
    # 0.1 m raised ValueError drawing the walls' features; these were accepted as given.
    (GOOD + "wall_height: 0.1\n", r"wall_height: expected metres in \[1.0, 10.0\], got 0.1"),
    (GOOD.replace("at: [4, 2]}", "at: [4, 2], height: 3.0}"),
     r"doors\[0\]\.height: expected at most the wall_height 2.5, got 3.0"),
    (GOOD + "windows:\n  - {at: [2, 0], sill: 3.0, top: 1.0}\n",
     r"windows\[0\]\.sill/top: expected 0 <= sill < top <= the wall_height 2.5, got \[3.0, 1.0\]"),
    (GOOD.replace("category: bedroom", "category: transition"),
     r"rooms\[1\]\.category: expected a room category .*got 'transition'"),
    (GOOD.replace("category: bedroom", "category: new-1"), r"got 'new-1'"),
    (GOOD.replace("at: [4, 2]", "at: [4, 2], width: wide"),
     r"doors\[0\]\.width: expected a number"),
    (GOOD.replace("doors:\n  - {between: [a, b], at: [4, 2]}", "doors: []"), r"no door leads"),
    (GOOD + "furniture:\n  - {kind: spaceship, center: [2, 2], size: [1, 1]}\n",
     r"furniture\[0\]\.kind: expected one of armchair, .*, got 'spaceship'"),
    (GOOD.replace("[8, 0], [8, 4]", "[1000, 0], [1000, 4]"),
     r"rooms\[1\] \(b\)\.polygon: spans 996 x 4 m; expected at most 200 m either way"),
    (GOOD.replace("[[0, 0], [4, 0], [4, 4], [0, 4]]",
                  "[[0, 0], [4, 0], [4, 4], [0, 1000000000]]"),
     r"rooms\[0\] \(a\)\.polygon: a coordinate of 1e\+09 m; expected at most 100000 m"),
])
def test_bad_scenes_name_the_file_and_field(tmp_path, text, message):
    path = write(tmp_path, text)
    with pytest.raises(PlissInputError, match=message) as info:
        load_scene(path)
    assert str(path) in str(info.value)


def test_good_scene_and_missing_file(tmp_path):
    home = load_scene(write(tmp_path, GOOD))
    assert [r.name for r in home.rooms] == ["a", "b"] and len(home.doors) == 1
    assert home.doors[0].position.tolist() == pytest.approx([4.0, 2.0])
    assert np.isclose(home.footprint.area, 32.0)
    with pytest.raises(PlissInputError, match=r"nope.yaml: no such scene file, nor a shipped "
                                              r"scene of that name \(shipped: albert_b_lab,"):
        load_scene(tmp_path / "nope.yaml")


def test_every_furniture_kind_has_a_mesh_and_the_templates_use_known_kinds():
    from simworld.furnish import TEMPLATES
    from simworld.home import FURNITURE_KINDS
    from simworld.render.furniture import BUILDERS

    assert sorted(BUILDERS) == list(FURNITURE_KINDS)
    used = {item[0] for items in TEMPLATES.values() for item in items}
    assert used <= set(FURNITURE_KINDS)
