"""Invariants of Homes from every source, and the errors of bad homes."""

from __future__ import annotations

import re

import networkx as nx
import numpy as np
import pytest
import shapely
from shapely.geometry import Point, Polygon
from simworld_cases import two_rooms

from pliss.errors import PlissInputError
from simworld.generate import generate_home
from simworld.home import TRANSITION, TRANSITION_DISTANCE
from simworld.scene import list_scenes, load_scene
from simworld.walls import DoorSpec, RoomSpec, build_home


def homes():
    yield from (generate_home(n, rng=seed) for n, seed in [(3, 0), (6, 1), (10, 2), (10, 3),
                                                           (15, 4)])
    yield from (load_scene(name) for name in list_scenes())


def check_home_invariants(home):
    shapes = [room.shape for room in home.rooms]
    total = sum(s.area for s in shapes)
    assert total == pytest.approx(home.footprint.area, rel=1e-9, abs=1e-6)  # no overlap, no gap
    for i in range(len(shapes)):
        assert shapes[i].is_valid and shapes[i].exterior.is_ccw
        for j in range(i + 1, len(shapes)):
            assert shapes[i].intersection(shapes[j]).area < 1e-6
    assert nx.is_connected(home.room_graph)  # every room reachable through doors
    for door in home.doors:
        wall = home.walls[door.wall]
        assert set(wall.rooms) == set(door.rooms) and -1 not in door.rooms
        s = float(np.dot(door.position - wall.start, wall.direction))
        assert any(o.kind == "door" and o.start - 1e-9 <= s - door.width / 2 and
                   s + door.width / 2 <= o.end + 1e-9 for o in wall.openings)
        centre_line = shapely.LineString([wall.start, wall.end])
        assert shapely.distance(centre_line, Point(door.position)) < 1e-9
        assert home.rooms[door.rooms[1]].shape.contains(Point(door.position + 1e-4 * door.normal))
        assert home.rooms[door.rooms[0]].shape.contains(Point(door.position - 1e-4 * door.normal))
    for wall in home.walls:
        mid = 0.5 * (wall.start + wall.end)
        left, right = wall.rooms[1], wall.rooms[0]
        probe_left = Point(mid + 1e-3 * wall.normal)
        probe_right = Point(mid - 1e-3 * wall.normal)
        assert (left == -1) == (not home.footprint.contains(probe_left))
        if left >= 0:
            assert home.rooms[left].shape.contains(probe_left)
        if right >= 0:
            assert home.rooms[right].shape.contains(probe_right)
    for item in home.furniture:
        assert home.rooms[item.room_id].shape.contains(Point(item.center))


@pytest.mark.parametrize("home", list(homes()), ids=lambda h: h.name)
def test_rooms_tile_the_footprint_and_are_reachable(home):
    check_home_invariants(home)


def test_room_at_and_labels_follow_the_polygons():
    home = generate_home(8, rng=5)
    rng = np.random.default_rng(0)
    x0, y0, x1, y1 = home.footprint.bounds
    points = rng.uniform([x0 - 1, y0 - 1], [x1 + 1, y1 + 1], size=(3000, 2))
    ids, categories = home.labels_at(points)
    near_door = home.door_distance(points) <= TRANSITION_DISTANCE
    for p, rid, cat, door in zip(points, ids, categories, near_door, strict=True):
        containing = [r.id for r in home.rooms if r.shape.covers(Point(p))]
        assert rid == (min(containing) if containing else -1)
        if door:
            assert cat == TRANSITION
        elif rid >= 0:
            assert cat == home.rooms[rid].category


def test_door_distance_is_the_distance_to_the_opening_segment():
    home = two_rooms()
    door = home.doors[0]  # centre (4, 1.5), width 0.9, along y
    assert home.door_distance([4.3, 1.5]) == pytest.approx(0.3)
    assert home.door_distance([4.0, 2.25]) == pytest.approx(0.3)
    assert sorted(door.jambs[:, 1].tolist()) == pytest.approx([1.05, 1.95])
    assert door.jambs[:, 0].tolist() == pytest.approx([4.0, 4.0])


def test_same_seed_same_home_and_different_seed_differs():
    a, b, c = generate_home(10, rng=7), generate_home(10, rng=7), generate_home(10, rng=8)
    assert [r.polygon.tolist() for r in a.rooms] == [r.polygon.tolist() for r in b.rooms]
    assert [f.center.tolist() for f in a.furniture] == [f.center.tolist() for f in b.furniture]
    assert [r.polygon.tolist() for r in a.rooms] != [r.polygon.tolist() for r in c.rooms]


def test_a_seeds_home_is_pinned_across_commits():
    # Recorded figures name homes by their seeds: a change to the generator's draws would
    # silently give every figure other homes. Values of seed 3 as generated at commit 8eb6ba9.
    home = generate_home(rng=3)
    assert [r.category for r in home.rooms] == [
        "corridor", "dining_room", "kitchen", "bedroom", "bathroom", "office", "bedroom",
        "living_room"]
    areas = [Polygon(r.polygon).area for r in home.rooms]
    np.testing.assert_allclose(areas, [15.1984, 14.4582, 12.0504, 13.4324, 7.9094, 10.0837,
                                       17.3357, 49.1534], atol=1e-4)
    assert [d.rooms for d in home.doors] == [(1, 0), (2, 0), (3, 0), (0, 4), (0, 6), (7, 0),
                                             (6, 5)]
    np.testing.assert_allclose([d.position for d in home.doors], [
        [1.641, 3.871], [5.6466, 3.871], [8.6754, 3.871], [1.1695, 5.344], [7.2723, 5.344],
        [10.318, 4.5669], [5.255, 7.2758]], atol=1e-4)
    assert len(home.furniture) == 22
    np.testing.assert_allclose(home.bounds, [-0.05, -0.05, 15.974, 8.818], atol=1e-4)


def test_procedural_homes_have_the_home_categories():
    home = generate_home(10, rng=0)
    assert {"corridor", "living_room", "kitchen", "bathroom", "bedroom", "dining_room",
            "office"} <= {r.category for r in home.rooms}
    assert len(home.rooms) == 10


def test_generated_buildings_of_listed_categories():
    floors = ["lab", "lab", "printer_room", "lab", "lab"]
    building = generate_home(categories=floors, depth=(5.0, 7.0), rng=3)
    check_home_invariants(building)
    assert sorted(r.category for r in building.rooms) == sorted(["corridor", *floors])
    rooms = [r for r in building.rooms if r.category != "corridor"]
    depths = [np.ptp(r.polygon[:, 1]) for r in rooms]
    # Each strip is 5-7 m deep (a room closing the corridor's end spans both strips).
    assert all(5.0 - 1e-6 <= d <= 7.0 + 1e-6 or d > 10.0 for d in depths), depths
    assert {f.kind for f in building.furniture} >= {"bench", "printer"}
    same = generate_home(categories=floors, depth=(5.0, 7.0), rng=3)
    assert [r.polygon.tolist() for r in same.rooms] == [r.polygon.tolist() for r in building.rooms]
    # Open-plan offices: widths replaced per category (the last room of a strip may stretch).
    office = generate_home(categories=["office", "office", "office", "office"],
                           widths={"office": (6.0, 10.0)}, rng=4)
    widths = [np.ptp(r.polygon[:, 0]) for r in office.rooms if r.category == "office"]
    assert sum(w >= 6.0 - 1e-6 for w in widths) == 4, widths


@pytest.mark.parametrize("categories, depth, message", [
    ("lab", (3.2, 4.6), "categories (--categories): expected a sequence of category names, "
                        "got 'lab'"),
    (5, (3.2, 4.6), "categories (--categories): expected a sequence of category names, got 5"),
    (["lab"], (3.2, 4.6), "expected 2 to 14 rooms besides the corridor, got 1"),
    (["lab", "kichen"], (3.2, 4.6), "no room width is known for kichen; expected some of"),
    (["lab", "corridor"], (3.2, 4.6), "expected the rooms besides the corridor, each named"),
    (["lab", ""], (3.2, 4.6), "expected the rooms besides the corridor, each named"),
    (["lab", "lab"], (1.0, 2.0), "depth (--strip-depth): expected (low, high) metres with 2"),
    (["lab", "lab"], (5.0,), "depth (--strip-depth): expected (low, high)"),
    (["lab", "lab"], (6.0, 5.0), "depth (--strip-depth): expected (low, high)"),
    (["lab", "lab"], ("x", 5.0), "depth (--strip-depth): expected (low, high)"),
])
def test_bad_categories_and_depths_are_named(categories, depth, message):
    with pytest.raises(PlissInputError, match=re.escape(message)):
        generate_home(categories=categories, depth=depth)


@pytest.mark.parametrize("widths, message", [
    ({"office": (1.0,)}, "widths['office'] (--room-width): expected (low, high) metres with 2"),
    ({"office": (5.0, 2.0)}, "widths['office'] (--room-width): expected (low, high)"),
    ({"office": "wide"}, "widths['office'] (--room-width): expected (low, high)"),
    # No door fits:
    ({"office": (1.0, 1.0)}, "widths['office'] (--room-width): expected (low, high)"),
    ({"office": (50.0, 50.0)}, "widths['office'] (--room-width): expected (low, high)"),
    ({"ofice": (6.0, 8.0)}, "widths['ofice'] (--room-width): not one of the home's "
                            "categories (lab, office; --categories sets them)"),
    ([("office", (6.0, 8.0))], "widths: expected a mapping category -> (low, high)"),
])
def test_bad_widths_are_named(widths, message):
    with pytest.raises(PlissInputError, match=re.escape(message)):
        generate_home(categories=["office", "lab"], widths=widths)


def test_a_new_category_needs_its_width_and_rooms_do_not_apply_with_categories():
    attic = generate_home(categories=["attic", "lab"], widths={"attic": (3.0, 4.0)}, rng=0)
    assert sorted(r.category for r in attic.rooms) == ["attic", "corridor", "lab"]
    with pytest.raises(PlissInputError, match=re.escape("n_rooms (--rooms): 12 does not apply")):
        generate_home(12, categories=["lab", "lab"])
    assert len(generate_home(rng=0).rooms) == 8  # the default home


SQUARE = np.array([[0, 0], [4, 0], [4, 4], [0, 4]], float)


def test_self_intersecting_room_is_rejected_naming_it():
    bowtie = np.array([[0, 0], [4, 4], [4, 0], [0, 4]], float)
    message = r"plan.yaml: rooms\[1\] \(bow\)\.polygon: not a simple"
    with pytest.raises(PlissInputError, match=message):
        bad = RoomSpec("bedroom", bowtie + np.array([4, 0]), "bow")
        build_home([RoomSpec("kitchen", SQUARE), bad], [], source="plan.yaml")


def test_door_not_on_a_shared_wall_is_rejected_naming_it():
    rooms = [RoomSpec("kitchen", SQUARE), RoomSpec("bedroom", SQUARE + np.array([4, 0]))]
    with pytest.raises(PlissInputError, match=r"doors\[0\].*not on a wall shared by two rooms"):
        build_home(rooms, [DoorSpec(np.array([2.0, 4.0]))], source="x")
    with pytest.raises(PlissInputError, match=r"doors\[0\]: width 5.00 m does not fit"):
        build_home(rooms, [DoorSpec(np.array([4.0, 2.0]), 5.0)], source="x")


def test_overlapping_and_unreachable_rooms_are_rejected():
    with pytest.raises(PlissInputError, match="overlap"):
        shifted = RoomSpec("bedroom", SQUARE + np.array([2, 0]))
        build_home([RoomSpec("kitchen", SQUARE), shifted], [])
    rooms = [RoomSpec("kitchen", SQUARE, "k"), RoomSpec("bedroom", SQUARE + np.array([4, 0]), "b")]
    with pytest.raises(PlissInputError, match=r"rooms \[1\] \['b \(bedroom\)'\]: no door"):
        build_home(rooms, [])


def test_wall_segments_close_corners_and_skip_openings():
    home = two_rooms(thickness=0.1)
    segments, glass = home.wall_segments(0.3)
    assert not glass.any() and len(segments) % 4 == 0
    # The door gap at x = 4, y in [1.05, 1.95] is open at 0.3 m: no segment crosses its middle.
    probe = shapely.LineString([(3.5, 1.5), (4.5, 1.5)])
    assert not any(probe.intersects(shapely.LineString(s)) for s in segments)
    # Above the door (z = 2.2 < wall height 2.5) the wall is solid again.
    high, _ = home.wall_segments(2.2)
    assert any(probe.intersects(shapely.LineString(s)) for s in high)
