"""A Sequence's array files checked when read: features.npz, label_grid.npz, viewed.npz."""

import json

import numpy as np
import pytest

from pliss.errors import PlissInputError
from pliss.io import Sequence

N_FRAMES = 3


def _sequence(tmp_path, name, **arrays):
    (tmp_path / "sequence.json").write_text(json.dumps(
        {"format": "pliss-sequence", "version": 1, "n_frames": N_FRAMES}))
    np.savez(tmp_path / name, **arrays)
    return Sequence(tmp_path)


FEATURES = {"points": np.zeros((4, 3)), "visible_indptr": np.array([0, 2, 3, 4]),
            "visible_indices": np.array([0, 1, 2, 3])}


def test_arrays_a_writer_writes_are_read_back(tmp_path):
    # Empty features (a Sequence whose frames see no point), float32 shares, bytes names.
    from pliss.io import SequenceWriter
    from pliss.io.mapserver import GridGeometry
    from pliss.io.sequence import FeatureMap

    with SequenceWriter(tmp_path / "s", n_frames=N_FRAMES, frame_rate=1.0) as writer:
        writer.write_features(FeatureMap(np.zeros((0, 3)), np.zeros(N_FRAMES + 1, np.int64),
                                         np.zeros(0, np.int64)))
        writer.write_viewed(np.full((N_FRAMES, 3), 1 / 3, np.float32), np.array([0, 1, 2]))
        writer.write_label_grid(np.array([[0, 1]], np.int32), ["a", "b"],
                                GridGeometry((1, 2), 0.25, (0.0, 0.0)))
    sequence = Sequence(tmp_path / "s")
    assert [sequence.features.visible(t).size for t in range(N_FRAMES)] == [0, 0, 0]
    assert sequence.viewed[0].sum(axis=1).max() > 1.0  # float32 thirds: within the tolerance
    assert sequence.label_grid.names == ("a", "b")
    np.savez(tmp_path / "s" / "label_grid.npz", labels=np.array([[0, 1]]),
             names=np.array([b"a", b"b"]), resolution=0.25, origin=np.zeros(3))
    assert Sequence(tmp_path / "s").label_grid.names == ("a", "b")


def test_well_formed_arrays_are_read_as_written(tmp_path):
    features = _sequence(tmp_path, "features.npz", **FEATURES).features
    assert [features.visible(t).tolist() for t in range(N_FRAMES)] == [[0, 1], [2], [3]]
    grid = _sequence(tmp_path, "label_grid.npz", labels=np.array([[0, -1], [1, 1]]),
                     names=np.array(["kitchen", "hall"]), resolution=np.array(0.5),
                     origin=np.array([-1.0, 2.0, 0.0])).label_grid
    assert grid.names == ("kitchen", "hall") and grid.labels.tolist() == [[0, -1], [1, 1]]
    assert grid.geometry.resolution == 0.5 and grid.geometry.origin == (-1.0, 2.0)
    fractions, rooms = _sequence(tmp_path, "viewed.npz", fractions=np.full((3, 2), 0.5),
                                 room_ids=np.array([4, 7])).viewed
    assert fractions.shape == (3, 2) and rooms.tolist() == [4, 7]


@pytest.mark.parametrize(("change", "match"), [
    # An index past the points raised IndexError in the map's projection; a decreasing
    # pointer gave a frame no points, silently.
    ({"visible_indices": np.array([0, 1, 9, 3])},
     r"visible_indices: expected point indices in \[0, 4\), got 9 at entry 2"),
    ({"visible_indices": np.array([0, -1, 2, 3])}, r"got -1 at entry 1"),
    ({"visible_indptr": np.array([0, 3, 2, 4])}, r"never decreasing.*decreasing after frame 1"),
    ({"visible_indptr": np.array([0, 2, 3, 3])}, r"4 \(the number of visible_indices\) last"),
    ({"visible_indptr": np.array([0, 2, 4])}, r"expected 4 entries \(n_frames \+ 1\), got 3"),
    ({"visible_indptr": np.array([0.0, 2.0, 3.0, 4.0])}, r"visible_indptr: expected 1-D int"),
    ({"points": np.zeros((4, 2))}, r"points: expected shape \(P, 3\), got \(4, 2\)"),
    ({"points": np.full((4, 3), np.nan)}, r"points: expected finite values, got nan"),
])
def test_features_that_do_not_index_their_points_are_named(tmp_path, change, match):
    sequence = _sequence(tmp_path, "features.npz", **{**FEATURES, **change})
    with pytest.raises(PlissInputError, match=match) as raised:
        sequence.features  # noqa: B018
    assert "features.npz" in str(raised.value)


GRID = {"labels": np.array([[0, -1], [1, 1]]), "names": np.array(["kitchen", "hall"]),
        "resolution": np.array(0.5), "origin": np.array([0.0, 0.0, 0.0])}


@pytest.mark.parametrize(("change", "match"), [
    # A label past the names was scored as a class no map holds; a float grid was accepted.
    ({"labels": np.array([[0, 2], [1, 1]])},
     r"labels: expected -1 or an index into the 2 names, got 2 at cell \(0, 1\)"),
    ({"labels": np.array([[0, -3], [1, 1]])}, r"got -3 at cell \(0, 1\)"),
    ({"labels": np.array([[0.0, 1.0], [1.0, 1.0]])}, r"labels: expected 2-D integers"),
    ({"labels": np.array([0, 1])}, r"labels: expected 2-D integers, got 1-D"),
    ({"resolution": np.array(-0.5)}, r"resolution: expected metres > 0, got -0.5"),
    ({"resolution": np.array(np.nan)}, r"resolution: expected finite values, got nan"),
    ({"origin": np.array([1.0])}, r"origin: expected \[x, y\] metres, got \[1.0\]"),
])
def test_label_grids_that_do_not_index_their_names_are_named(tmp_path, change, match):
    sequence = _sequence(tmp_path, "label_grid.npz", **{**GRID, **change})
    with pytest.raises(PlissInputError, match=match) as raised:
        sequence.label_grid  # noqa: B018
    assert "label_grid.npz" in str(raised.value)


@pytest.mark.parametrize(("fractions", "room_ids", "match"), [
    # Rows that disagree with the frames raised a broadcast ValueError; NaN was accepted.
    (np.full((5, 2), 0.5), [0, 1], r"fractions: expected shape \(3, 2\) \(n_frames, room_ids\), "
                                   r"got \(5, 2\)"),
    (np.full((3, 3), 0.2), [0, 1], r"expected shape \(3, 2\)"),
    (np.full((3, 2), np.nan), [0, 1], r"fractions: expected finite values, got nan"),
    (np.full((3, 2), -0.1), [0, 1], r"fractions: expected non-negative values, got -0.1"),
    (np.array([[0.5, 0.5], [0.9, 0.3], [0.0, 1.0]]), [0, 1],
     r"sum to at most 1, got 1.2 at frame 1"),
    (np.full((3, 2), 0.5), [0.0, 1.0], r"room_ids: expected 1-D integers"),
    (np.full((3, 2), 0.5), [4, 4], r"room_ids: expected each room once, got 4 twice"),
])
def test_viewed_shares_that_disagree_with_the_frames_are_named(tmp_path, fractions, room_ids,
                                                               match):
    sequence = _sequence(tmp_path, "viewed.npz", fractions=fractions, room_ids=np.array(room_ids))
    with pytest.raises(PlissInputError, match=match) as raised:
        sequence.viewed  # noqa: B018
    assert "viewed.npz" in str(raised.value)


SQUARE = [[0, 0], [2, 0], [2, 2], [0, 2], [0, 0]]


def _rooms(tmp_path, features):
    (tmp_path / "sequence.json").write_text(json.dumps(
        {"format": "pliss-sequence", "version": 1, "n_frames": N_FRAMES}))
    (tmp_path / "rooms.geojson").write_text(json.dumps(
        features if not isinstance(features, list) else
        {"type": "FeatureCollection", "features": features}))
    return Sequence(tmp_path)


def _room(**props):
    coordinates = props.pop("coordinates", [SQUARE])
    return {"type": "Feature", "properties": {"id": 0, "category": "kitchen", **props},
            "geometry": {"type": "Polygon", "coordinates": coordinates}}


def test_rooms_a_writer_writes_are_read_back(tmp_path):
    rooms = _rooms(tmp_path, [_room(enterable=False, name="k"),
                              _room(id=1, coordinates=[SQUARE, SQUARE])]).rooms
    assert [r["category"] for r in rooms] == ["kitchen", "kitchen"]
    assert rooms[0]["polygon"].shape == (4, 2) and rooms[0]["enterable"] is False
    assert len(rooms[1]["holes"]) == 1


@pytest.mark.parametrize(("features", "match"), [
    # A null or numeric category raised TypeError drawing the plan; a NaN vertex was drawn.
    ([_room(category=None)], r"feature 0: property 'category': expected a name, got None"),
    ([_room(category=5)], r"property 'category': expected a name, got 5"),
    ([_room(id="a")], r"property 'id': expected an integer, got 'a'"),
    ([_room(enterable="no")], r"property 'enterable': expected true or false"),
    ([_room(coordinates=[[[0, 0], [1, float("nan")], [1, 1], [0, 0]]])],
     r"feature 0, ring 0: expected finite coordinates"),
    ([_room(coordinates=[[[0, 0], [1, 1]]])], r"ring 0: expected at least 4 \[x, y\] vertices"),
    ([_room(coordinates=[])], r"expected a Polygon geometry's coordinates"),
    # An open square was read as the triangle of its first three vertices.
    ([_room(coordinates=[SQUARE[:-1]])], r"ring 0: expected a closed ring \(its last vertex "
                                         r"its first\), got \[0.0, 0.0\] .. \[0.0, 2.0\]"),
    ([{"properties": {"id": 0}}], r"feature 0: expected properties id and category"),
    ({"type": "FeatureCollection"}, r"expected a GeoJSON FeatureCollection"),
])
def test_rooms_that_cannot_be_drawn_or_scored_are_named(tmp_path, features, match):
    sequence = _rooms(tmp_path, features)
    with pytest.raises(PlissInputError, match=match) as info:
        _ = sequence.rooms
    assert "rooms.geojson" in str(info.value)


def test_rooms_the_reader_would_refuse_are_not_written(tmp_path):
    from pliss.io import SequenceWriter

    with pytest.raises(PlissInputError, match=r"rooms.geojson: feature 0: property "
                                              r"'category': expected a name, got None"):
        with SequenceWriter(tmp_path / "s", n_frames=N_FRAMES, frame_rate=1.0) as writer:
            writer.write_rooms([{"id": 0, "category": None, "polygon": SQUARE[:-1]}])
    assert not (tmp_path / "s").exists()
