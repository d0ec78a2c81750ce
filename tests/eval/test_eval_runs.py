"""Scoring a RUN against its Sequence: categories a model lacks are transition."""

import numpy as np
import pytest

from pliss.eval.runs import evaluate_labels
from pliss.io.run import RunWriter, read_run
from pliss.io.sequence import Sequence
from pliss.io.sequence_writer import SequenceWriter

# 12 frames: kitchen, a doorway, corridor, a doorway, bathroom.
CATEGORIES = ["kitchen"] * 4 + ["transition"] + ["corridor"] * 3 + ["transition"] + \
    ["bathroom"] * 3
ROOMS = [0] * 5 + [1] * 3 + [2] * 4


@pytest.fixture
def sequence(tmp_path):
    with SequenceWriter(tmp_path / "seq", n_frames=12, frame_rate=3.0,
                        label_names=["bathroom", "corridor", "kitchen", "transition"]) as w:
        w.write_poses(np.arange(12) / 3.0, np.zeros((12, 3)))
        w.write_labels(np.array(ROOMS), CATEGORIES)
    return Sequence(tmp_path / "seq")


def run_of(path, labels, names):
    with RunWriter(path, label_names=names) as run:
        for frame, label in enumerate(labels):
            known = [n for n in names if not n.startswith("new-") or n in labels[:frame + 1]]
            run.write({"frame": frame, "label": label, "map_run_length": 0,
                       "distribution": {n: float(n == label) for n in known}})
    return read_run(path)


def test_a_category_the_model_lacks_is_scored_as_transition(sequence, tmp_path):
    # Trained on kitchen and bathroom only; the corridor is found as new-1.
    labels = ["kitchen"] * 4 + ["new-1"] * 4 + ["kitchen"] + ["bathroom"] * 3
    run = run_of(tmp_path / "run", labels, ["bathroom", "kitchen", "new-1"])
    report = evaluate_labels(run, sequence)
    assert report["mode"] == "categorization"
    assert report["untrained_as_transition"] == ["corridor"]
    assert set(report["per_category"]) == {"kitchen", "transition", "bathroom"}
    # transition: the doorway into the corridor and its 3 frames right, the last doorway not.
    assert report["per_category"]["transition"] == pytest.approx(4 / 5)
    assert report["labeling_accuracy"] == pytest.approx(11 / 12)
    # Change points stay those of the Sequence's own categories.
    assert report["changepoints"]["truth"] == [4, 5, 8, 9]


def test_a_model_of_more_categories_than_the_recording_shows_is_scored(sequence, tmp_path):
    # An imported recording's label_names are the categories it shows; a model trained on
    # more (here an office too) was refused. Frames read as the office are simply wrong.
    from pliss.errors import PlissInputError

    labels = ["kitchen"] * 4 + ["new-1"] + ["office"] * 3 + ["new-1"] + ["bathroom"] * 3
    names = ["bathroom", "kitchen", "new-1", "office"]
    report = evaluate_labels(run_of(tmp_path / "run", labels, names), sequence)
    assert report["mode"] == "categorization"
    assert report["untrained_as_transition"] == ["corridor"]
    # The corridor's 3 frames are transition to a model without it: read as office, wrong.
    assert report["labeling_accuracy"] == pytest.approx(9 / 12)
    assert report["per_category"]["transition"] == pytest.approx(2 / 5)
    with pytest.raises(PlissInputError, match=r"none of the run's labels \['attic', 'cellar'\] "
                                              r"is a category of the Sequence"):
        evaluate_labels(run_of(tmp_path / "other", ["attic"] * 12, ["attic", "cellar"]),
                        sequence)


def test_a_trained_category_keeps_its_own_truth(sequence, tmp_path):
    labels = ["kitchen"] * 4 + ["new-1"] + ["corridor"] * 3 + ["new-1"] + ["bathroom"] * 3
    run = run_of(tmp_path / "run", labels, ["bathroom", "corridor", "kitchen", "new-1"])
    report = evaluate_labels(run, sequence)
    assert report["untrained_as_transition"] == []
    assert report["per_category"] == {"bathroom": 1.0, "corridor": 1.0, "kitchen": 1.0,
                                      "transition": 1.0}


def test_pliss_eval_scores_the_run_read_by_segments_too(sequence, tmp_path):
    from pliss.cli.eval import evaluate
    from pliss.eval.report import metric_tables
    from pliss.io.npz import save_npz

    # Online the doorway at 4 is still read as the kitchen and frame 9 as the corridor's
    # place; the segmentation (changes at 4 and 9) gives each frame its segment's label.
    labels = ["kitchen"] * 5 + ["new-1"] * 5 + ["bathroom"] * 2
    run_lengths = [0, 1, 2, 3, 4, 1, 2, 3, 4, 5, 1, 2]
    names = ["bathroom", "kitchen", "new-1"]
    path = tmp_path / "run"
    with RunWriter(path, label_names=names) as run:
        for frame, (label, r) in enumerate(zip(labels, run_lengths, strict=True)):
            known = [n for n in names if n != "new-1" or "new-1" in labels[:frame + 1]]
            run.write({"frame": frame, "label": label, "map_run_length": r,
                       "distribution": {n: float(n == label) for n in known}})
    save_npz(path / "posterior.npz", triplets=np.zeros((0, 3)),
             changepoints=np.array([4, 9]))
    report = evaluate(sequence.path, path)
    assert report["labeling_accuracy"] == pytest.approx(10 / 12)
    assert report["by_segments"]["labeling_accuracy"] == 1.0
    assert report["by_segments"]["per_category"] == {"bathroom": 1.0, "kitchen": 1.0,
                                                     "transition": 1.0}
    assert report["per_category"]["kitchen"] == 1.0  # the doorway frame is transition
    # Two detections for four changes (two doorways of one frame): one-to-one finds two,
    # counted as the paper words it (any detection within 20 frames) all four.
    cps = report["changepoints"]
    assert (cps["correct"], cps["false_positive"], cps["false_negative"]) == (2, 0, 2)
    assert cps["as_the_paper"] == {"correct": 4, "false_positive": 0, "false_negative": 0,
                                   "percent": 100.0}
    tables = metric_tables(report)
    assert "| PLISS, segmentation | 2 | 0 | 2 | 50.0 |" in tables
    assert "| PLISS, segmentation, any detection within the margin (as the paper) | 4 | 0 | 0 " \
        "| 100.0 |" in tables
    assert "| category | online (%) | read by segments (%) |" in tables
    assert "frames." in tables and "incomplete" not in tables
    assert "frames (the run is incomplete: it stopped there)." in metric_tables(
        {**report, "complete": False})
    assert "| bathroom | 66.7 | 100.0 |" in tables
    # A row for every category, the last one too, online and read by segments.
    for name, value in report["per_category"].items():
        assert f"| {name} | {100 * value:.1f} |" in tables
    plain = metric_tables({k: v for k, v in report.items() if k != "by_segments"})
    for name, value in report["per_category"].items():
        assert f"| {name} | {100 * value:.1f} |" in plain
    average = 100 * np.mean(list(report["per_category"].values()))
    assert f"| average over the categories | {average:.1f} |" in tables
    from pliss.cli.eval import format_text

    by_segments = 100 * report["by_segments"]["category_average"]
    assert format_text(report).count("; average ") == 2
    assert f"; average {by_segments:.1f}%" in format_text(report)
    assert report["sequence_frames"] == 12 and "incomplete" not in format_text(report)
    assert "mode categorization, 12 frames (run incomplete: 12 of 40 frames)" in format_text(
        {**report, "complete": False, "sequence_frames": 40})
    # Nothing scored (every frame a training frame) reads n/a, not nan%.
    unscored = {**report["by_segments"], "labeling_accuracy": float("nan")}
    text = format_text({**report, "by_segments": unscored})
    assert "read by segments after the run: labeling accuracy n/a;" in text
    assert "nan" not in text


def test_a_run_without_its_segmentation_cannot_be_read_by_segments(sequence, tmp_path):
    from pliss.pipeline.online import read_run_by_segments

    run_of(tmp_path / "run", ["kitchen"] * 12, ["kitchen"])
    with pytest.raises(ValueError, match=r"run: no MAP segmentation .* posterior\.npz"):
        read_run_by_segments(tmp_path / "run")


def test_an_unsupervised_run_reports_how_its_labels_group_the_rooms(sequence, tmp_path):
    """A matching scores one label per room; purity and inverse purity show the rest."""
    from pliss.cli.eval import evaluate, format_text
    from pliss.errors import PlissInputError
    from pliss.eval import clustering
    from pliss.eval.report import metric_tables
    from pliss.io.npz import save_npz
    from pliss.pipeline.online import run_by_segments

    # Too few labels: new-1 takes rooms 0 and 1 (8 frames), new-2 room 2.
    labels = ["new-1"] * 8 + ["new-2"] * 4
    report = evaluate_labels(run_of(tmp_path / "few", labels, ["new-1", "new-2"]), sequence)
    assert report["mode"] == "unsupervised"
    assert report["labeling_accuracy"] == pytest.approx(9 / 12)  # new-1 matched to room 0
    assert report["discovered"] == pytest.approx({
        "labels": 2, "rooms": 3, "purity": 9 / 12, "inverse_purity": 1.0,
        "largest_share": 8 / 12})
    assert "discovered labels: 2 for 3 rooms; purity 75.0%, inverse purity 100.0%" in \
        format_text(report)
    assert "Discovered labels: 2 for 3 rooms; purity 75.0 %" in metric_tables(report)
    # Read by segments too: the labels as the segmentation reads them, not the online ones.
    save_npz(tmp_path / "few" / "posterior.npz", triplets=np.zeros((0, 3)),
             changepoints=np.array([6]))
    read = run_by_segments(read_run(tmp_path / "few"), [6]).labels
    # Every frame recorded a run length of 0, so each segment is read from its first frame,
    # frames 0 and 6, both new-1: one label for three rooms.
    assert list(read) == ["new-1"] * 12
    expected = clustering(np.repeat(["room-0", "room-1", "room-2"], [5, 3, 4]), read)
    assert (expected.n_labels, expected.purity, expected.inverse_purity,
            expected.largest_share) == (1, pytest.approx(5 / 12), 1.0, 1.0)
    full = evaluate(sequence.path, tmp_path / "few")
    by_segments = full["by_segments"]
    assert by_segments["discovered"] == pytest.approx({
        "labels": expected.n_labels, "rooms": 3, "purity": expected.purity,
        "inverse_purity": expected.inverse_purity, "largest_share": expected.largest_share})
    assert (f"read by segments, discovered labels: {expected.n_labels} for 3 rooms; purity "
            f"{100 * expected.purity:.1f}%") in format_text(full)
    # Too many: room 0 split between new-1 and new-3; every label is pure.
    labels = ["new-1"] * 3 + ["new-3"] * 2 + ["new-2"] * 3 + ["new-4"] * 4
    report = evaluate_labels(run_of(tmp_path / "many", labels,
                                    ["new-1", "new-3", "new-2", "new-4"]), sequence)
    assert report["discovered"]["purity"] == 1.0
    assert report["discovered"]["inverse_purity"] == pytest.approx(10 / 12)
    assert report["labeling_accuracy"] == pytest.approx(10 / 12)
    # Trained runs carry no such entry.
    trained = ["kitchen"] * 4 + ["new-1"] * 4 + ["kitchen"] + ["bathroom"] * 3
    report = evaluate_labels(run_of(tmp_path / "trained", trained,
                                    ["bathroom", "kitchen", "new-1"]), sequence)
    assert "discovered" not in report
    merged, split = clustering(["a", "a", "b"], ["x"] * 3), clustering(["a", "a", "b"], list("xyz"))
    assert (merged.n_labels, merged.n_truths, merged.purity, merged.inverse_purity) == \
        (1, 2, 2 / 3, 1.0)
    assert (split.n_labels, split.purity, split.inverse_purity, split.largest_share) == \
        (3, 1.0, 2 / 3, 1 / 3)
    with pytest.raises(PlissInputError, match="at least one frame"):
        clustering([], [])


@pytest.mark.parametrize("changepoints, message", [
    # A float was cast (5.7 scored as 5), a bool scored as frame 1, NaN became INT64_MIN, and a
    # 2-D array raised TypeError inside the change-point matching.
    (np.array([5.7]), r"'changepoints': expected \(M,\) whole frame numbers, got float64 \(1,\)"),
    (np.array([True]), r"got bool \(1,\)"),
    (np.array([np.nan]), r"got float64"),
    (np.array([[5]]), r"got int64 \(1, 1\)"),
    (np.array([6, 4]), r"'changepoints': expected strictly increasing frames > 0, got \[6, 4\]"),
    (np.array([0, 4]), r"strictly increasing frames > 0, got \[0, 4\]"),
])
def test_a_damaged_segmentation_is_named_by_its_file(sequence, tmp_path, changepoints, message):
    from pliss.cli.eval import evaluate
    from pliss.errors import PlissInputError
    from pliss.io.npz import save_npz

    run_of(tmp_path / "run", ["kitchen"] * 12, ["kitchen"])
    save_npz(tmp_path / "run" / "posterior.npz", triplets=np.zeros((0, 3)),
             changepoints=changepoints)
    with pytest.raises(PlissInputError, match=message) as raised:
        evaluate(sequence.path, tmp_path / "run")
    assert "posterior.npz" in str(raised.value)
    save_npz(tmp_path / "run" / "posterior.npz", triplets=np.zeros(3), changepoints=[4])
    from pliss.pipeline.online import read_posterior

    with pytest.raises(PlissInputError, match=r"'triplets': expected \(K, 3\) numbers"):
        read_posterior(tmp_path / "run")


def test_the_paper_s_category_average_and_categories_without_label_names(sequence, tmp_path):
    """``category_average`` is the mean over the categories (the paper's figure), not the
    frames' share; a Sequence whose sequence.json has no label_names still gets its table
    (it was empty)."""
    import json

    labels = ["kitchen"] * 4 + ["new-1"] * 4 + ["kitchen"] + ["bathroom"] * 3
    run = run_of(tmp_path / "run", labels, ["bathroom", "kitchen", "new-1"])
    report = evaluate_labels(run, sequence)
    per = report["per_category"]
    assert report["category_average"] == pytest.approx(np.mean(list(per.values())))
    assert report["category_average"] == pytest.approx((1 + 4 / 5 + 1) / 3)
    assert report["frames_scored"] == 12
    meta = json.loads((sequence.path / "sequence.json").read_text())
    meta.pop("label_names")
    (sequence.path / "sequence.json").write_text(json.dumps(meta))
    bare = evaluate_labels(run, Sequence(sequence.path))
    assert bare["per_category"] == pytest.approx(per)


def test_a_run_without_run_lengths_has_its_change_points_unscored(sequence, tmp_path):
    """A RUN line without ``map_run_length`` reads as -1, which scored a change at every
    frame; its change points are now said unscored, its labels scored."""
    from pliss.cli.eval import evaluate, format_text
    from pliss.eval.report import metric_tables

    with RunWriter(tmp_path / "run", label_names=["kitchen"]) as run:
        for frame in range(12):
            run.write({"frame": frame, "label": "kitchen", "distribution": {"kitchen": 1.0}})
    report = evaluate(sequence.path, tmp_path / "run")
    cp = report["changepoints"]
    assert cp["correct"] is None and cp["detected"] == [] and cp["truth"] == [4, 5, 8, 9]
    assert "12 of the run's 12 lines carry no map_run_length" in cp["source"]
    assert report["labeling_accuracy"] == pytest.approx(4 / 12)
    assert "not scored: 12 of the run's 12 lines" in format_text(report)
    assert "| - | - | - | n/a |" in metric_tables(report)
    # The same report read back from --json (NaN made null) formats too.
    import json

    from pliss.cli.eval import clean_json

    again = json.loads(json.dumps(clean_json(report)))
    assert again["changepoints"]["percent"] is None
    assert "| - | - | - | n/a |" in metric_tables(again)


def test_frames_the_model_was_trained_on_are_left_out(sequence, tmp_path, monkeypatch):
    """`pliss train SEQ --every 3` then `pliss run SEQ`: a third of the frames scored had
    been trained on (the paper tests on the rest). The RUN's model names the Sequence among
    its sources: frames 0, 3, 6, 9 are left out and said so."""
    import json

    from pliss.cli.eval import evaluate, format_text

    monkeypatch.chdir(tmp_path)
    model = tmp_path / "model"
    model.mkdir()
    (model / "model.json").write_text(json.dumps(
        {"meta": {"sources": [str(sequence.path)], "every": 3}}))
    labels = ["kitchen"] * 4 + ["new-1"] * 4 + ["kitchen"] + ["bathroom"] * 3
    run_of(tmp_path / "run", labels, ["bathroom", "kitchen", "new-1"])
    meta = json.loads((tmp_path / "run" / "run.json").read_text())
    meta["settings"] = {"model": "model"}
    (tmp_path / "run" / "run.json").write_text(json.dumps(meta))
    report = evaluate(sequence.path, tmp_path / "run")
    assert report["training_frames_left_out"] == 4 and report["frames_scored"] == 8
    # Frame 8 (the doorway read as kitchen) is the one error left among the other 8.
    assert report["labeling_accuracy"] == pytest.approx(7 / 8)
    assert "over the frames the model was not trained on (4 left out)" in format_text(report)
    # Trained on rooms, only the room frames among every third were taken: frame 3 lies
    # in no room here, so 0, 6 and 9 are left out.
    labels_csv = sequence.path / "labels.csv"
    rows = labels_csv.read_text().splitlines()
    rows[4] = "3,-1,kitchen"
    labels_csv.write_text("\n".join(rows) + "\n")
    (model / "model.json").write_text(json.dumps(
        {"meta": {"sources": [str(sequence.path)], "every": 3, "label_by": "room"}}))
    assert evaluate(sequence.path, tmp_path / "run")["training_frames_left_out"] == 3
    (model / "model.json").write_text(json.dumps(
        {"meta": {"sources": [str(sequence.path)], "every": 3}}))
    assert evaluate(sequence.path, tmp_path / "run")["training_frames_left_out"] == 4
    (model / "model.json").write_text(json.dumps(
        {"meta": {"sources": [str(tmp_path / "other")], "every": 3}}))
    report = evaluate(sequence.path, tmp_path / "run")
    assert "training_frames_left_out" not in report and report["frames_scored"] == 12
    # A source named relative to another working folder, or no step: said, not guessed.
    (model / "model.json").write_text(json.dumps({"meta": {"sources": ["elsewhere"],
                                                           "every": 3}}))
    report = evaluate(sequence.path, tmp_path / "run")
    assert "relative to the folder it was trained in (elsewhere)" in \
        report["training_frames_left_out"] and report["frames_scored"] == 12
    (model / "model.json").write_text(json.dumps({"meta": {"sources": [str(sequence.path)]}}))
    assert "meta.every is None" in evaluate(sequence.path, tmp_path / "run")[
        "training_frames_left_out"]
    meta["settings"] = {"model": "gone"}
    (tmp_path / "run" / "run.json").write_text(json.dumps(meta))
    report = evaluate(sequence.path, tmp_path / "run")
    assert "is not found from here" in report["training_frames_left_out"]
    assert "trained on, if any: unknown" in format_text(report)


def test_a_report_draws_a_recognition_run_s_rooms_as_their_categories(sequence, tmp_path,
                                                                      monkeypatch):
    """``pliss report`` of a run trained ``--by room``: the strip's PLISS row shows each
    room's category beside the ground truth's categories, not ``room-<id>``."""
    import pliss.eval.report as figures
    from pliss.pipeline.run_report import run_section

    drawn = {}
    monkeypatch.setattr(figures, "strip_figure",
                        lambda *a, scored_labels=None, **k: drawn.update(labels=scored_labels))
    labels = ["room-0"] * 5 + ["room-1"] * 3 + ["room-2"] * 2 + ["new-1"] * 2
    run_of(tmp_path / "run", labels, ["room-0", "room-1", "room-2", "new-1"])
    body, report = run_section(sequence.path, tmp_path / "run", tmp_path)
    assert report["mode"] == "recognition" and "![strip](strip.png)" in body
    # new-1, a place found in a recognition run, is matched to no room: drawn as transition.
    assert report["mapping"] == {}
    assert drawn["labels"] == ["kitchen"] * 5 + ["corridor"] * 3 + ["bathroom"] * 2 + \
        ["transition"] * 2


def test_what_a_run_found_is_counted_without_ground_truth(tmp_path):
    from pliss.eval.found import found_tables, summarise_run

    labels = ["new-1"] * 5 + ["new-2"] * 4 + ["new-1"] * 3
    with RunWriter(tmp_path / "run", label_names=["new-1", "new-2"]) as run:
        for frame, label in enumerate(labels):
            run.write({"frame": frame, "label": label, "new_place": frame in (0, 5),
                       "map_run_length": frame if frame < 5 else frame - 5 if frame < 9
                       else frame - 9, "distribution": {label: 1.0}})
    recorded = read_run(tmp_path / "run")
    grid = np.array([[0, 0, 1], [-1, 1, 1]])
    summary = summarise_run(recorded, np.array([5, 9]), {
        "labels": grid, "accumulated_labels": np.array([[0, 1, 1], [-1, 1, 1]]),
        "view_counts": np.array([[1, 2, 1], [0, 3, 1]]), "names": np.array(["new-1", "new-2"])})
    assert list(summary["labels"].items()) == [("new-1", 8), ("new-2", 4)]  # most first
    assert summary["changepoints"] == {"online": [5, 9], "segmentation": [5, 9]}
    assert summary["new_places"] == {"new-1": 0, "new-2": 5}
    assert summary["map"] == {"cells_viewed": 5, "labels": {"new-2": 3, "new-1": 2},
                              "labels_no_crf": {"new-2": 4, "new-1": 1}, "dropped_labels": []}
    assert list(summary["map"]["labels"]) == ["new-2", "new-1"]
    text = found_tables(summary)
    assert "| new-1 | 8 | 66.7 |" in text and "| new-2 | 3 | 4 |" in text
    assert "Change points: 2 in the MAP segmentation after the run; 2 detected online" in text
    assert "new-2 at frame 5." in text and "leaves out" not in text
    summary["forgotten"] = {"new-2": 9}
    assert "new-2 at frame 5 (forgotten at frame 9)" in found_tables(summary)
    assert "false alarms of the novelty test, or every place" in found_tables(summary)
    summary["keep_new_places"] = False
    assert "1 place(s) forgotten at their segment's end: every place found, under " \
        "`--forget-new-places`." in found_tables(summary)
    summary["map"]["dropped_labels"] = ["new-3"]
    assert "leaves out the labels new-3 (`pliss map --drop-label`)" in found_tables(summary)
    # A RUN without run lengths (-1) has no online change points to count.
    recorded.map_run_length[:] = -1
    assert summarise_run(recorded)["changepoints"]["online"] is None
    assert "Change points: none recorded." in found_tables(summarise_run(recorded))


def test_a_label_name_from_a_file_breaks_no_report_table_nor_opens_a_link(tmp_path):
    from pliss.eval.found import found_tables, map_cell_table, summarise_run
    from pliss.eval.report import metric_tables

    name = "a | b ![x](http://e.example/t.png) <img> `c` *d*"
    with RunWriter(tmp_path / "run", label_names=[name]) as run:
        for frame in range(3):
            run.write({"frame": frame, "label": name, "new_place": frame == 0,
                       "distribution": {name: 1.0}})
    escaped = r"a \| b !\[x\](http://e.example/t.png) \<img\> \`c\` \*d\*"
    text = found_tables(summarise_run(read_run(tmp_path / "run")))
    assert f"| {escaped} | 3 | 100.0 |" in text and f"{escaped} at frame 0." in text
    assert "![x]" not in text and "<img>" not in text
    cells = map_cell_table({"cells_viewed": 2, "labels": {name: 2}, "labels_no_crf": {},
                            "dropped_labels": [name]})
    assert f"| {escaped} | 2 | 0 |" in cells and f"the labels {escaped} (" in cells
    table = metric_tables({"mode": "categorization", "frames": 3, "changepoints": {
        "margin": 20, "source": "online", "correct": 1, "false_positive": 0,
        "false_negative": 0, "percent": 100.0}, "labeling_accuracy": 0.5,
        "per_category": {name: 0.5}, "category_average": 0.5, "untrained_as_transition": [name]})
    assert f"| {escaped} | 50.0 |" in table and "![x]" not in table
