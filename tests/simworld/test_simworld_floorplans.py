"""The R2V and HouseExpo samples import to valid homes; malformed plans get clear errors."""

from __future__ import annotations

import json

import pytest
from test_simworld_home import check_home_invariants

from pliss.errors import PlissInputError
from simworld.floorplans import load_houseexpo, load_plan, load_r2v
from simworld.trajectory import make_trajectory
from simworld.walls import MIN_OPEN_PASSAGE


def plans(shared_data, kind):
    folder = shared_data / "floorplans" / kind
    files = sorted(p for p in folder.iterdir() if p.suffix in (".txt", ".json"))
    assert files, f"no samples in {folder}"
    return files


def test_r2v_samples_import_to_valid_homes(shared_data):
    for path in plans(shared_data, "r2v"):
        home = load_r2v(path)
        check_home_invariants(home)
        assert 15.0 <= home.footprint.area <= 150.0, path.name
        assert len(home.rooms) >= 3 and len(home.doors) >= 2
        categories = {r.category for r in home.rooms}
        assert categories & {"bedroom", "kitchen", "bathroom", "living_room"}, path.name
        report = home.extra["import_report"]
        assert report["scale_m_per_px"] > 0


def test_houseexpo_samples_import_to_valid_homes(shared_data):
    for path in plans(shared_data, "houseexpo"):
        home = load_houseexpo(path)
        check_home_invariants(home)
        assert "bedroom" in {r.category for r in home.rooms}
        # HouseExpo has no inner walls: rooms meet in open passages the laser sees through.
        inner = [w for w in home.walls if -1 not in w.rooms and w.length >= MIN_OPEN_PASSAGE]
        assert inner and all(not w.solid_intervals(0.3) for w in inner)


def test_imported_plans_can_be_toured(shared_data):
    path = plans(shared_data, "r2v")[0]
    run = make_trajectory(load_plan(path), 200, rng=0, skip_unreachable=True)
    assert run.poses.shape == (200, 3)


def test_malformed_plans(tmp_path):
    bad_json = tmp_path / "plan.json"
    bad_json.write_text("{verts: ")
    with pytest.raises(PlissInputError, match=r"plan.json: cannot parse the JSON"):
        load_plan(bad_json)
    no_verts = tmp_path / "novert.json"
    no_verts.write_text('{"room_category": {}}')
    with pytest.raises(PlissInputError, match=r"novert.json: missing field 'verts'"):
        load_plan(no_verts, "houseexpo")
    bad_box = tmp_path / "box.json"
    bad_box.write_text('{"verts": [[0,0],[4,0],[4,4],[0,4]], '
                       '"room_category": {"Kitchen": [[0,1]]}}')
    with pytest.raises(PlissInputError, match=r"room_category.Kitchen\[0\]': expected"):
        load_plan(bad_box)
    bad_r2v = tmp_path / "plan.txt"
    bad_r2v.write_text("1\t2\t3\t4\twall\t1\t1\nten\t2\t3\t4\tdoor\t1\t1\n")
    with pytest.raises(PlissInputError, match=r"plan.txt: line 2: expected four finite pixel"):
        load_plan(bad_r2v)
    with pytest.raises(PlissInputError, match="plan format"):
        load_plan(bad_r2v, "dxf")
    # Any other suffix was read as R2V without a word.
    other = tmp_path / "plan.dat"
    other.write_text(bad_r2v.read_text())
    with pytest.raises(PlissInputError, match=r"plan.dat: plan format: a '.dat' file is neither "
                                              r"R2V \(.txt\) nor HouseExpo \(.json\) by name"):
        load_plan(other)
    with pytest.raises(PlissInputError, match=r"plan.dat: line 2: expected four finite pixel"):
        load_plan(other, "r2v")


def _r2v_sample(shared_data, tmp_path, edit) -> object:
    """A copy of the first R2V sample with ``edit(rows)`` applied to its rows of fields."""
    source = plans(shared_data, "r2v")[0]
    rows = [line.split("\t") for line in source.read_text().splitlines() if line.strip()]
    path = tmp_path / "edited.txt"
    path.write_text("\n".join("\t".join(r) for r in edit(rows)) + "\n")
    return path


def _set_first(kind, column, value):
    def edit(rows):
        row = next(r for r in rows if r[4] == kind)
        row[column] = value
        return rows
    return edit


@pytest.mark.parametrize("edit, message", [
    (_set_first("wall", 0, "nan"), r"line \d+: expected four finite pixel coordinates"),
    (_set_first("door", 2, "inf"), r"line \d+: expected four finite pixel coordinates"),
    (lambda rows: [r[:2] + r[:2] + r[4:] if r[4] == "door" else r for r in rows],
     r"the door rows have zero length .*cannot scale"),
    (lambda rows: [r[:2] + r[:2] + r[4:] if r[4] == "wall" else r for r in rows],
     r"every wall row has zero length"),
    (_set_first("wall", 2, "1e12"), r"the walls \(at .* m a pixel, from the doors\): a "
                                    r"coordinate of .* m; expected at most 100000 m"),
])
def test_r2v_numbers_are_checked(shared_data, tmp_path, edit, message):
    with pytest.raises(PlissInputError, match=r"edited.txt: " + message):
        load_r2v(_r2v_sample(shared_data, tmp_path, edit))


@pytest.mark.parametrize("edit, message", [
    (lambda d: {**d, "room_category": "bedroom"},
     r"field 'room_category': expected an object of category: boxes, got str"),
    (lambda d: {**d, "room_category": {"Bedroom": [["a", 0, 1, 1]]}},
     r"field 'room_category.Bedroom\[0\]': expected \[x1, y1, x2, y2\] in metres"),
    (lambda d: {**d, "verts": [[x * 1e9, y * 1e9] for x, y in d["verts"]]},
     r"field 'verts': a coordinate of .* m; expected at most 100000 m"),
    (lambda d: {**d, "verts": [[x * 100, y * 100] for x, y in d["verts"]]},
     r"field 'verts': spans .* m; expected at most 200 m either way"),
    (lambda d: {**d, "verts": [[float("nan"), 0.0], *d["verts"][1:]]},
     r"field 'verts': expected at least 3 finite \[x, y\]"),
])
def test_houseexpo_fields_are_checked(shared_data, tmp_path, edit, message):
    data = json.loads(plans(shared_data, "houseexpo")[0].read_text())
    path = tmp_path / "edited.json"
    path.write_text(json.dumps(edit(data)))
    with pytest.raises(PlissInputError, match=r"edited.json: " + message):
        load_houseexpo(path)
