"""Scoring maps: the cells of a room."""

from __future__ import annotations

import numpy as np
import pytest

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


def test_a_map_is_scored_on_its_viewed_cells_with_found_labels_renamed(tmp_path, monkeypatch):
    """The three-room world's map (tests/maps/maps_world.py) with the kitchen found as new-1:
    scored as the kitchen once renamed, each class over its viewed cells only, and the
    never-entered bathroom (marked so) scored apart."""
    import sys
    from pathlib import Path

    import numpy as np

    sys.path.insert(0, str(Path(__file__).parents[1] / "maps"))
    import maps_world as mw

    from pliss.eval.maps import evaluate_map
    from pliss.io import Sequence
    from pliss.io.run import RunWriter, read_run
    from pliss.maps.label_map import label_map
    from pliss.maps.outputs import write_outputs

    rooms = [dict(room) for room in mw.ROOMS]
    rooms[2]["enterable"] = False  # the robot only looks into the bathroom
    monkeypatch.setattr(mw, "ROOMS", rooms)
    path = tmp_path / "seq"
    poses = mw.write_world(path)
    sequence = Sequence(path)
    distributions = mw.true_distributions(poses, sequence.occupancy_map)
    names = ("new-1", "office", "bathroom")
    with RunWriter(tmp_path / "run", label_names=names) as run:
        for k, row in enumerate(distributions):
            run.write({"frame": k, "t": k / 10, "label": names[int(np.argmax(row))],
                       "distribution": dict(zip(names, row.tolist(), strict=True))})
    recorded = read_run(tmp_path / "run")
    result = label_map(sequence, distributions, names)
    write_outputs(result, tmp_path / "map", report={
        "sequence": str(path), "sequence_digest": sequence.digest,
        "source": str(tmp_path / "run"), "run_digest": recorded.digest})
    renamed = evaluate_map(sequence, recorded, tmp_path / "map", rename={"new-1": "kitchen"})
    plain = evaluate_map(sequence, recorded, tmp_path / "map")
    assert renamed["per_class"]["kitchen"] > 0.95 and plain["per_class"]["kitchen"] == 0.0
    assert renamed["accuracy"] > plain["accuracy"] + 0.3
    truth = sequence.label_grid
    viewed = result.view_counts > 0
    for k, name in enumerate(truth.names):
        cells = viewed & (truth.labels == k)
        if cells.any():
            expected = np.mean(result.labels[cells] == names.index(
                {"kitchen": "new-1"}.get(name, name)))
            assert renamed["per_class"][name] == pytest.approx(expected)
    bathroom = viewed & (truth.labels == truth.names.index("bathroom"))
    assert renamed["unentered"]["cells_viewed"] == bathroom.sum() > 0
    assert renamed["unentered"]["accuracy"] == pytest.approx(renamed["per_class"]["bathroom"])


def test_a_map_without_its_report_is_scored_with_a_warning_that_nothing_ties_it(tmp_path):
    from pliss.eval.maps import read_map_labels

    labels = np.array([[0, -1], [1, 1]], dtype=np.int32)
    np.savez(tmp_path / "labels.npz", labels=labels, accumulated_labels=labels,
             names=np.array(["a", "b"]), resolution=0.1, origin=np.zeros(3))
    np.savez(tmp_path / "probabilities.npz", view_counts=(labels >= 0).astype(np.int32))
    with pytest.warns(UserWarning, match="no report.json, so nothing ties the map"):
        got = read_map_labels(tmp_path)
    assert got["sequence_digest"] is None and got["labels"].tolist() == labels.tolist()
