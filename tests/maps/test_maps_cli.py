"""``pliss map`` end to end: RUN input, oracle labels, outputs, exit status on bad input."""

import json

import maps_world as mw
import numpy as np
import pytest

from pliss.cli import main
from pliss.errors import PlissInputError
from pliss.io import Sequence
from pliss.io.run import RunWriter, read_run


@pytest.fixture(scope="module")
def sequence_path(tmp_path_factory):
    path = tmp_path_factory.mktemp("cli") / "seq"
    mw.write_world(path)
    return path


def write_run(path, distributions):
    with RunWriter(path, label_names=mw.NAMES) as run:
        for k, row in enumerate(distributions):
            run.write({"frame": k, "t": k / 10, "label": mw.NAMES[int(np.argmax(row))],
                       "distribution": dict(zip(mw.NAMES, row.tolist(), strict=True))})


def test_map_from_a_run_writes_every_output(sequence_path, tmp_path):
    sequence = Sequence(sequence_path)
    distributions = mw.true_distributions(sequence.poses, sequence.occupancy_map)
    write_run(tmp_path / "run", distributions)
    out = tmp_path / "mapdir"
    assert main(["map", str(sequence_path), str(tmp_path / "run"), "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == [
        "labels.npz", "labels.png", "probabilities.npz", "regions.geojson", "report.json"]
    with np.load(out / "labels.npz") as data:
        labels = data["labels"]
        assert tuple(data["names"]) == mw.NAMES
        assert data["resolution"] == sequence.occupancy_map.resolution
        np.testing.assert_array_equal(data["origin"], [0.0, 0.0, 0.0])
        assert labels.shape == (60, 140) and labels.min() == -1
    with np.load(out / "probabilities.npz") as data:
        np.testing.assert_allclose(data["viewed_probabilities"].sum(-1), 1.0)
        # Held over the viewed cells' bounding box, placed on the grid by its window (named
        # apart from the whole grid's array an earlier MAPDIR held, so no reader misreads it).
        assert "probabilities" not in data.files
        row0, row1, col0, col1 = data["window"]
        viewed = np.argwhere(data["view_counts"] > 0)
        assert (row0, col0, row1, col1) == (*viewed.min(0), *(viewed.max(0) + 1))
        assert data["viewed_probabilities"].shape == (row1 - row0, col1 - col0, 3)
        assert data["view_counts"].shape == labels.shape
        inside = data["view_counts"][row0:row1, col0:col1] > 0
        np.testing.assert_array_equal(data["viewed_probabilities"][inside].argmax(-1),
                                      np.load(out / "labels.npz")["accumulated_labels"][
                                          row0:row1, col0:col1][inside])
    report = json.loads((out / "report.json").read_text())
    assert isinstance(report["crf_cycles"], int) and report["crf_cycles"] >= 1
    assert report["energy_after"] <= report["energy_before"]
    assert report["accuracy"] > 0.85 and report["run_complete"] is True
    regions = json.loads((out / "regions.geojson").read_text())
    area = sum(f["properties"]["area_m2"] for f in regions["features"])
    assert area == pytest.approx((labels >= 0).sum() * 0.01, rel=1e-6)


def test_oracle_labels_with_noise_and_no_crf(sequence_path, tmp_path):
    out = tmp_path / "oracle"
    args = ["map", str(sequence_path), "--oracle-labels", "--noise", "0.2", "--seed", "3",
            "--no-crf", "--drop-label", "bathroom", "--smoothing", "mean", "--out", str(out)]
    assert main(args) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["source"] == "oracle" and report["crf"] is False
    assert report["names"] == ["kitchen", "office"] and report["frames_left_out_by_drop"] > 0
    assert report["energy_before"] is None
    assert report["accuracy"] >= 0.78  # measured 81.0 % (two labels of three: bathroom dropped)
    assert report["range_power"] == 0.0
    weighed = tmp_path / "weighed"
    assert main(["map", str(sequence_path), "--oracle-labels", "--range-power", "2",
                 "--out", str(weighed)]) == 0
    assert json.loads((weighed / "report.json").read_text())["range_power"] == 2.0


def test_oracle_prefers_viewed_room_shares_when_present(tmp_path):
    mw.write_world(tmp_path / "seq", viewed=True)
    scores = {}
    for name in ("viewed", "robot-room"):
        if name == "robot-room":
            (tmp_path / "seq" / "viewed.npz").unlink()
        out = tmp_path / name
        assert main(["map", str(tmp_path / "seq"), "--oracle-labels", "--out", str(out)]) == 0
        scores[name] = json.loads((out / "report.json").read_text())["accuracy"]
    # Labeling what the camera saw beats labeling it with the robot's room.
    assert scores["viewed"] > scores["robot-room"] + 0.02 and scores["viewed"] > 0.9


def test_bad_input_exits_with_status_2_and_writes_nothing(sequence_path, tmp_path, capsys):
    adjacency = tmp_path / "adjacency.csv"
    adjacency.write_text(",kitchen,office\nkitchen,0,1\noffice,1,0\n", encoding="utf-8")
    out = tmp_path / "never"
    args = ["map", str(sequence_path), "--oracle-labels", "--adjacency", str(adjacency),
            "--out", str(out)]
    assert main(args) == 2
    assert "one column per label" in capsys.readouterr().err
    assert main(["map", str(sequence_path), "--out", str(out)]) == 2
    with pytest.raises(SystemExit) as exit_:
        main(["map", str(sequence_path), "--oracle-labels", "--noise", "1.5", "--out", str(out)])
    assert exit_.value.code == 2
    with pytest.raises(SystemExit) as exit_:
        main(["map", str(sequence_path), "--oracle-labels", "--range-power", "-1",
              "--out", str(out)])
    assert exit_.value.code == 2 and "--range-power" in capsys.readouterr().err
    duration = float(Sequence(sequence_path).times[-1] - Sequence(sequence_path).times[0])
    assert main(["map", str(sequence_path), "--oracle-labels", "--time-offset",
                 f"{-1.5 * duration}", "--out", str(out)]) == 2
    assert ("--time-offset: " in (err := capsys.readouterr().err)
            and "shifts every frame outside the recording's poses" in err)
    assert main(["map", str(sequence_path), "--oracle-labels", "--drop-label", "garage",
                 "--out", str(out)]) == 2
    assert "unknown label(s) ['garage']" in capsys.readouterr().err
    assert main(["map", str(sequence_path), "--oracle-labels", "--by-segments",
                 "--out", str(out)]) == 2
    assert "--by-segments: only with a RUN" in capsys.readouterr().err
    for option in (["--noise", "0.1"], ["--seed", "3"]):  # a RUN's map draws nothing at random
        assert main(["map", str(sequence_path), str(tmp_path / "run"), *option,
                     "--out", str(out)]) == 2
        assert f"{option[0]}: only with --oracle-labels" in capsys.readouterr().err
    sequence = Sequence(sequence_path)
    write_run(tmp_path / "run", mw.true_distributions(sequence.poses, sequence.occupancy_map))
    assert main(["map", str(sequence_path), str(tmp_path / "run"), "--by-segments",
                 "--out", str(out)]) == 2  # a RUN without posterior.npz has no segmentation
    assert "posterior.npz is written when a run completes" in capsys.readouterr().err
    # Every frame's mass on the dropped label: nothing is left to map, said, not an empty map.
    only = np.zeros((sequence.n_frames, len(mw.NAMES)))
    only[:, 0] = 1.0
    write_run(tmp_path / "one-label", only)
    assert main(["map", str(sequence_path), str(tmp_path / "one-label"), "--drop-label",
                 mw.NAMES[0], "--out", str(out)]) == 2
    assert (f"every frame's distribution lies on the dropped label(s) ['{mw.NAMES[0]}']; no "
            "frame would be left to map") in capsys.readouterr().err
    assert not out.exists()


def _touching(labels: np.ndarray, a: int, b: int) -> int:
    """Pairs of 4-neighbouring cells labeled ``a`` and ``b``."""
    pairs = 0
    for first, second in ((labels[:, :-1], labels[:, 1:]), (labels[:-1], labels[1:])):
        pairs += int((((first == a) & (second == b)) | ((first == b) & (second == a))).sum())
    return pairs


def test_vslam_sensor_and_a_dear_adjacency(tmp_path):
    path = tmp_path / "seq"
    mw.write_world(path, features=True)

    def mapped(name, *extra):
        out = tmp_path / name
        assert main(["map", str(path), "--oracle-labels", "--sensor", "vslam", "--smoothness",
                     "2", "--resolution", "0.2", *extra, "--out", str(out)]) == 0
        report = json.loads((out / "report.json").read_text())
        assert report["sensor"] == "vslam" and report["energy_after"] <= report["energy_before"]
        with np.load(out / "labels.npz") as data:
            assert data["labels"].shape == (30, 70)
            assert float(data["resolution"]) == pytest.approx(0.2)
            return data["labels"], [str(n) for n in data["names"]], report

    potts, names, _ = mapped("potts")
    # The kitchen and the office meet at their door: a dear pair there must move the map.
    adjacency = tmp_path / "adjacency.csv"
    adjacency.write_text(",kitchen,office,bathroom\nkitchen,0,5,1\noffice,5,0,1\n"
                         "bathroom,1,1,0\n", encoding="utf-8")
    dear, dear_names, report = mapped("dear", "--adjacency", str(adjacency))
    assert dear_names == names
    kitchen, office = names.index("kitchen"), names.index("office")
    assert (dear != potts).sum() >= 100
    assert _touching(dear, kitchen, office) < _touching(potts, kitchen, office)
    assert report["accuracy"] >= 0.38  # measured 42.2 % (the trapezia cross the walls)


def test_discovered_labels_get_no_direct_accuracy(sequence_path, tmp_path, capsys):
    # An unsupervised run's labels (new-1, ...) name no category: comparing names would read 0 %.
    names = ("new-1", "new-2", "new-3")
    distributions = mw.true_distributions(Sequence(sequence_path).poses,
                                          Sequence(sequence_path).occupancy_map)
    with RunWriter(tmp_path / "run", label_names=names) as run:
        for k, row in enumerate(distributions):
            run.write({"frame": k, "t": k / 10, "label": names[int(np.argmax(row))],
                       "distribution": dict(zip(names, row.tolist(), strict=True))})
    out = tmp_path / "mapdir"
    assert main(["map", str(sequence_path), str(tmp_path / "run"), "--out", str(out)]) == 0
    report = json.loads((out / "report.json").read_text())
    assert "accuracy" not in report and "pliss eval" in report["accuracy_note"]
    assert "see pliss eval" in capsys.readouterr().out


def test_a_time_offset_is_refused_only_past_the_recording():
    from types import SimpleNamespace

    from pliss.cli.map import _check_time_offset

    two_frames = SimpleNamespace(times=np.array([0.0, 0.1]))
    _check_time_offset(0.1, two_frames)  # the first frame lands on the last pose: fine
    _check_time_offset(-0.1, two_frames)
    with pytest.raises(PlissInputError, match=r"--time-offset: 0.25 s shifts every frame"):
        _check_time_offset(0.25, two_frames)
    _check_time_offset(5.0, SimpleNamespace(times=np.array([3.0])))  # one instant: held


def test_frames_without_a_pose_are_left_out_and_counted(sequence_path, tmp_path, capsys):
    # An imported recording keeps a frame it has no pose for, its x, y, yaw nan.
    import shutil

    unposed = tmp_path / "unposed"
    shutil.copytree(sequence_path, unposed)
    lines = (unposed / "poses.csv").read_text().splitlines()
    for k in (3, 4, 5):
        frame, t, *_ = lines[k + 1].split(",")
        lines[k + 1] = f"{frame},{t},nan,nan,nan"
    (unposed / "poses.csv").write_text("\n".join(lines) + "\n")
    out = tmp_path / "map"
    assert main(["map", str(unposed), "--oracle-labels", "--out", str(out)]) == 0
    assert "(3 of " in capsys.readouterr().out
    report = json.loads((out / "report.json").read_text())
    assert report["n_frames_without_pose"] == 3
    assert report["n_frames"] == Sequence(unposed).n_frames
    reference = tmp_path / "reference"
    assert main(["map", str(sequence_path), "--oracle-labels", "--out", str(reference)]) == 0
    assert json.loads((reference / "report.json").read_text())["n_frames_without_pose"] == 0
    for k in range(1, len(lines)):
        frame, t, *_ = lines[k].split(",")
        lines[k] = f"{frame},{t},nan,nan,nan"
    (unposed / "poses.csv").write_text("\n".join(lines) + "\n")
    assert main(["map", str(unposed), "--oracle-labels", "--out", str(tmp_path / "none")]) == 2
    assert "poses.csv: no frame has a pose" in capsys.readouterr().err


def test_eval_scores_a_coarser_map_on_the_label_grid(sequence_path, tmp_path, capsys):
    # A map of 0.3 m cells over the Sequence's 0.1 m label grid: each label-grid cell takes
    # its map cell's label (refused before as another grid).
    sequence = Sequence(sequence_path)
    write_run(tmp_path / "run", mw.true_distributions(sequence.poses, sequence.occupancy_map))
    scores = {}
    for resolution in (None, "0.3"):
        mapdir = tmp_path / f"map-{resolution}"
        extra = [] if resolution is None else ["--resolution", resolution]
        assert main(["map", str(sequence_path), str(tmp_path / "run"), "--out", str(mapdir),
                     *extra]) == 0
        capsys.readouterr()
        assert main(["eval", str(sequence_path), str(tmp_path / "run"), str(mapdir),
                     "--json"]) == 0
        scores[resolution] = json.loads(capsys.readouterr().out)["map"]
    with np.load(tmp_path / "map-0.3" / "labels.npz") as data:
        assert data["labels"].shape == (20, 47)
        assert float(data["resolution"]) == pytest.approx(0.3)
    fine, coarse = scores[None], scores["0.3"]
    assert coarse["accuracy"] > 0.8 and abs(coarse["accuracy"] - fine["accuracy"]) < 0.1
    # counted on the label grid: a coarse cell viewed at all makes its nine cells viewed
    assert fine["cells_viewed"] <= coarse["cells_viewed"] <= 1.3 * fine["cells_viewed"]
    assert coarse["trajectory_baseline"] < 0.2
    # Spread to the viewed cells, the trajectory's labels are right where the robot's room
    # is the one it views (true labels here), so far above the robot's cells alone.
    assert fine["trajectory_nearest"] > 0.5 > fine["trajectory_baseline"]


def test_eval_refuses_a_map_it_cannot_score_naming_the_file(sequence_path, tmp_path, capsys):
    # Each of these raised IndexError, was scored as it came (names cut short, another
    # resolution, another Sequence's map) or blamed the poses.
    import shutil

    sequence = Sequence(sequence_path)
    write_run(tmp_path / "run", mw.true_distributions(sequence.poses, sequence.occupancy_map))
    good = tmp_path / "mapdir"
    assert main(["map", str(sequence_path), str(tmp_path / "run"), "--out", str(good)]) == 0
    capsys.readouterr()
    assert main(["eval", str(sequence_path), str(tmp_path / "run"), str(good), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["map"]["accuracy"] > 0.85
    with np.load(good / "labels.npz") as data:
        arrays = dict(data)

    def damaged(name, message, report=None, **change):
        folder = tmp_path / name
        shutil.copytree(good, folder)
        np.savez(folder / "labels.npz", **{**arrays, **change})
        if report is not None:
            (folder / "report.json").write_text(json.dumps(report))
        assert main(["eval", str(sequence_path), str(tmp_path / "run"), str(folder)]) == 2
        err = capsys.readouterr().err
        assert message in err, err

    labels = arrays["labels"].copy()
    labels[3, 4] = 99
    damaged("id", "labels.npz: labels: expected -1 or an index into the 3 names, got 99 at "
            "cell (3, 4)", labels=labels)
    damaged("float", "labels.npz: accumulated_labels: expected 2-D integers",
            accumulated_labels=arrays["accumulated_labels"].astype(float))
    damaged("names", "labels: expected -1 or an index into the 2 names",
            names=arrays["names"][:2])
    damaged("negative", "labels.npz: resolution: expected metres > 0, got -0.1",
            resolution=np.array(-0.1))
    damaged("elsewhere", "labels.npz: the map's grid ((60, 140) cells of 0.1 m from (50.0, "
            "0.0)) covers no room of the Sequence's label grid ((60, 140) of 0.1 m",
            origin=np.array([50.0, 0.0]))
    report = json.loads((good / "report.json").read_text())
    damaged("another", "report.json: the map was made from another Sequence (digest "
            "0123456789abcdef;", report={**report, "sequence_digest": "0123456789abcdef"})
    # A map of another RUN (or of this one before it changed), and a map of true labels.
    assert report["run_digest"] == read_run(tmp_path / "run").digest
    damaged("another run", "report.json: the map was made from another RUN ("
            f"{tmp_path / 'run'}, digest 0123456789abcdef) or from this one before it "
            f"changed (now {report['run_digest']})",
            report={**report, "run_digest": "0123456789abcdef"})
    damaged("oracle", "report.json: the map was made from the Sequence's true labels",
            report={**report, "source": "oracle"})


def test_labels_dropped_by_name_or_pattern():
    """``--drop-label 'new-*'`` leaves out the places a run found, whatever their number (and
    none when it found none); a name must be a label."""
    from pliss.maps.distributions import drop_labels

    names = ("kitchen", "hall", "new-1", "new-12")
    distributions = np.array([[0.5, 0.2, 0.3, 0.0], [0.0, 0.0, 0.4, 0.6], [0.1, 0.1, 0.0, 0.8]])
    kept, frames, left, emptied, gone = drop_labels(distributions, np.arange(3), names,
                                                    ["new-*"])
    assert left == ("kitchen", "hall") and gone == ["new-1", "new-12"] and emptied == 1
    assert frames.tolist() == [0, 2]
    np.testing.assert_allclose(kept, [[5 / 7, 2 / 7], [0.5, 0.5]])
    assert drop_labels(np.full((2, 2), 0.5), np.arange(2), names[:2], ["new-*"])[4] == []
    assert drop_labels(distributions, np.arange(3), names, ["hall", "new-1?"])[4] == [
        "hall", "new-12"]
    with pytest.raises(PlissInputError, match=r"unknown label\(s\) \['new-3'\]"):
        drop_labels(distributions, np.arange(3), names, ["new-3"])


def test_oracle_distributions_from_python(sequence_path):
    """pliss.maps.oracle_distributions: the ground truth as a map's input, one seed one
    corruption; a noise outside [0, 1] refused."""
    from pliss.maps import oracle_distributions

    sequence = Sequence(sequence_path)
    clean, frames, names, left_out = oracle_distributions(sequence)
    np.testing.assert_allclose(clean.sum(axis=1), 1.0)
    assert len(frames) + left_out == sequence.n_frames and len(names) == clean.shape[1]
    noisy = oracle_distributions(sequence, noise=0.3, rng=5)[0]
    np.testing.assert_array_equal(noisy, oracle_distributions(sequence, noise=0.3, rng=5)[0])
    changed = (noisy.argmax(axis=1) != clean.argmax(axis=1)).mean()
    assert 0.2 < changed < 0.4
    with pytest.raises(PlissInputError, match=r"noise: expected a probability in \[0, 1\]"):
        oracle_distributions(sequence, noise=1.5)
